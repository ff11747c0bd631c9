// The cell's humanoid (sim/assets/robot/humanoid.urdf + limits.yaml): the joint table of the
// design (sim_design.md), forward kinematics of known configurations against poses computed by
// hand from the URDF numbers, frame conventions of tcp and camera, and inertias that are those
// of the link's primitives at the link's mass.

#include <gtest/gtest.h>

#include <cstdlib>
#include <string>

#include "services/common/model/mesh_properties.h"
#include "services/common/model/robot_model.h"

namespace cell::model {
namespace {

class HumanoidTest : public ::testing::Test {
 protected:
  void SetUp() override {
    const char* r = std::getenv("CELL_SOURCE_DIR");
    const std::string root = r ? r : ".";
    auto m = RobotModel::Load(root + "/sim/assets/robot/humanoid.urdf",
                              root + "/sim/assets/robot/limits.yaml");
    ASSERT_TRUE(m.ok()) << m.status();
    model_ = std::make_unique<RobotModel>(*std::move(m));
  }
  Eigen::Isometry3d Fk(const Eigen::VectorXd& q, const std::string& frame) const {
    absl::StatusOr<Eigen::Isometry3d> X = model_->ForwardKinematics(q, frame);
    EXPECT_TRUE(X.ok()) << X.status();
    return X.ok() ? *X : Eigen::Isometry3d::Identity();
  }
  std::unique_ptr<RobotModel> model_;
};

void ExpectPose(const Eigen::Isometry3d& X, const Eigen::Vector3d& p, const Eigen::Matrix3d& R,
                const std::string& what) {
  EXPECT_LT((X.translation() - p).norm(), 1e-6)
      << what << " at " << X.translation().transpose() << ", expected " << p.transpose();
  EXPECT_LT((X.linear() - R).norm(), 1e-6) << what << " rotation\n" << X.linear();
}

TEST_F(HumanoidTest, JointTableOfTheDesign) {
  EXPECT_EQ(model_->root_link(), "base_link");
  const std::vector<std::string> actuated = {"waist_yaw",   "arm_joint_1", "arm_joint_2",
                                             "arm_joint_3", "arm_joint_4", "arm_joint_5",
                                             "arm_joint_6", "arm_joint_7", "finger_left"};
  EXPECT_EQ(model_->actuated_joints(), actuated);
  EXPECT_EQ(model_->groups().at("arm"),
            std::vector<std::string>(actuated.begin(), actuated.begin() + 8));
  EXPECT_EQ(model_->groups().at("gripper"), std::vector<std::string>{"finger_left"});
  const Joint* right = model_->FindJoint("finger_right");
  ASSERT_NE(right, nullptr);
  EXPECT_EQ(right->type, JointType::kPrismatic);
  EXPECT_EQ(right->mimic, "finger_left");
  const Joint* left = model_->FindJoint("finger_left");
  EXPECT_EQ(left->type, JointType::kPrismatic);
  EXPECT_DOUBLE_EQ(left->limits.lower, 0.0);
  EXPECT_DOUBLE_EQ(left->limits.upper, 0.045);  // 90 mm stroke
  for (const std::string& name : actuated) {
    const Joint* j = model_->FindJoint(name);
    ASSERT_NE(j, nullptr) << name;
    EXPECT_GT(j->limits.acceleration, 0) << name;
    EXPECT_GT(j->limits.jerk, 0) << name;
    EXPECT_GT(j->damping, 0) << name;
    EXPECT_GT(j->friction, 0) << name;
    if (name == "finger_left") continue;
    EXPECT_EQ(j->type, JointType::kRevolute) << name;
    EXPECT_GE(j->limits.velocity, 1.5) << name;
    EXPECT_LE(j->limits.velocity, 3.0) << name;
    EXPECT_GE(j->limits.acceleration, 6) << name;
    EXPECT_LE(j->limits.acceleration, 15) << name;
  }
  EXPECT_DOUBLE_EQ(model_->FindJoint("arm_joint_1")->limits.effort, 150);
  EXPECT_DOUBLE_EQ(model_->FindJoint("arm_joint_4")->limits.effort, 80);
  EXPECT_DOUBLE_EQ(model_->FindJoint("arm_joint_7")->limits.effort, 25);
  for (const char* frame : {"tcp", "camera_link", "camera_optical", "palm"}) {
    EXPECT_NE(model_->FindLink(frame), nullptr) << frame;
  }
  for (const Link& l : model_->links()) {
    for (const PlacedShape& s : l.collision) {
      EXPECT_NE(s.shape.type, ShapeType::kMesh) << l.name << ": collision shapes are primitives";
    }
    EXPECT_EQ(l.visual.size(), l.collision.size()) << l.name;
  }
}

TEST_F(HumanoidTest, MassesOfAHumanoidArm) {
  auto mass = [&](const std::string& l) { return model_->FindLink(l)->mass; };
  double arm = 0;
  for (int i = 1; i <= 7; ++i) arm += mass("arm_link_" + std::to_string(i));
  EXPECT_NEAR(arm, 11.2, 0.01);
  EXPECT_DOUBLE_EQ(mass("arm_link_1"), 3.0);
  const double hand =
      mass("palm") + mass("camera_link") + mass("finger_left_link") + mass("finger_right_link");
  EXPECT_NEAR(hand, 0.96, 1e-9);
  // Static shoulder torque with a 2.3 kg part at full horizontal reach stays well inside the
  // shoulder's 150 N·m: part at 0.76 m plus each link at its COM distance.
  Eigen::VectorXd q = Eigen::VectorXd::Zero(9);
  q[1] = M_PI / 2;  // arm straight forward
  const auto poses = model_->LinkPoses(q);
  const Eigen::Vector3d shoulder = poses.at("arm_link_1").translation();
  double torque = 2.3 * 9.81 * (poses.at("tcp").translation() - shoulder).x();
  for (const Link& l : model_->links()) {
    if (l.name.rfind("arm_link_", 0) == 0 || l.name == "palm" || l.name == "camera_link" ||
        l.name.rfind("finger_", 0) == 0) {
      torque += l.mass * 9.81 * (poses.at(l.name) * l.p_link_com - shoulder).x();
    }
  }
  EXPECT_GT(torque, 40);
  EXPECT_LT(torque, 0.5 * model_->FindJoint("arm_joint_1")->limits.effort);
}

TEST_F(HumanoidTest, InertiasAreThoseOfTheLinkPrimitives) {
  int checked = 0;
  for (const Link& l : model_->links()) {
    if (l.mass == 0) {
      EXPECT_TRUE(l.collision.empty()) << l.name << " has geometry but no mass";
      continue;
    }
    const MassProperties p = ScaledToMass(CombinedMassProperties(l.collision, 1.0), l.mass);
    EXPECT_LT((p.com - l.p_link_com).norm(), 2e-6) << l.name;
    EXPECT_LT((p.inertia_com - l.inertia_com).norm(), 1e-5 * p.inertia_com.norm() + 2e-7)
        << l.name << "\nexpected\n"
        << p.inertia_com << "\ngot\n"
        << l.inertia_com;
    ++checked;
  }
  EXPECT_EQ(checked, 15);
}

// q_A = waist 0.3, arm_joint_1 = pi/2, arm_joint_4 = pi/2, arm_joint_7 = pi/2, fingers 0.02.
// By hand from the URDF: waist axis at z = 0.95 + 0.10 = 1.05; shoulder S at (0.03, -0.22, 0.40)
// in the torso. arm_joint_1 turns the arm about -y by 90 deg: the upper arm (0.30 along -z)
// points forward, elbow = S + (0.30, 0, 0). arm_joint_4 adds 90 deg about -y: the forearm
// (0.08 + 0.20) and the wrist (0.04 + 0.02) point up, R = Ry(-pi); arm_joint_7 adds Rz(pi/2);
// the palm is flipped by Rx(pi); tcp is 0.12 along the palm's z (up here). So in the torso:
// tcp = S + (0.30, 0, 0.28 + 0.06 + 0.12) = (0.33, -0.22, 0.86) and R_torso_tcp =
// Ry(-pi) Rz(pi/2) Rx(pi) = Rz(pi/2). In base_link: Rz(0.3) applied, z + 1.05:
//   x = 0.33 cos 0.3 + 0.22 sin 0.3 = 0.315261041 + 0.065014446 = 0.380275487
//   y = 0.33 sin 0.3 - 0.22 cos 0.3 = 0.097521668 - 0.210174028 = -0.112652360
//   z = 1.05 + 0.86 = 1.91,  R_base_tcp = Rz(0.3 + pi/2).
// Jaws: palm origin = S + (0.30, 0, 0.34); finger_left at palm (0, 0.02, 0.07) -> Rz(pi/2):
// (-0.02, 0, 0.07), i.e. S + (0.28, 0, 0.41); finger_right (mimic, -y) at S + (0.32, 0, 0.41).
// Camera: optical frame at palm (0.06, 0, 0.045) -> S + (0.30, 0.06, 0.385), R_palm_optical =
// Rz(pi/2) (x along the palm's y, y along -x, z along the approach), so R_torso_optical = Rz(pi).
TEST_F(HumanoidTest, ForwardKinematicsMatchesHandComputedPoseA) {
  Eigen::VectorXd q(9);
  q << 0.3, M_PI / 2, 0, 0, M_PI / 2, 0, 0, M_PI / 2, 0.02;
  const Eigen::Matrix3d Rz = Eigen::AngleAxisd(0.3, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  auto in_base = [&](const Eigen::Vector3d& p_torso) {
    return Eigen::Vector3d(Rz * p_torso + Eigen::Vector3d(0, 0, 1.05));
  };
  const Eigen::Vector3d S(0.03, -0.22, 0.40);
  ExpectPose(Fk(q, "tcp"), Eigen::Vector3d(0.380275487, -0.112652360, 1.91),
             Eigen::AngleAxisd(0.3 + M_PI / 2, Eigen::Vector3d::UnitZ()).toRotationMatrix(), "tcp");
  EXPECT_LT((Fk(q, "finger_left_link").translation() - in_base(S + Eigen::Vector3d(0.28, 0, 0.41)))
                .norm(),
            1e-9);
  EXPECT_LT((Fk(q, "finger_right_link").translation() - in_base(S + Eigen::Vector3d(0.32, 0, 0.41)))
                .norm(),
            1e-9);
  ExpectPose(Fk(q, "camera_optical"), in_base(S + Eigen::Vector3d(0.30, 0.06, 0.385)),
             Eigen::AngleAxisd(0.3 + M_PI, Eigen::Vector3d::UnitZ()).toRotationMatrix(),
             "camera_optical");
}

// q_B = arm_joint_2 = pi/2 (arm lifted sideways, pointing -y), arm_joint_3 = pi/2, elbow pi/2,
// arm_joint_5 = -pi/2, arm_joint_6 = pi/2, fingers open 0.045; waist 0. By hand:
// elbow = S + Rx(-pi/2) (0, 0, -0.30) = S + (0, -0.30, 0); R4 = Rx(-pi/2) Rz(pi/2) Ry(-pi/2) =
// Rz(pi/2) so the forearm points down: wrist centre = S + (0, -0.30, -0.28). R5 = R4 Rz(-pi/2)
// = I, R6 = Ry(-pi/2): the hand points forward (+x); wrist-to-tcp 0.04 + 0.02 + 0.12 along +x:
// tcp = S + (0.18, -0.30, -0.28) = (0.21, -0.52, 1.17) with S = (0.03, -0.22, 1.45).
// R_palm = Ry(-pi/2) Rx(pi): columns x = (0, 0, 1), y = (0, -1, 0), z = (1, 0, 0).
// finger_left: palm origin S + (0.06, -0.30, -0.28) + R_palm (0, 0.045, 0.07) = (0.16, -0.565,
// 1.17). Camera: palm + R_palm (0.06, 0, 0.045) = (0.135, -0.52, 1.23), looking forward with
// image x = -y (the robot's right) and image y = -z (down).
TEST_F(HumanoidTest, ForwardKinematicsMatchesHandComputedPoseB) {
  Eigen::VectorXd q(9);
  q << 0, 0, M_PI / 2, M_PI / 2, M_PI / 2, -M_PI / 2, M_PI / 2, 0, 0.045;
  Eigen::Matrix3d R_tcp, R_cam;
  R_tcp << 0, 0, 1, 0, -1, 0, 1, 0, 0;
  R_cam << 0, 0, 1, -1, 0, 0, 0, -1, 0;
  ExpectPose(Fk(q, "tcp"), Eigen::Vector3d(0.21, -0.52, 1.17), R_tcp, "tcp");
  EXPECT_LT((Fk(q, "finger_left_link").translation() - Eigen::Vector3d(0.16, -0.565, 1.17)).norm(),
            1e-9);
  ExpectPose(Fk(q, "camera_optical"), Eigen::Vector3d(0.135, -0.52, 1.23), R_cam, "camera_optical");
  // LinkPoses agrees with ForwardKinematics for every link.
  const auto poses = model_->LinkPoses(q);
  EXPECT_EQ(poses.size(), model_->links().size());
  for (const auto& [name, X] : poses) {
    EXPECT_LT((X.matrix() - Fk(q, name).matrix()).norm(), 1e-12) << name;
  }
}

TEST_F(HumanoidTest, TcpAndCameraConventions) {
  for (const auto& [name, q] : model_->named_poses()) {
    const Eigen::Isometry3d tcp = Fk(q, "tcp");
    const Eigen::Isometry3d palm = Fk(q, "palm");
    const Eigen::Isometry3d cam = Fk(q, "camera_optical");
    const Eigen::Isometry3d left = Fk(q, "finger_left_link");
    const Eigen::Isometry3d right = Fk(q, "finger_right_link");
    // tcp z: out of the palm (approach); y: the closing direction (from the left jaw's face
    // towards the right jaw's face is -y); tcp midway between the jaws.
    EXPECT_GT((tcp.translation() - palm.translation()).dot(tcp.linear().col(2)), 0.1) << name;
    const Eigen::Vector3d jaw = right.translation() - left.translation();
    EXPECT_NEAR(jaw.norm(), 2 * q[8], 1e-9) << name;
    if (q[8] > 0) {
      EXPECT_GT(jaw.normalized().dot(-tcp.linear().col(1)), 1 - 1e-9) << name;
    }
    // Camera looks along the approach, offset a few cm, image x along the closing direction.
    EXPECT_GT(cam.linear().col(2).dot(tcp.linear().col(2)), 1 - 1e-9) << name;
    EXPECT_GT(cam.linear().col(0).dot(tcp.linear().col(1)), 1 - 1e-9) << name;
    const double offset = (cam.translation() - tcp.translation()).cross(tcp.linear().col(2)).norm();
    EXPECT_NEAR(offset, 0.06, 1e-9) << name;
  }
}

}  // namespace
}  // namespace cell::model
