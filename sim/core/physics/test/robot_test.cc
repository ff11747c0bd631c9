// The robot multibody on its own (an empty cell): kinematics against the model, PD + gravity
// hold, joint limits, the mimic finger, the kinematic base.
#include <cmath>
#include <random>

#include "gtest/gtest.h"
#include "sim/core/physics/test/test_util.h"
#include "sim/core/physics/world.h"

namespace cell::sim {
namespace {

using testing::LoadRobot;

class RobotTest : public ::testing::Test {
 protected:
  void SetUp() override {
    auto robot = LoadRobot();
    ASSERT_TRUE(robot.ok()) << robot.status();
    robot_ = *robot;
    auto world = PhysicsWorld::Create(*robot_, cell_, parts_, PhysicsOptions{});
    ASSERT_TRUE(world.ok()) << world.status();
    world_ = std::move(*world);
  }

  Eigen::VectorXd HoldTorques(const Eigen::VectorXd& q_ref, bool gravity) const {
    return testing::HoldTorques(*robot_, *world_, q_ref, gravity);
  }
  Eigen::VectorXd ArmForward() const { return testing::ArmForward(*robot_); }
  int IndexOf(const std::string& joint) const { return testing::IndexOf(*robot_, joint); }

  const model::RobotModel* robot_ = nullptr;
  model::CellDescription cell_;
  model::PartLibrary parts_;
  std::unique_ptr<PhysicsWorld> world_;
};

TEST_F(RobotTest, JointVectorsAreOverTheActuatedJoints) {
  ASSERT_EQ(robot_->actuated_joints().size(), 9u);
  EXPECT_EQ(world_->JointPositions().size(), 9);
  EXPECT_EQ(world_->JointVelocities().size(), 9);
  EXPECT_EQ(IndexOf("finger_right"), -1);
}

TEST_F(RobotTest, LinkPosesMatchTheModelsForwardKinematics) {
  const Eigen::Isometry3d X_W_base =
      Eigen::Translation3d(1.5, -0.4, 0.01) * Eigen::AngleAxisd(0.7, Eigen::Vector3d::UnitZ());
  world_->SetBasePose(X_W_base);
  EXPECT_LT((world_->BasePose().matrix() - X_W_base.matrix()).norm(), 1e-12);
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  for (int sample = 0; sample < 6; ++sample) {
    Eigen::VectorXd q = Eigen::VectorXd::Zero(9);
    if (sample > 0) {
      for (int i = 0; i < q.size(); ++i) {
        const model::JointLimits& l = robot_->FindJoint(robot_->actuated_joints()[i])->limits;
        q[i] = l.lower + (l.upper - l.lower) * unit(rng);
      }
    }
    world_->SetJointState(q);
    EXPECT_EQ(world_->JointPositions(), q);
    EXPECT_EQ(world_->JointVelocities(), Eigen::VectorXd::Zero(9));
    for (const model::Link& link : robot_->links()) {
      auto X_base_link = robot_->ForwardKinematics(q, link.name);
      ASSERT_TRUE(X_base_link.ok()) << X_base_link.status();
      const Eigen::Isometry3d expected = X_W_base * *X_base_link;
      const Eigen::Isometry3d actual = world_->LinkPose(link.name);
      EXPECT_LT((actual.translation() - expected.translation()).norm(), 1e-9)
          << link.name << " sample " << sample;
      EXPECT_LT((actual.linear() - expected.linear()).norm(), 1e-9)
          << link.name << " sample " << sample;
    }
  }
}

TEST_F(RobotTest, HoldsPoseUnderPdAndGravityCompensation) {
  const Eigen::VectorXd q_ref = ArmForward();
  world_->SetJointState(q_ref);
  for (int i = 0; i < 1000; ++i) {
    world_->SetJointTorques(HoldTorques(q_ref, /*gravity=*/true));
    world_->Step();
  }
  EXPECT_NEAR(world_->time(), 2.0, 1e-12);
  const Eigen::VectorXd q = world_->JointPositions();
  EXPECT_LT((q - q_ref).cwiseAbs().maxCoeff(), 1e-3) << (q - q_ref).transpose();
  auto X_base_tcp = robot_->ForwardKinematics(q_ref, "tcp");
  ASSERT_TRUE(X_base_tcp.ok());
  EXPECT_LT((world_->LinkPose("tcp").translation() - X_base_tcp->translation()).norm(), 1e-3);

  // Without the gravity term the same PD sags: the gravity torques above are what Bullet needs.
  for (int i = 0; i < 1000; ++i) {
    world_->SetJointTorques(HoldTorques(q_ref, /*gravity=*/false));
    world_->Step();
  }
  EXPECT_GT((world_->JointPositions() - q_ref).cwiseAbs().maxCoeff(), 5e-3);
}

TEST_F(RobotTest, JointLimitsHoldAgainstFullEffort) {
  const Eigen::VectorXd q_ref = ArmForward();
  world_->SetJointState(q_ref);
  const int elbow = IndexOf("arm_joint_4");
  const int finger = IndexOf("finger_left");
  const model::Joint* elbow_joint = robot_->FindJoint("arm_joint_4");
  const model::Joint* finger_joint = robot_->FindJoint("finger_left");
  double elbow_min = 1e9;
  double finger_max = -1e9;
  for (int i = 0; i < 750; ++i) {
    Eigen::VectorXd tau = HoldTorques(q_ref, true);
    tau[elbow] = -10 * elbow_joint->limits.effort;  // clamped to the effort limit
    tau[finger] = finger_joint->limits.effort;      // open as hard as possible
    world_->SetJointTorques(tau);
    world_->Step();
    elbow_min = std::min(elbow_min, world_->JointPositions()[elbow]);
    finger_max = std::max(finger_max, world_->JointPositions()[finger]);
  }
  // Slammed into at full effort with no damping (the elbow reaches ~25 rad/s), the limits hold
  // without overshoot or chatter.
  EXPECT_GT(elbow_min, elbow_joint->limits.lower - 1e-4);
  EXPECT_NEAR(world_->JointPositions()[elbow], elbow_joint->limits.lower, 1e-4);
  EXPECT_LT(finger_max, finger_joint->limits.upper + 1e-4);
  EXPECT_NEAR(world_->JointPositions()[finger], finger_joint->limits.upper, 1e-4);

  // The mimic jaw follows: both jaws are the same distance from the tcp.
  const Eigen::Isometry3d X_tcp_W = world_->LinkPose("tcp").inverse();
  const double y_left = (X_tcp_W * world_->LinkPose("finger_left_link")).translation().y();
  const double y_right = (X_tcp_W * world_->LinkPose("finger_right_link")).translation().y();
  EXPECT_NEAR(y_left, finger_joint->limits.upper, 1e-3);
  EXPECT_NEAR(y_left, -y_right, 2e-4);
}

TEST_F(RobotTest, KinematicBaseCarriesTheArmAndTeleportsOnLargeJumps) {
  const Eigen::VectorXd q_ref = ArmForward();
  world_->SetJointState(q_ref);
  // Walk 0.3 m along x at 0.3 m/s, one pose per step, with the arm held.
  Eigen::Isometry3d X_W_base = Eigen::Isometry3d::Identity();
  for (int i = 0; i < 500; ++i) {
    X_W_base.translation().x() = 0.3 * (i + 1) / 500.0;
    world_->SetBasePose(X_W_base);
    world_->SetJointTorques(HoldTorques(q_ref, true));
    world_->Step();
  }
  EXPECT_LT((world_->BasePose().translation() - Eigen::Vector3d(0.3, 0, 0)).norm(), 1e-12);
  EXPECT_LT((world_->JointPositions() - q_ref).cwiseAbs().maxCoeff(), 5e-3);
  // A turn of 1 rad in one step is a teleport: the arm does not feel it (as walking, 500 rad/s
  // of base rotation would fling it).
  X_W_base = X_W_base * Eigen::AngleAxisd(1.0, Eigen::Vector3d::UnitZ());
  world_->SetBasePose(X_W_base);
  world_->SetJointTorques(HoldTorques(q_ref, true));
  world_->Step();
  EXPECT_LT(world_->JointVelocities().cwiseAbs().maxCoeff(), 0.05);
}

TEST_F(RobotTest, ArmSwungIntoTheTorsoStopsAgainstIt) {
  // Non-adjacent links collide with each other: adducting the hanging arm (toward -0.6 rad)
  // runs it into the robot's own body.
  Eigen::VectorXd q_ref = Eigen::VectorXd::Zero(9);
  world_->SetJointState(q_ref);
  const int j2 = IndexOf("arm_joint_2");
  q_ref[j2] = robot_->FindJoint("arm_joint_2")->limits.lower;
  for (int i = 0; i < 500; ++i) {
    world_->SetJointTorques(HoldTorques(q_ref, true));
    world_->Step();
  }
  EXPECT_GT(world_->JointPositions()[j2], -0.1);
  bool chest = false;
  for (const Contact& c : world_->Contacts()) {
    // An arm link against the robot's own body (chest or walking base): non-adjacent links of
    // one robot collide.
    const bool body_a = c.body_a == "link:torso" || c.body_a == "link:base_link";
    const bool body_b = c.body_b == "link:torso" || c.body_b == "link:base_link";
    chest |= (body_a && c.body_b.rfind("link:arm_link_", 0) == 0) ||
             (body_b && c.body_a.rfind("link:arm_link_", 0) == 0);
  }
  EXPECT_TRUE(chest) << [&] {
    std::string s;
    for (const Contact& c : world_->Contacts()) s += c.body_a + "~" + c.body_b + " ";
    return s;
  }();
}

}  // namespace
}  // namespace cell::sim
