// The motion kinematics module: FK of every link against RobotModel::LinkPoses (the map-based
// reference) on random configurations, Jacobians against finite differences (revolute,
// continuous, prismatic, general axes, mimic joints), FK -> IK round trips for the humanoid and
// the Panda, IK options (several solutions, accept, stop), manipulability, and the SRDF reader
// on the MotionBenchMaker Panda file and on malformed files. Fixed seeds throughout.

#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <memory>
#include <random>
#include <string>

#include "services/motion/core/ik.h"
#include "services/motion/core/kinematics.h"
#include "services/motion/core/srdf.h"

namespace cell::motion {
namespace {

namespace fs = std::filesystem;

std::string SourceDir() {
  const char* r = std::getenv("CELL_SOURCE_DIR");
  return r ? r : ".";
}
std::string PandaDir() {
  const char* d = std::getenv("CELL_TESTDATA_DIR");  // set by ctest (cmake/CellHelpers.cmake)
  return (d != nullptr && *d != 0 ? std::string(d) : SourceDir() + "/../shared/testdata") +
         "/mbm/panda";
}

std::unique_ptr<model::RobotModel> LoadRobot(const std::string& urdf, const std::string& limits) {
  absl::StatusOr<model::RobotModel> m = model::RobotModel::Load(urdf, limits);
  EXPECT_TRUE(m.ok()) << m.status();
  return m.ok() ? std::make_unique<model::RobotModel>(*std::move(m)) : nullptr;
}

// Files written by the tests, in a folder removed at exit.
struct TempFolder {
  TempFolder() : path(fs::temp_directory_path() / ("cell_kinematics_" + std::to_string(getpid()))) {
    fs::create_directories(path);
  }
  ~TempFolder() {
    std::error_code ec;
    fs::remove_all(path, ec);
  }
  fs::path path;
};

std::string WriteTemp(const std::string& name, const std::string& text) {
  static TempFolder folder;
  const fs::path p = folder.path / name;
  std::ofstream(p) << text;
  return p.string();
}

// Uniform within the limits; continuous joints in [-pi, pi].
Eigen::VectorXd RandomQ(const Kinematics& k, std::mt19937_64* rng) {
  Eigen::VectorXd q(k.num_positions());
  for (int i = 0; i < q.size(); ++i) {
    const double lo = std::isfinite(k.lower()[i]) ? k.lower()[i] : -M_PI;
    const double hi = std::isfinite(k.upper()[i]) ? k.upper()[i] : M_PI;
    q[i] = std::uniform_real_distribution<double>(lo, hi)(*rng);
  }
  return q;
}

void ExpectFkMatchesReference(const Kinematics& k, int samples) {
  std::mt19937_64 rng(11);
  std::vector<Eigen::Isometry3d> X;
  for (int s = 0; s < samples; ++s) {
    const Eigen::VectorXd q = RandomQ(k, &rng);
    if (s % 2 == 1) {  // a reused vector full of garbage must be overwritten entirely
      for (Eigen::Isometry3d& x : X) x.matrix().setRandom();
    }
    k.LinkPoses(q, &X);
    const auto reference = k.robot().LinkPoses(q);
    ASSERT_EQ(static_cast<int>(X.size()), k.num_links());
    for (const auto& [name, X_ref] : reference) {
      const int l = k.LinkIndex(name);
      ASSERT_GE(l, 0) << name;
      EXPECT_LT((X[l].matrix() - X_ref.matrix()).norm(), 1e-12) << name << " sample " << s;
      EXPECT_LT((k.LinkPose(q, l).matrix() - X_ref.matrix()).norm(), 1e-12) << name;
    }
  }
}

// Central differences of position and of the rotation (log(R+ R-ᵀ) / 2h) against the analytic
// geometric Jacobian.
void ExpectJacobianMatchesFiniteDifferences(const Kinematics& k, int link,
                                            const std::vector<int>& joints, int samples) {
  std::mt19937_64 rng(5);
  const double h = 1e-6;
  for (int s = 0; s < samples; ++s) {
    const Eigen::VectorXd q = RandomQ(k, &rng);
    const Eigen::MatrixXd J = k.Jacobian(q, link, joints);
    ASSERT_EQ(J.rows(), 6);
    ASSERT_EQ(J.cols(), static_cast<int>(joints.size()));
    for (size_t c = 0; c < joints.size(); ++c) {
      Eigen::VectorXd qp = q, qm = q;
      qp[joints[c]] += h;
      qm[joints[c]] -= h;
      const Eigen::Isometry3d Xp = k.LinkPose(qp, link), Xm = k.LinkPose(qm, link);
      Eigen::Matrix<double, 6, 1> fd;
      fd.head<3>() = (Xp.translation() - Xm.translation()) / (2 * h);
      const Eigen::AngleAxisd aa(Xp.linear() * Xm.linear().transpose());
      fd.tail<3>() = aa.angle() * aa.axis() / (2 * h);
      EXPECT_LT((J.col(c) - fd).norm(), 1e-6)
          << "joint " << k.JointName(joints[c]) << " sample " << s << "\nJ " << J.col(c).transpose()
          << "\nfd " << fd.transpose();
    }
  }
}

struct RoundTripStats {
  int solved = 0;
  int total = 0;
};

// Targets from FK of random configurations; IK from a seed near the configuration (the
// Cartesian-line case) and from an unrelated random seed (restarts needed).
RoundTripStats IkRoundTrips(const Kinematics& k, const std::vector<int>& group, int tip, int n,
                            bool nearby_seed) {
  std::mt19937_64 rng(nearby_seed ? 21 : 22);
  RoundTripStats stats;
  IkOptions options;
  for (int s = 0; s < n; ++s) {
    const Eigen::VectorXd q_true = RandomQ(k, &rng);
    Eigen::VectorXd seed = RandomQ(k, &rng);
    if (nearby_seed) {
      seed = q_true;
      for (int i : group) seed[i] += std::normal_distribution<double>(0.0, 0.05)(rng);
    }
    const Eigen::Isometry3d X_target = k.LinkPose(q_true, tip);
    options.seed = static_cast<uint64_t>(s + 1);
    const std::vector<IkSolution> sols = SolveIk(k, group, tip, X_target, seed, options);
    ++stats.total;
    if (sols.empty()) continue;
    ++stats.solved;
    const IkSolution& sol = sols.front();
    EXPECT_TRUE(k.WithinLimits(sol.q)) << sol.q.transpose();
    const Eigen::Matrix<double, 6, 1> e = PoseError(k.LinkPose(sol.q, tip), X_target);
    EXPECT_LE(e.head<3>().norm(), options.position_tolerance) << "sample " << s;
    EXPECT_LE(e.tail<3>().norm(), options.rotation_tolerance) << "sample " << s;
    EXPECT_NEAR(sol.position_error, e.head<3>().norm(), 1e-12);
    EXPECT_NEAR(sol.rotation_error, e.tail<3>().norm(), 1e-12);
    for (int i = 0; i < k.num_positions(); ++i) {
      if (std::find(group.begin(), group.end(), i) == group.end()) {
        EXPECT_EQ(sol.q[i], seed[i]) << "non-group joint " << k.JointName(i) << " moved";
      }
    }
  }
  return stats;
}

class HumanoidKinematicsTest : public ::testing::Test {
 protected:
  void SetUp() override {
    robot_ = LoadRobot(SourceDir() + "/sim/assets/robot/humanoid.urdf",
                       SourceDir() + "/sim/assets/robot/limits.yaml");
    ASSERT_NE(robot_, nullptr);
    absl::StatusOr<Kinematics> k = Kinematics::Create(*robot_);
    ASSERT_TRUE(k.ok()) << k.status();
    kin_ = std::make_unique<Kinematics>(*std::move(k));
    absl::StatusOr<std::vector<int>> arm = kin_->Group("arm");
    ASSERT_TRUE(arm.ok()) << arm.status();
    arm_ = *arm;
    tcp_ = kin_->LinkIndex("tcp");
    ASSERT_GE(tcp_, 0);
  }
  std::unique_ptr<model::RobotModel> robot_;
  std::unique_ptr<Kinematics> kin_;
  std::vector<int> arm_;
  int tcp_ = -1;
};

TEST_F(HumanoidKinematicsTest, IndicesLimitsAndGroups) {
  EXPECT_EQ(kin_->num_positions(), 9);
  EXPECT_EQ(kin_->num_links(), static_cast<int>(robot_->links().size()));
  EXPECT_EQ(kin_->LinkIndex("nope"), -1);
  EXPECT_EQ(kin_->PositionIndex("finger_right"), -1);  // mimic, not an entry of q
  EXPECT_EQ(kin_->PositionIndex("finger_left"), 8);
  EXPECT_EQ(kin_->JointName(1), "arm_joint_1");
  for (int i = 0; i < kin_->num_positions(); ++i) {
    const model::Joint* j = robot_->FindJoint(kin_->JointName(i));
    EXPECT_EQ(kin_->lower()[i], j->limits.lower);
    EXPECT_EQ(kin_->upper()[i], j->limits.upper);
    EXPECT_EQ(kin_->velocity()[i], j->limits.velocity);
    EXPECT_EQ(kin_->acceleration()[i], j->limits.acceleration);
    EXPECT_EQ(kin_->jerk()[i], j->limits.jerk);
    EXPECT_GT(kin_->jerk()[i], 0);
  }
  EXPECT_EQ(arm_, (std::vector<int>{0, 1, 2, 3, 4, 5, 6, 7}));
  EXPECT_EQ(*kin_->Group("gripper"), std::vector<int>{8});
  const absl::StatusOr<std::vector<int>> none = kin_->Group("legs");
  EXPECT_EQ(none.status().code(), absl::StatusCode::kNotFound);
  EXPECT_NE(none.status().message().find("'legs'"), std::string::npos) << none.status();
  EXPECT_EQ(kin_->GroupTip("arm"), "");
  kin_->AddGroups({{"wrist", {"arm_joint_7", "arm_joint_5"}}}, {{"wrist", "tcp"}});
  EXPECT_EQ(*kin_->Group("wrist"), (std::vector<int>{5, 7}));
  EXPECT_EQ(kin_->GroupTip("wrist"), "tcp");
}

TEST_F(HumanoidKinematicsTest, ForwardKinematicsMatchesReference) {
  ExpectFkMatchesReference(*kin_, 300);
}

TEST_F(HumanoidKinematicsTest, MimicFingerFollowsMaster) {
  Eigen::VectorXd q = Eigen::VectorXd::Zero(9);
  const int right = kin_->LinkIndex(robot_->FindJoint("finger_right")->child_link);
  const Eigen::Vector3d p0 = kin_->LinkPose(q, right).translation();
  q[8] = 0.03;
  EXPECT_NEAR((kin_->LinkPose(q, right).translation() - p0).norm(), 0.03, 1e-12);
  const Eigen::MatrixXd J = kin_->Jacobian(q, right, {8});
  EXPECT_NEAR(J.col(0).head<3>().norm(), 1.0, 1e-12);
  EXPECT_EQ(J.col(0).tail<3>().norm(), 0.0);
  ExpectJacobianMatchesFiniteDifferences(*kin_, right, {0, 3, 8}, 20);
}

TEST_F(HumanoidKinematicsTest, JacobianMatchesFiniteDifferences) {
  std::vector<int> joints = arm_;
  joints.push_back(8);  // the finger does not move the tcp: zero column
  ExpectJacobianMatchesFiniteDifferences(*kin_, tcp_, joints, 50);
  std::mt19937_64 rng(3);
  const Eigen::MatrixXd J = kin_->Jacobian(RandomQ(*kin_, &rng), tcp_, joints);
  EXPECT_EQ(J.col(8).norm(), 0.0);
  EXPECT_GT(J.col(7).norm(), 0.5);  // wrist roll turns the tcp
}

TEST_F(HumanoidKinematicsTest, IkRoundTripsFromNearbyAndRandomSeeds) {
  for (bool nearby : {true, false}) {
    const RoundTripStats s = IkRoundTrips(*kin_, arm_, tcp_, 250, nearby);
    std::cout << "humanoid arm/tcp, " << (nearby ? "nearby" : "random") << " seeds: solved "
              << s.solved << " of " << s.total << "\n";
    EXPECT_GE(s.solved, 0.99 * s.total)
        << (nearby ? "nearby" : "random") << " seeds: " << s.solved << " of " << s.total;
  }
}

TEST_F(HumanoidKinematicsTest, SeveralSolutionsAreDistinctSortedAndAccepted) {
  std::mt19937_64 rng(8);
  const Eigen::VectorXd q_true = RandomQ(*kin_, &rng);
  const Eigen::VectorXd seed = RandomQ(*kin_, &rng);
  const Eigen::Isometry3d X = kin_->LinkPose(q_true, tcp_);
  IkOptions options;
  options.max_solutions = 6;
  options.restarts = 40;
  options.accept = [](const Eigen::VectorXd& q) { return q[4] > 0.5; };  // elbow bent
  const std::vector<IkSolution> sols = SolveIk(*kin_, arm_, tcp_, X, seed, options);
  ASSERT_GE(sols.size(), 3u);
  EXPECT_LE(sols.size(), 6u);
  for (size_t a = 0; a < sols.size(); ++a) {
    EXPECT_GT(sols[a].q[4], 0.5);
    EXPECT_TRUE(kin_->WithinLimits(sols[a].q));
    EXPECT_LE(sols[a].position_error, options.position_tolerance);
    EXPECT_LE(sols[a].rotation_error, options.rotation_tolerance);
    EXPECT_GT(sols[a].manipulability, 0.0);
    const Eigen::MatrixXd J = kin_->Jacobian(sols[a].q, tcp_, arm_);
    EXPECT_NEAR(sols[a].manipulability, std::sqrt((J * J.transpose()).determinant()), 1e-9);
    double d = 0;
    for (int i : arm_) d += std::pow(sols[a].q[i] - seed[i], 2);
    EXPECT_NEAR(sols[a].distance_from_seed, std::sqrt(d), 1e-12);
    if (a > 0) {
      EXPECT_LE(sols[a - 1].distance_from_seed, sols[a].distance_from_seed);
    }
    for (size_t b = 0; b < a; ++b) {
      double dab = 0;
      for (int i : arm_) dab += std::pow(sols[a].q[i] - sols[b].q[i], 2);
      EXPECT_GE(std::sqrt(dab), options.distinct_distance);
    }
  }
  // Deterministic: the same options give the same solutions.
  const std::vector<IkSolution> again = SolveIk(*kin_, arm_, tcp_, X, seed, options);
  ASSERT_EQ(again.size(), sols.size());
  for (size_t a = 0; a < sols.size(); ++a) EXPECT_EQ(again[a].q, sols[a].q);
  options.accept = [](const Eigen::VectorXd&) { return false; };
  EXPECT_TRUE(SolveIk(*kin_, arm_, tcp_, X, seed, options).empty());
}

TEST_F(HumanoidKinematicsTest, UnreachableTargetAndStopPredicate) {
  Eigen::Isometry3d far = Eigen::Isometry3d::Identity();
  far.translation() << 5.0, 0.0, 1.0;
  const Eigen::VectorXd seed = Eigen::VectorXd::Zero(9);
  IkOptions options;
  options.restarts = 7;
  int calls = 0;
  options.stop = [&calls] { return ++calls > 3; };
  EXPECT_TRUE(SolveIk(*kin_, arm_, tcp_, far, seed, options).empty());
  EXPECT_EQ(calls, 4);  // checked before restarts 1..4, the 4th stops
  calls = -100;
  EXPECT_TRUE(SolveIk(*kin_, arm_, tcp_, far, seed, options).empty());
  EXPECT_EQ(calls, -100 + 7);  // never stopped: once per restart
}

TEST(ManipulabilityTest, YoshikawaMeasure) {
  Eigen::MatrixXd J = Eigen::MatrixXd::Zero(6, 7);
  J.diagonal() << 1, 2, 3, 1, 0.5, 2;
  EXPECT_NEAR(Manipulability(J), 6.0, 1e-12);
  J(4, 4) = 0.0;  // a lost direction
  EXPECT_EQ(Manipulability(J), 0.0);
  EXPECT_EQ(Manipulability(Eigen::MatrixXd::Identity(6, 5)), 0.0);  // fewer joints than rows
  const Eigen::MatrixXd R = Eigen::MatrixXd::Random(6, 8);
  EXPECT_NEAR(Manipulability(R), std::sqrt((R * R.transpose()).determinant()), 1e-9);
}

// General axes, a continuous joint, a prismatic joint and a revolute mimic on one chain.
TEST(ToyRobotKinematicsTest, GeneralAxesPrismaticContinuousAndMimic) {
  const std::string urdf = WriteTemp("toy.urdf", R"(<?xml version="1.0"?>
<robot name="toy">
  <link name="base"/><link name="a"/><link name="b"/><link name="c"/><link name="d"/>
  <link name="e"/>
  <joint name="j1" type="continuous"><parent link="base"/><child link="a"/>
    <origin xyz="0.1 0.2 0.3" rpy="0.3 -0.2 0.5"/><axis xyz="0.6 0.8 0"/>
    <limit effort="1" velocity="1"/></joint>
  <joint name="j2" type="prismatic"><parent link="a"/><child link="b"/>
    <origin xyz="0 0 0.4" rpy="0 0.7 0"/><axis xyz="0 0.6 0.8"/>
    <limit lower="-0.2" upper="0.3" effort="1" velocity="1"/></joint>
  <joint name="j3" type="revolute"><parent link="b"/><child link="c"/>
    <origin xyz="0.3 0 0" rpy="0 0 0"/><axis xyz="0 -1 0"/>
    <limit lower="-2" upper="2" effort="1" velocity="1"/></joint>
  <joint name="j4" type="revolute"><parent link="c"/><child link="d"/>
    <origin xyz="0.2 0.1 0" rpy="1 0 0"/><axis xyz="1 0 0"/>
    <limit lower="-2" upper="2" effort="1" velocity="1"/><mimic joint="j3"/></joint>
  <joint name="j5" type="fixed"><parent link="d"/><child link="e"/>
    <origin xyz="0 0 0.15" rpy="0.1 0.2 0.3"/></joint>
</robot>)");
  std::unique_ptr<model::RobotModel> robot = LoadRobot(urdf, "");
  ASSERT_NE(robot, nullptr);
  absl::StatusOr<Kinematics> k = Kinematics::Create(*robot);
  ASSERT_TRUE(k.ok()) << k.status();
  ASSERT_EQ(k->num_positions(), 3);
  EXPECT_TRUE(std::isinf(k->lower()[0]) && std::isinf(k->upper()[0]));
  ExpectFkMatchesReference(*k, 200);
  ExpectJacobianMatchesFiniteDifferences(*k, k->LinkIndex("e"), {0, 1, 2}, 50);
  // Position-only reachable set is small; a 3-joint group cannot match a full pose in general,
  // but it must reproduce poses it produced.
  std::mt19937_64 rng(4);
  int solved = 0;
  for (int s = 0; s < 50; ++s) {
    const Eigen::VectorXd q_true = RandomQ(*k, &rng);
    const Eigen::VectorXd seed = RandomQ(*k, &rng);
    const std::vector<IkSolution> sols =
        SolveIk(*k, {0, 1, 2}, k->LinkIndex("e"), k->LinkPose(q_true, k->LinkIndex("e")), seed, {});
    solved += !sols.empty();
  }
  EXPECT_GE(solved, 45);
}

class PandaKinematicsTest : public ::testing::Test {
 protected:
  void SetUp() override {
    robot_ = LoadRobot(PandaDir() + "/panda.urdf", "");
    ASSERT_NE(robot_, nullptr) << "Panda test data expected in " << PandaDir();
    absl::StatusOr<Kinematics> k = Kinematics::Create(*robot_);
    ASSERT_TRUE(k.ok()) << k.status();
    kin_ = std::make_unique<Kinematics>(*std::move(k));
  }
  absl::StatusOr<Srdf> Load(const std::string& text) const {
    return LoadSrdf(WriteTemp("test.srdf", text), *robot_);
  }
  std::unique_ptr<model::RobotModel> robot_;
  std::unique_ptr<Kinematics> kin_;
};

TEST_F(PandaKinematicsTest, ForwardKinematicsAndJacobian) {
  EXPECT_EQ(kin_->num_positions(), 7);
  ExpectFkMatchesReference(*kin_, 300);
  ExpectJacobianMatchesFiniteDifferences(*kin_, kin_->LinkIndex("panda_hand"),
                                         {0, 1, 2, 3, 4, 5, 6}, 50);
  EXPECT_EQ(kin_->acceleration().norm(), 0.0);  // no limits file
}

TEST_F(PandaKinematicsTest, SrdfOfMotionBenchMaker) {
  absl::StatusOr<Srdf> srdf = LoadSrdf(PandaDir() + "/panda.srdf", *robot_);
  ASSERT_TRUE(srdf.ok()) << srdf.status();
  const std::vector<std::string> arm = {"panda_joint1", "panda_joint2", "panda_joint3",
                                        "panda_joint4", "panda_joint5", "panda_joint6",
                                        "panda_joint7"};
  ASSERT_EQ(srdf->groups.size(), 3u);
  EXPECT_EQ(srdf->groups.at("panda_arm"), arm);
  EXPECT_TRUE(srdf->groups.at("hand").empty());  // finger joints are fixed in this URDF
  EXPECT_EQ(srdf->groups.at("panda_arm_hand"), arm);
  EXPECT_EQ(srdf->group_tips.at("panda_arm"), "panda_link8");
  EXPECT_EQ(srdf->group_tips.at("panda_arm_hand"), "panda_link8");  // from its one chain subgroup
  EXPECT_EQ(srdf->group_tips.count("hand"), 0u);
  ASSERT_EQ(srdf->disabled_collisions.size(), 34u);
  EXPECT_EQ(srdf->disabled_collisions.front(),
            std::make_pair(std::string("panda_link0"), std::string("panda_link1")));
  EXPECT_EQ(srdf->disabled_collisions.back(),
            std::make_pair(std::string("panda_link7"), std::string("panda_rightfinger")));
  ASSERT_EQ(srdf->group_states.size(), 5u);
  EXPECT_EQ(srdf->group_state_groups.at("ready"), "panda_arm");
  EXPECT_EQ(srdf->group_states.at("ready").size(), 7u);
  EXPECT_DOUBLE_EQ(srdf->group_states.at("ready").at("panda_joint4"), -2.356);
  EXPECT_DOUBLE_EQ(srdf->group_states.at("transport").at("panda_joint2"), -0.5599);
  EXPECT_TRUE(srdf->group_states.at("open").empty());  // fixed finger joints are dropped
  EXPECT_EQ(srdf->group_state_groups.at("close"), "hand");

  kin_->AddGroups(srdf->groups, srdf->group_tips);
  EXPECT_EQ(*kin_->Group("panda_arm"), (std::vector<int>{0, 1, 2, 3, 4, 5, 6}));
  EXPECT_EQ(kin_->GroupTip("panda_arm"), "panda_link8");
  EXPECT_TRUE(kin_->Group("hand")->empty());
}

TEST_F(PandaKinematicsTest, IkRoundTrips) {
  absl::StatusOr<Srdf> srdf = LoadSrdf(PandaDir() + "/panda.srdf", *robot_);
  ASSERT_TRUE(srdf.ok()) << srdf.status();
  kin_->AddGroups(srdf->groups, srdf->group_tips);
  const std::vector<int> group = *kin_->Group("panda_arm");
  for (const std::string& tip : {kin_->GroupTip("panda_arm"), std::string("panda_hand")}) {
    for (bool nearby : {true, false}) {
      const RoundTripStats s = IkRoundTrips(*kin_, group, kin_->LinkIndex(tip), 250, nearby);
      std::cout << "panda_arm/" << tip << ", " << (nearby ? "nearby" : "random")
                << " seeds: solved " << s.solved << " of " << s.total << "\n";
      EXPECT_GE(s.solved, 0.99 * s.total)
          << tip << (nearby ? " nearby" : " random") << " seeds: " << s.solved << " of " << s.total;
    }
  }
}

TEST_F(PandaKinematicsTest, SrdfErrorsNameTheElementAndValue) {
  struct Case {
    std::string body;
    std::string fragment;
  };
  const std::vector<Case> cases = {
      {R"(<group name="g"><chain base_link="panda_link0" tip_link="panda_link99"/></group>)",
       "tip_link 'panda_link99' is not a link"},
      {R"(<group name="g"><chain base_link="panda_link5" tip_link="panda_link2"/></group>)",
       "base_link 'panda_link5' is not an ancestor of tip_link 'panda_link2'"},
      {R"(<group name="g"><chain base_link="panda_link0"/></group>)", "needs attribute 'tip_link'"},
      {R"(<group name="g"><joint name="elbow"/></group>)", "name 'elbow' is not a joint"},
      {R"(<group name="g"><link name="wrist"/></group>)", "name 'wrist' is not a link"},
      {R"(<group name="g"><group name="h"/></group>)", "'h'> in group 'g' is not a group"},
      {R"(<group name="g"><group name="g"/></group>)", "'g'> includes itself"},
      {R"(<group name="g"/><group name="g"/>)", "'g'> defined twice"},
      {R"(<group name="g"><bogus/></group>)", "<bogus> in group 'g' unknown"},
      {R"(<group_state name="s" group="nope"/>)", "group 'nope' is not a group"},
      {R"(<group name="g"/><group_state name="s" group="g"><joint name="panda_joint1" value="x"/>
          </group_state>)",
       "value 'x' is not a finite number"},
      {R"(<group name="g"/><group_state name="s" group="g"><joint name="j9" value="1"/>
          </group_state>)",
       "name 'j9' is not a joint"},
      {R"(<disable_collisions link1="panda_link0" link2="panda_link42" reason="Never"/>)",
       "link2 'panda_link42' is not a link"},
      {R"(<disable_collisions link1="panda_link0"/>)", "needs attribute 'link2'"},
  };
  for (const Case& c : cases) {
    const absl::StatusOr<Srdf> s = Load("<robot name=\"panda\">\n" + c.body + "\n</robot>");
    ASSERT_FALSE(s.ok()) << c.body;
    EXPECT_EQ(s.status().code(), absl::StatusCode::kInvalidArgument) << s.status();
    EXPECT_NE(s.status().message().find(c.fragment), std::string::npos)
        << "message: " << s.status().message() << "\nexpected: " << c.fragment;
    EXPECT_NE(s.status().message().find("test.srdf:"), std::string::npos) << s.status();
  }
  const absl::StatusOr<Srdf> malformed = Load("<robot name=\"panda\"><group name=\"g\"></robot>");
  EXPECT_EQ(malformed.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_NE(malformed.status().message().find("malformed XML"), std::string::npos)
      << malformed.status();
  const absl::StatusOr<Srdf> wrong_root = Load("<robott/>");
  EXPECT_EQ(wrong_root.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_NE(wrong_root.status().message().find("must be <robot>"), std::string::npos);
  EXPECT_EQ(LoadSrdf("/nonexistent/x.srdf", *robot_).status().code(), absl::StatusCode::kNotFound);
  // A good minimal file still parses (the cases above fail for their own reason).
  const absl::StatusOr<Srdf> ok = Load(
      R"(<robot name="panda"><group name="g"><link name="panda_link3"/><joint name="panda_joint5"/>
         </group><group name="s"><group name="g"/></group></robot>)");
  ASSERT_TRUE(ok.ok()) << ok.status();
  EXPECT_EQ(ok->groups.at("s"), (std::vector<std::string>{"panda_joint3", "panda_joint5"}));
}

}  // namespace
}  // namespace cell::motion
