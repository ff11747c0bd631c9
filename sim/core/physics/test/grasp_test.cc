// Grasping through contact and friction: the force-limited gripper closes on a bracket lying
// on the floor, the arm lifts it (and the robot walks with it). Enough finger force holds the
// 2.3 kg part; too little lets it slip out.
#include <algorithm>
#include <cmath>

#include "gtest/gtest.h"
#include "sim/core/physics/test/test_util.h"
#include "sim/core/physics/world.h"

namespace cell::sim {
namespace {

using testing::ArmForward;
using testing::ExtremeZ;
using testing::FindPart;
using testing::HoldTorques;
using testing::IndexOf;
using testing::LoadModels;
using testing::Models;
using testing::PoseAbove;
using testing::SettleParts;

constexpr char kPart[] = "bracket";

struct Outcome {
  double jaw = 0.0;         // finger_left opening once closed, m
  double half_width = 0.0;  // the grasp annotation's width / 2, m
  double rise = 0.0;        // how far the part went up, m
  double drift = 0.0;       // how far the part moved in the hand, m
  double left_force = 0.0;  // contact normal forces jaw / part at the end, N
  double right_force = 0.0;
};

class GraspTest : public ::testing::Test {
 protected:
  void SetUp() override {
    auto models = LoadModels();
    ASSERT_TRUE(models.ok()) << models.status();
    m_ = *models;
    part_ = m_->parts.Find(kPart);
    ASSERT_NE(part_, nullptr);
  }

