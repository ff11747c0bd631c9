// RobotModel on its own: URDF parsing through urdfdom, our forward kinematics, mimic joints,
// package:// paths, the limits file, and errors that name the file and element. Robot-agnostic:
// the Franka Panda (shared test data) loads and its flange pose at q = 0 is the one computed by
// hand from its URDF.

#include "services/common/model/robot_model.h"

#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>

namespace cell::model {
namespace {

namespace fs = std::filesystem;

class TempDir {
 public:
  TempDir() {
    path_ = fs::temp_directory_path() /
            ("cell_robot_model_" + std::to_string(::getpid()) + "_" + std::to_string(counter_++));
    fs::create_directories(path_);
  }
  ~TempDir() { fs::remove_all(path_); }
  std::string Write(const std::string& name, const std::string& text) const {
    const fs::path p = path_ / name;
    fs::create_directories(p.parent_path());
    std::ofstream(p) << text;
    return p.string();
  }

 private:
  static inline int counter_ = 0;
  fs::path path_;
};

// A two-link arm with a prismatic gripper and a mimic jaw.
std::string TinyUrdf(
    const std::string& joint2_limit = R"(<limit lower="-1" upper="1" effort="10" velocity="2"/>)",
    const std::string& extra = "") {
  return R"(<?xml version="1.0"?>
<robot name="tiny">
  <link name="base"/>
  <link name="upper">
    <inertial><origin xyz="0 0 0.1"/><mass value="1"/>
      <inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.001"/></inertial>
    <collision><geometry><mesh filename="package://meshes/box.stl"/></geometry></collision>
  </link>
  <link name="lower"/>
  <link name="jaw_a"/>
  <link name="jaw_b"/>
  <link name="tip"/>
  <joint name="j1" type="revolute"><parent link="base"/><child link="upper"/>
    <origin xyz="0 0 0.5"/><axis xyz="0 0 1"/>
    <limit lower="-3" upper="3" effort="50" velocity="1"/><dynamics damping="0.5" friction="0.1"/>
  </joint>
  <joint name="j2" type="revolute"><parent link="upper"/><child link="lower"/>
    <origin xyz="0 0 0.3"/><axis xyz="0 1 0"/>)" +
         joint2_limit + R"(
  </joint>
  <joint name="jaw_a_joint" type="prismatic"><parent link="lower"/><child link="jaw_a"/>
    <axis xyz="1 0 0"/><limit lower="0" upper="0.04" effort="20" velocity="0.1"/></joint>
  <joint name="jaw_b_joint" type="prismatic"><parent link="lower"/><child link="jaw_b"/>
    <axis xyz="-1 0 0"/><limit lower="0" upper="0.04" effort="20" velocity="0.1"/>
    <mimic joint="jaw_a_joint"/></joint>
  <joint name="tip_joint" type="fixed"><parent link="lower"/><child link="tip"/>
    <origin xyz="0.2 0 0"/></joint>
)" + extra +
         R"(
</robot>
)";
}

absl::StatusOr<RobotModel> LoadTiny(const TempDir& dir, const std::string& urdf,
                                    const std::string& limits = "") {
  dir.Write("meshes/box.stl", "solid box\nendsolid box\n");
  const std::string u = dir.Write("tiny.urdf", urdf);
  return RobotModel::Load(u, limits.empty() ? "" : dir.Write("limits.yaml", limits));
}

