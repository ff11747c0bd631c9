// The slip model: the 2.3 kg bracket held at its boss (the closing axis over the centre of
// mass) against held at a lug 75 mm from it, and the model's physics on its own (levers,
// limits, the load along the closing axis).
#include "services/grasp/core/slip.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cstdio>
#include <limits>

#include "services/grasp/core/contact.h"
#include "services/grasp/core/test/geometry_test_util.h"

namespace cell::grasp {
namespace {

using ::testing::HasSubstr;
using ::testing::MatchesRegex;

// The bracket lying flat (X_B_P = identity), picked top down with the robot's gripper.
class BracketSlipTest : public ::testing::Test {
 protected:
  void SetUp() override {
    part_ = std::make_unique<MeshRaycaster>(testing::BracketMesh());
    o_.friction_coefficient = testing::Bracket().material.friction;
  }
  SlipInput Input(const Eigen::Isometry3d& X_P_T, ContactResult* contact) const {
    *contact = AnalyzeContacts(*part_, g_, X_P_T, o_);
    EXPECT_EQ(contact->rejection, Rejection::kNone) << contact->detail;
    SlipInput in;
    in.mass = testing::Bracket().mass;
    in.p_B_com = testing::Bracket().p_P_com;
    in.p_B_contact_mid = 0.5 * (contact->left.p + contact->right.p);
    in.closing_axis_B = X_P_T.linear().col(1);
    in.grip_force = g_.force_max;
    in.friction = o_.friction_coefficient;
    in.patch_radius = contact->patch_radius;
    return in;
  }
  // Top down across P's y at the lug (x = 0.075), the fingertips 2 mm above the plate: the
  // pads hold the ring boss around the bolt hole (the plate below tapers at 27°, outside the
  // friction cone).
  static Eigen::Isometry3d AtTheLug() {
    return testing::TcpPose({0.075, 0, 0.044}, {0, 0, -1}, {0, 1, 0});
  }
  const Gripper g_ = testing::RobotGripper();
  ContactOptions o_;
  std::unique_ptr<MeshRaycaster> part_;
};

const model::GraspAnnotation& Annotation(const std::string& name) {
  for (const model::GraspAnnotation& a : testing::Bracket().grasps) {
    if (a.name == name) return a;
  }
  ADD_FAILURE() << "no annotation " << name;
  static const model::GraspAnnotation none;
  return none;
}

TEST_F(BracketSlipTest, CentredGraspHoldsAndOneAtTheLugSlips) {
  ContactResult centre_contact, lug_contact;
  const SlipInput centre_in = Input(Annotation("boss_top_across").X_P_tcp, &centre_contact);
  const SlipInput lug_in = Input(AtTheLug(), &lug_contact);
  ASSERT_TRUE(lug_contact.found) << lug_contact.detail;
  // The lug grasp's axis is 75 mm from the centre of mass along x.
  EXPECT_NEAR(lug_in.p_B_contact_mid.x(), 0.075, 1e-9);
  const SlipResult centre = CheckSlip(centre_in);
  const SlipResult lug = CheckSlip(lug_in);
  std::printf("centre: torque %.3f / %.3f N·m, force %.1f / %.1f N, margin %.3f\n", centre.torque,
              centre.torque_limit, centre.force, centre.force_limit, centre.margin);
  std::printf("lug:    torque %.3f / %.3f N·m, force %.1f / %.1f N, margin %.3f (%s)\n", lug.torque,
              lug.torque_limit, lug.force, lug.force_limit, lug.margin, lug.detail.c_str());
  EXPECT_EQ(centre.rejection, Rejection::kNone) << centre.detail;
  EXPECT_GT(centre.margin, 0.5);
  EXPECT_LT(lug.margin, centre.margin - 0.4);
  // Held over the centre of mass only the transfer acceleration turns the part.
  const double m = testing::Bracket().mass;
  const Eigen::Vector3d r_centre = centre_in.p_B_com - centre_in.p_B_contact_mid;
  EXPECT_NEAR(r_centre.x(), 0.0, 1e-6);
  EXPECT_NEAR(
      centre.torque,
      m * (kGravity * std::abs(r_centre.x()) + 2.0 * std::hypot(r_centre.x(), r_centre.z())), 1e-9);
  // At the lug the weight's lever is 75 mm (plus the transfer's worst case).
  const Eigen::Vector3d r_lug = lug_in.p_B_com - lug_in.p_B_contact_mid;
  EXPECT_NEAR(lug.torque, m * (kGravity * 0.075 + 2.0 * std::hypot(r_lug.x(), r_lug.z())), 1e-9);
  EXPECT_GT(lug.torque, 10 * centre.torque);
}

TEST_F(BracketSlipTest, LowForceSlipsAndTheDetailNamesTheFailingLimit) {
  ContactResult contact;
  SlipInput lug_in = Input(AtTheLug(), &contact);
  lug_in.grip_force = 30.0;
  const SlipResult lug = CheckSlip(lug_in);
  EXPECT_EQ(lug.rejection, Rejection::kSlipTorque);
  EXPECT_EQ(lug.margin, 0.0);
  EXPECT_THAT(lug.detail, MatchesRegex("slip torque [0-9.]+ N·m > [0-9.]+ N·m"));
  double torque = 0, limit = 0;
  ASSERT_EQ(std::sscanf(lug.detail.c_str(), "slip torque %lf N·m > %lf", &torque, &limit), 2);
  EXPECT_NEAR(torque, lug.torque, 0.005);
  EXPECT_NEAR(limit, lug.torque_limit, 0.005);
  EXPECT_GT(torque, limit);
  // The centred grasp holds at 120 N but not at 20 N (below the weight's 2 μ F as well).
  SlipInput centre_in = Input(Annotation("boss_top_across").X_P_tcp, &contact);
  EXPECT_EQ(CheckSlip(centre_in).rejection, Rejection::kNone);
  centre_in.grip_force = 20.0;
  const SlipResult centre = CheckSlip(centre_in);
  EXPECT_EQ(centre.rejection, Rejection::kSlipTorque);
  EXPECT_GT(centre.force, centre.force_limit);
  EXPECT_THAT(centre.detail, HasSubstr("slip"));
}

TEST(SlipModelTest, LeversLimitsAndTheLoadAlongTheAxis) {
  SlipInput in;
  in.mass = 2.0;
  in.grip_force = 100.0;
  in.friction = 0.5;
  in.patch_radius = 0.01;
  in.transfer_acceleration = 0.0;
  in.closing_axis_B = Eigen::Vector3d::UnitY();
  // Limits: 2 μ F and 2 (2/3) μ F R.
  SlipResult r = CheckSlip(in);
  EXPECT_NEAR(r.force_limit, 100.0, 1e-12);
  EXPECT_NEAR(r.torque_limit, 2.0 * 2.0 / 3.0 * 0.5 * 100.0 * 0.01, 1e-12);
  EXPECT_NEAR(r.torque, 0.0, 1e-12);  // COM at the contacts
  EXPECT_NEAR(r.force, 2.0 * kGravity, 1e-12);
  EXPECT_NEAR(r.margin, 1.0 - 2.0 * kGravity / 100.0, 1e-12);
  // A horizontal lever across the axis: m g d.
  in.p_B_com = Eigen::Vector3d(0.05, 0, 0);
  EXPECT_NEAR(CheckSlip(in).torque, 2.0 * kGravity * 0.05, 1e-12);
  // Along the axis, or straight below it: no torque (the part hangs).
  in.p_B_com = Eigen::Vector3d(0, 0.05, 0);
  EXPECT_NEAR(CheckSlip(in).torque, 0.0, 1e-12);
  in.p_B_com = Eigen::Vector3d(0, 0, -0.05);
  EXPECT_NEAR(CheckSlip(in).torque, 0.0, 1e-12);
  // ... except for the transfer acceleration in its worst direction.
  in.transfer_acceleration = 3.0;
  EXPECT_NEAR(CheckSlip(in).torque, 2.0 * 3.0 * 0.05, 1e-12);
  // A vertical closing axis: the weight presses on the lower pad, friction holds only the
  // transfer's load.
  in.closing_axis_B = Eigen::Vector3d(0, 0, 2);  // not unit: normalised
  in.p_B_com = Eigen::Vector3d::Zero();
  EXPECT_NEAR(CheckSlip(in).force, 2.0 * 3.0, 1e-12);
  // No grip at all: the part falls.
  in.grip_force = 0.0;
  r = CheckSlip(in);
  EXPECT_EQ(r.rejection, Rejection::kSlipTorque);
  EXPECT_EQ(r.margin, 0.0);
  EXPECT_THAT(r.detail, HasSubstr("slip force"));
}

}  // namespace
}  // namespace cell::grasp