  // Closes the gripper with `force` per jaw on a bracket lying on the floor, lifts it 8 cm
  // with the elbow and wrist, and (walk) walks 0.3 m sideways with it.
  Outcome Run(double force, bool walk) {
    Outcome out;
    auto created = PhysicsWorld::Create(m_->robot, m_->cell, m_->parts, PhysicsOptions{});
    EXPECT_TRUE(created.ok()) << created.status();
    if (!created.ok()) return out;
    PhysicsWorld& world = **created;
    const model::RobotModel& robot = m_->robot;
    // Open floor between the loading table and the east fence.
    auto id = world.AddPart(kPart, PoseAbove(*part_, 3.05, 1.0, 0.0, 0.005));
    EXPECT_TRUE(id.ok());
    EXPECT_TRUE(SettleParts(world, 3.0));
    const Eigen::Isometry3d X_W_part = FindPart(world, *id).X_W_part;

    // The annotated grasp that approaches most nearly straight down with the part at rest.
    const int finger = IndexOf(robot, "finger_left");
    const double max_open = robot.FindJoint("finger_left")->limits.upper;
    const model::GraspAnnotation* grasp = nullptr;
    double best = -2.0;
    for (const model::GraspAnnotation& g : part_->grasps) {
      if (g.width / 2 + 0.01 > max_open) continue;
      const double down = -(X_W_part.linear() * g.X_P_tcp.linear().col(2)).z();
      if (down > best + 1e-6 || (std::abs(down - best) <= 1e-6 && g.quality > grasp->quality)) {
        best = down;
        grasp = &g;
      }
    }
    EXPECT_NE(grasp, nullptr);
    if (grasp == nullptr) return out;
    EXPECT_GT(best, 0.9) << grasp->name;
    out.half_width = grasp->width / 2;

    // Stand the (kinematic) base so that the tcp is on the grasp with the jaws 10 mm wider
    // than the part; below the floor if need be, the base collides with parts only.
    Eigen::VectorXd q = ArmForward(robot);
    q[finger] = grasp->width / 2 + 0.01;
    const Eigen::Isometry3d X_base_tcp = *robot.ForwardKinematics(q, "tcp");
    Eigen::Isometry3d X_W_base = X_W_part * grasp->X_P_tcp * X_base_tcp.inverse();
    // Keep the fingertips 3 mm off the floor.
    double lowest = 1e9;
    for (const char* jaw : {"finger_left_link", "finger_right_link"}) {
      const model::Link* link = robot.FindLink(jaw);
      lowest = std::min(lowest,
                        ExtremeZ(link->collision, X_W_base * *robot.ForwardKinematics(q, jaw), -1));
    }
    if (lowest < 0.003) X_W_base.translation().z() += 0.003 - lowest;
    world.SetBasePose(X_W_base);
    world.SetJointState(q);

    auto control = [&](const Eigen::VectorXd& q_ref, double finger_tau) {
      Eigen::VectorXd tau = HoldTorques(robot, world, q_ref);
      tau[finger] = finger_tau;
      world.SetJointTorques(tau);
      world.Step();
    };
    // Close at 0.1 m/s (a velocity servo limited to 5 N), then ramp up to `force`.
    for (int i = 0; i < 150; ++i) {
      const double v = world.JointVelocities()[finger];
      control(q, std::clamp(30.0 * (-0.1 - v), -5.0, 5.0));
    }
    for (int i = 0; i < 150; ++i) control(q, -5.0 - (force - 5.0) * std::min(1.0, i / 100.0));
    out.jaw = world.JointPositions()[finger];
    const Eigen::Isometry3d X_tcp_part_0 =
        world.LinkPose("tcp").inverse() * FindPart(world, *id).X_W_part;
    const double z0 = FindPart(world, *id).X_W_part.translation().z();

    // Lift: the forearm swings up 0.3 rad, the wrist keeps the hand vertical.
    Eigen::VectorXd dq = Eigen::VectorXd::Zero(q.size());
    dq[IndexOf(robot, "arm_joint_4")] = 0.3;
    dq[IndexOf(robot, "arm_joint_6")] = -0.3;
    for (int i = 0; i <= 500; ++i) control(q + 0.5 * (1 - std::cos(M_PI * i / 500)) * dq, -force);
    for (int i = 0; i < 250; ++i) control(q + dq, -force);
    if (walk) {
      for (int i = 1; i <= 500; ++i) {
        Eigen::Isometry3d X = X_W_base;
        X.translation().y() += 0.3 * 0.5 * (1 - std::cos(M_PI * i / 500));
        world.SetBasePose(X);
        control(q + dq, -force);
      }
      for (int i = 0; i < 250; ++i) control(q + dq, -force);
    }
    const PartBody end = FindPart(world, *id);
    out.rise = end.X_W_part.translation().z() - z0;
    out.drift = ((world.LinkPose("tcp").inverse() * end.X_W_part).translation() -
                 X_tcp_part_0.translation())
                    .norm();
    const std::string part_name = "part:" + std::to_string(*id);
    for (const Contact& c : world.Contacts()) {
      for (const char* jaw : {"link:finger_left_link", "link:finger_right_link"}) {
        if ((c.body_a == jaw && c.body_b == part_name) ||
            (c.body_b == jaw && c.body_a == part_name)) {
          (std::string(jaw) == "link:finger_left_link" ? out.left_force : out.right_force) +=
              c.normal_force;
        }
      }
    }
    return out;
  }

  const Models* m_ = nullptr;
  const model::PartType* part_ = nullptr;
};

TEST_F(GraspTest, EnoughForceHoldsThePartThroughTheLift) {
  const Outcome out = Run(/*force=*/120.0, /*walk=*/false);
  EXPECT_NEAR(out.jaw, out.half_width, 3e-3);  // closed on the part at its annotated width
  EXPECT_GT(out.rise, 0.06);
  EXPECT_LT(out.drift, 0.005);
  EXPECT_NEAR(out.left_force, 120.0, 36.0);
  EXPECT_NEAR(out.right_force, 120.0, 36.0);
}

TEST_F(GraspTest, TooLittleForceLetsThePartSlip) {
  // 2 jaws x 8 N x mu ~0.6 is well under the part's weight (22.6 N).
  const Outcome out = Run(/*force=*/8.0, /*walk=*/false);
  EXPECT_NEAR(out.jaw, out.half_width, 3e-3);
  EXPECT_LT(out.rise, 0.01);
  EXPECT_GT(out.drift, 0.05);
}

TEST_F(GraspTest, HeldPartIsCarriedWhenTheRobotWalks) {
  const Outcome out = Run(/*force=*/120.0, /*walk=*/true);
  EXPECT_GT(out.rise, 0.06);
  EXPECT_LT(out.drift, 0.005);
}

}  // namespace
}  // namespace cell::sim