TEST(RobotModelTest, TinyArmTreeOrderMimicAndForwardKinematics) {
  TempDir dir;
  absl::StatusOr<RobotModel> m = LoadTiny(dir, TinyUrdf());
  ASSERT_TRUE(m.ok()) << m.status();
  EXPECT_EQ(m->name(), "tiny");
  EXPECT_EQ(m->root_link(), "base");
  EXPECT_EQ(m->actuated_joints(), (std::vector<std::string>{"j1", "j2", "jaw_a_joint"}));
  ASSERT_NE(m->FindJoint("jaw_b_joint"), nullptr);
  EXPECT_EQ(m->FindJoint("jaw_b_joint")->mimic, "jaw_a_joint");
  EXPECT_DOUBLE_EQ(m->FindJoint("j1")->damping, 0.5);
  EXPECT_DOUBLE_EQ(m->FindJoint("j1")->friction, 0.1);
  // package://meshes/box.stl -> <urdf dir>/meshes/box.stl
  ASSERT_EQ(m->FindLink("upper")->collision.size(), 1u);
  EXPECT_TRUE(fs::equivalent(m->FindLink("upper")->collision[0].shape.mesh_path,
                             dir.Write("meshes/box.stl", "solid box\nendsolid box\n")));
  // Tree order: every joint's parent link comes before its child link.
  for (size_t i = 0; i < m->joints().size(); ++i) {
    const Joint& j = m->joints()[i];
    size_t parent = 0, child = 0;
    for (size_t k = 0; k < m->links().size(); ++k) {
      if (m->links()[k].name == j.parent_link) parent = k;
      if (m->links()[k].name == j.child_link) child = k;
    }
    EXPECT_LT(parent, child) << j.name;
  }
  // q = (pi/2, pi/2, 0.03) by hand: R_base_lower = Rz(pi/2) Ry(pi/2), whose columns are
  // x = (0, 0, -1), y = (-1, 0, 0), z = (0, 1, 0); lower sits at (0, 0, 0.8), so the tip
  // (0.2 along x) is at (0, 0, 0.6) and the jaws (0.03 along +-x) at z = 0.77 and 0.83.
  Eigen::VectorXd q(3);
  q << M_PI / 2, M_PI / 2, 0.03;
  const Eigen::Isometry3d tip = *m->ForwardKinematics(q, "tip");
  EXPECT_LT((tip.translation() - Eigen::Vector3d(0, 0, 0.6)).norm(), 1e-12);
  Eigen::Matrix3d R;
  R << 0, -1, 0, 0, 0, 1, -1, 0, 0;
  EXPECT_LT((tip.linear() - R).norm(), 1e-12);
  // The jaws open symmetrically: a along +x of lower, the mimic b along -x.
  const auto poses = m->LinkPoses(q);
  EXPECT_LT((poses.at("jaw_a").translation() - Eigen::Vector3d(0, 0, 0.77)).norm(), 1e-12);
  EXPECT_LT((poses.at("jaw_b").translation() - Eigen::Vector3d(0, 0, 0.83)).norm(), 1e-12);
  EXPECT_LT((poses.at("tip").matrix() - tip.matrix()).norm(), 1e-12);
  EXPECT_EQ(m->ForwardKinematics(q, "nope").status().code(), absl::StatusCode::kNotFound);
}

TEST(RobotModelTest, LoadsPandaAndItsFlangePoseMatchesHandComputation) {
  const std::string urdf = "/work/shared/testdata/mbm/panda/panda.urdf";
  if (!fs::exists(urdf)) GTEST_SKIP() << "no shared Panda test data at " << urdf;
  absl::StatusOr<RobotModel> m = RobotModel::Load(urdf, "");
  ASSERT_TRUE(m.ok()) << m.status();
  EXPECT_EQ(m->root_link(), "panda_link0");
  ASSERT_EQ(m->actuated_joints().size(), 7u);  // the finger joints are fixed in this file
  EXPECT_EQ(m->actuated_joints().front(), "panda_joint1");
  EXPECT_EQ(m->actuated_joints().back(), "panda_joint7");
  EXPECT_DOUBLE_EQ(m->FindJoint("panda_joint4")->limits.upper, 0.0873);
  EXPECT_DOUBLE_EQ(m->FindJoint("panda_joint7")->limits.effort, 12);
  // Collision meshes resolve into the URDF's folder and exist.
  for (const Link& l : m->links()) {
    for (const PlacedShape& s : l.collision) {
      if (s.shape.type == ShapeType::kMesh) {
        EXPECT_TRUE(fs::exists(s.shape.mesh_path)) << l.name;
      }
    }
  }
  // q = 0 by hand from the joint origins: z 0.333 (j1) + 0.316 (j3, along -y of the Rx(-90)
  // frame) + 0.384 (j5) - 0.107 (flange, along z of link7 = -z); x 0.0825 - 0.0825 + 0.088.
  // R_base_link8 = Rx(pi) (the flange faces down).
  const Eigen::VectorXd q = Eigen::VectorXd::Zero(7);
  const Eigen::Isometry3d X = *m->ForwardKinematics(q, "panda_link8");
  EXPECT_LT((X.translation() - Eigen::Vector3d(0.088, 0, 0.926)).norm(), 1e-9);
  EXPECT_LT((X.linear() - Eigen::Vector3d(1, -1, -1).asDiagonal().toDenseMatrix()).norm(), 1e-9);
  // The grasp target: 0.105 further along the flange z, hand turned -45 deg about it.
  const Eigen::Isometry3d G = *m->ForwardKinematics(q, "panda_grasptarget");
  EXPECT_LT((G.translation() - Eigen::Vector3d(0.088, 0, 0.821)).norm(), 1e-9);
  // q4 = -pi/2: the elbow (j4 at (0.0825, 0, 0.649), axis z4 = -Y of the base) bends 90 deg.
  // The flange is (0.0055, 0, 0.277) from the elbow at q = 0; -90 deg about -Y = +90 deg about
  // +Y maps (x, 0, z) to (z, 0, -x).
  Eigen::VectorXd q4 = q;
  q4[3] = -M_PI / 2;
  const Eigen::Isometry3d X4 = *m->ForwardKinematics(q4, "panda_link8");
  EXPECT_LT((X4.translation() - Eigen::Vector3d(0.0825 + 0.277, 0, 0.649 - 0.0055)).norm(), 1e-9);
}