namespace cell::grasp {
namespace {

// Straight below the jaws at the grasp, the part hangs without torque; carried with the hand
// pitched 90° about the axis across the jaws' plane, the same lever is horizontal: m g d.
TEST(SlipModelTest, CarriedWithTheHandTurnedTheHangingPartTwists) {
  SlipInput in;
  in.mass = 2.0;
  in.grip_force = 100.0;
  in.friction = 0.5;
  in.patch_radius = 0.01;
  in.transfer_acceleration = 0.0;
  in.closing_axis_B = Eigen::Vector3d::UnitY();
  in.p_B_com = Eigen::Vector3d(0, 0, -0.05);
  const Eigen::Matrix3d R_grasp = Eigen::Matrix3d::Identity();
  EXPECT_EQ(CheckSlipCarried(in, R_grasp, std::nullopt).rejection, Rejection::kNone);
  // Turned about the closing axis (y): the lever swings from below to beside the axis.
  const Eigen::Matrix3d R_carry = Eigen::AngleAxisd(M_PI / 2, Eigen::Vector3d::UnitY()).matrix();
  const SlipResult carried = CheckSlipCarried(in, R_grasp, R_carry);
  EXPECT_NEAR(carried.torque, 2.0 * kGravity * 0.05, 1e-9);  // at the carry orientation
  EXPECT_EQ(carried.rejection, Rejection::kSlipTorque);
  EXPECT_THAT(carried.detail, HasSubstr("turned 90° towards the carry posture"));
  // Turned about the vertical: gravity's lever stays where it was.
  const Eigen::Matrix3d R_yaw = Eigen::AngleAxisd(1.2, Eigen::Vector3d::UnitZ()).matrix();
  const SlipResult yawed = CheckSlipCarried(in, R_grasp, R_yaw);
  EXPECT_EQ(yawed.rejection, Rejection::kNone);
  EXPECT_NEAR(yawed.torque, 0.0, 1e-9);
  // Half-way turns count too: the worst orientation wins, here the last.
  in.p_B_com = Eigen::Vector3d(0.01, 0, -0.05);
  EXPECT_GE(CheckSlipCarried(in, R_grasp, R_carry).torque, CheckSlip(in).torque);
}

}  // namespace
}  // namespace cell::grasp
