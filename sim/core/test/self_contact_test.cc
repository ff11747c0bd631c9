// The arm moving a few millimetres from the torso (bin_view keeps the upper arm 5 mm from the
// chest) is not pushed by contacts that are not there: Bullet's multipoint manifolds used to
// add robot self-contact points off the shapes, and the solver pushed the arm away with
// hundreds of newtons (PhysicsWorld drops them, world.cc).
#include <cmath>

#include "gtest/gtest.h"
#include "sim/core/robot_sim.h"
#include "sim/core/test/sim_test_util.h"

namespace cell::sim {
namespace {

TEST(SelfContactTest, AnUpperArmFiveMillimetresFromTheChestIsNotPushedAway) {
  RobotSimOptions o = testing::TestOptions();
  o.default_parts = {};
  auto sim = RobotSim::Create(o);
  ASSERT_TRUE(sim.ok()) << sim.status();
  RobotSim& s = **sim;
  // Reaching across the body into the bin (a pick of the grasp benchmark): the top of the upper
  // arm's cylinder 5 mm from the chest box's edge (the motion model's exact distance).
  Eigen::VectorXd q(9);
  q << 0.54392, 2.57655, 0.00103, 2.59767, 2.21110, -1.49420, -0.88296, 2.24742, 0.04350;
  ASSERT_TRUE(s.TeleportArm(q).ok());
  // Held there, then a small sweep of the shoulder and the elbow around it.
  s.AdvanceForTest(0.5);
  const std::vector<int> arm = testing::ArmIndices(s.robot());
  std::vector<Eigen::VectorXd> goals;
  for (int k = 0; k < 4; ++k) {
    Eigen::VectorXd g = q;
    g[arm[0]] += (k % 2 == 0 ? 0.15 : -0.15);  // waist
    g[arm[4]] += (k % 2 == 0 ? 0.15 : -0.15);  // elbow
    goals.push_back(g);
  }
  goals.push_back(q);
  const ExecutionProgress p =
      testing::Execute(s, testing::ArmMove(s.robot(), s.Snapshot().q, goals, 1.0));
  EXPECT_EQ(p.outcome, ExecutionOutcome::kSucceeded) << p.message;
  EXPECT_EQ(s.Truth().robot_collisions, 0u);
}

TEST(SelfContactTest, AnUpperArmDrivenIntoTheChestStillCollides) {
  RobotSimOptions o = testing::TestOptions();
  o.default_parts = {};
  auto sim = RobotSim::Create(o);
  ASSERT_TRUE(sim.ok()) << sim.status();
  RobotSim& s = **sim;
  Eigen::VectorXd q(9);
  q << 0.54392, 2.57655, 0.00103, 2.59767, 2.21110, -1.49420, -0.88296, 2.24742, 0.04350;
  ASSERT_TRUE(s.TeleportArm(q).ok());
  s.AdvanceForTest(0.2);
  Eigen::VectorXd into = q;
  into[testing::ArmIndices(s.robot())[2]] -= 0.4;  // the shoulder swings the arm inwards
  const ExecutionProgress p =
      testing::Execute(s, testing::ArmMove(s.robot(), s.Snapshot().q, {into}, 1.0));
  EXPECT_GT(s.Truth().robot_collisions, 0u);
  // The blocked motion says where it is blocked and what it pressed on.
  EXPECT_EQ(p.outcome, ExecutionOutcome::kGoalNotReached) << p.message;
  EXPECT_NE(p.message.find("arm_joint_2 off by"), std::string::npos) << p.message;
  EXPECT_NE(p.message.find("pressed on torso ~ arm_link_3"), std::string::npos) << p.message;
  std::printf("%s\n", p.message.c_str());
}

}  // namespace
}  // namespace cell::sim