TEST(RobotModelTest, LimitsFileAddsAccelerationJerkGroupsAndPoses) {
  TempDir dir;
  absl::StatusOr<RobotModel> m = LoadTiny(dir, TinyUrdf(), R"(
joints:
  j1: {acceleration: 5, jerk: 50}
  j2: {acceleration: 6, jerk: 60}
  jaw_a_joint: {acceleration: 1, jerk: 10}
groups: {arm: [j1, j2], gripper: [jaw_a_joint]}
named_poses:
  home: {j1: 0.5, j2: -0.5, jaw_a_joint: 0.01}
)");
  ASSERT_TRUE(m.ok()) << m.status();
  EXPECT_DOUBLE_EQ(m->FindJoint("j2")->limits.acceleration, 6);
  EXPECT_DOUBLE_EQ(m->FindJoint("j2")->limits.jerk, 60);
  EXPECT_DOUBLE_EQ(m->FindJoint("jaw_b_joint")->limits.acceleration, 1);  // from its master
  EXPECT_EQ(m->groups().at("arm"), (std::vector<std::string>{"j1", "j2"}));
  EXPECT_DOUBLE_EQ(m->named_poses().at("home")[1], -0.5);
}

struct BadCase {
  std::string name;
  std::string urdf;
  std::string limits;
  absl::StatusCode code;
  std::string fragment;
};

TEST(RobotModelTest, MalformedFilesAreRejectedNamingTheElement) {
  const std::string ok_limits = R"(
joints:
  j1: {acceleration: 5, jerk: 50}
  j2: {acceleration: 6, jerk: 60}
  jaw_a_joint: {acceleration: 1, jerk: 10}
)";
  const std::vector<BadCase> cases = {
      {"not xml", "<robot name='x'><link", "", absl::StatusCode::kInvalidArgument,
       "malformed URDF"},
      {"missing limit", TinyUrdf(""), "", absl::StatusCode::kInvalidArgument, "j2"},
      {"zero velocity", TinyUrdf(R"(<limit lower="-1" upper="1" effort="10" velocity="0"/>)"), "",
       absl::StatusCode::kInvalidArgument, "joint 'j2': <limit velocity> must be > 0"},
      {"zero effort", TinyUrdf(R"(<limit lower="-1" upper="1" effort="0" velocity="1"/>)"), "",
       absl::StatusCode::kInvalidArgument, "joint 'j2': <limit effort> must be > 0"},
      {"empty range", TinyUrdf(R"(<limit lower="1" upper="1" effort="1" velocity="1"/>)"), "",
       absl::StatusCode::kInvalidArgument, "joint 'j2': <limit lower=1 upper=1>"},
      {"bad inertia",
       TinyUrdf(R"(<limit lower="-1" upper="1" effort="10" velocity="2"/>)",
                R"(<link name="heavy"><inertial><mass value="2"/>
                   <inertia ixx="1" ixy="0" ixz="0" iyy="0.1" iyz="0" izz="0.1"/></inertial></link>
                   <joint name="jh" type="fixed"><parent link="tip"/><child link="heavy"/></joint>)"),
       "", absl::StatusCode::kInvalidArgument, "link 'heavy': <inertia> is not physical"},
      {"mimic with multiplier",
       TinyUrdf(R"(<limit lower="-1" upper="1" effort="10" velocity="2"/>)",
                R"(<link name="m"/><joint name="jm" type="revolute"><parent link="tip"/>
                   <child link="m"/><axis xyz="0 0 1"/>
                   <limit lower="-1" upper="1" effort="1" velocity="1"/>
                   <mimic joint="j1" multiplier="-1"/></joint>)"),
       "", absl::StatusCode::kInvalidArgument, "joint 'jm': <mimic multiplier=-1"},
      {"missing collision mesh",
       TinyUrdf(R"(<limit lower="-1" upper="1" effort="10" velocity="2"/>)",
                R"(<link name="ghost"><collision><geometry><mesh filename="package://nope.stl"/>
                   </geometry></collision></link>
                   <joint name="jg" type="fixed"><parent link="tip"/><child link="ghost"/></joint>)"),
       "", absl::StatusCode::kNotFound, "link 'ghost' <collision> 0: mesh file"},
      {"limits: unknown joint", TinyUrdf(), ok_limits + "  j9: {acceleration: 1, jerk: 1}\n",
       absl::StatusCode::kInvalidArgument, "joints.j9: unknown joint 'j9'"},
      {"limits: mimic joint listed", TinyUrdf(),
       ok_limits + "  jaw_b_joint: {acceleration: 1, jerk: 1}\n",
       absl::StatusCode::kInvalidArgument, "mimics 'jaw_a_joint'"},
      {"limits: missing joint", TinyUrdf(),
       "joints:\n  j1: {acceleration: 5, jerk: 50}\n  j2: {acceleration: 6, jerk: 60}\n",
       absl::StatusCode::kInvalidArgument, "joints.jaw_a_joint: missing"},
      {"limits: negative jerk", TinyUrdf(),
       "joints:\n  j1: {acceleration: 5, jerk: -50}\n  j2: {acceleration: 6, jerk: 60}\n"
       "  jaw_a_joint: {acceleration: 1, jerk: 10}\n",
       absl::StatusCode::kInvalidArgument, "joints.j1.jerk: must be > 0"},
      {"limits: pose outside limits", TinyUrdf(),
       ok_limits + "named_poses:\n  up: {j1: 0, j2: 2.0, jaw_a_joint: 0}\n",
       absl::StatusCode::kInvalidArgument, "named_poses.up.j2: 2 outside the joint's limits"},
      {"limits: pose incomplete", TinyUrdf(), ok_limits + "named_poses:\n  up: {j1: 0}\n",
       absl::StatusCode::kInvalidArgument, "named_poses.up.j2: missing"},
      {"limits: group with fixed joint", TinyUrdf(),
       ok_limits + "groups:\n  arm: [j1, tip_joint]\n", absl::StatusCode::kInvalidArgument,
       "groups.arm[1]: joint 'tip_joint' is fixed"},
  };
  for (const BadCase& c : cases) {
    TempDir dir;
    const absl::Status s = LoadTiny(dir, c.urdf, c.limits).status();
    EXPECT_EQ(s.code(), c.code) << c.name << ": " << s;
    EXPECT_NE(s.message().find(c.fragment), std::string::npos) << c.name << ": " << s;
    EXPECT_NE(s.message().find(c.limits.empty() ? "tiny.urdf" : "limits.yaml"), std::string::npos)
        << c.name << ": the message names the file: " << s;
  }
  EXPECT_EQ(RobotModel::Load("/nonexistent/robot.urdf", "").status().code(),
            absl::StatusCode::kNotFound);
}

}  // namespace
}  // namespace cell::model
