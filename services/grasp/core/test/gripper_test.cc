// The gripper model: read from the humanoid's URDF (stroke, force, pads, housing), placed at a
// TCP pose (the right finger mirrors the left), and validated field by field.
#include "services/grasp/core/gripper.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <limits>

#include "services/grasp/core/test/geometry_test_util.h"

namespace cell::grasp {
namespace {

using ::testing::HasSubstr;

TEST(GripperFromRobotTest, ReadsStrokeForcePadsAndHousing) {
  const Gripper g = testing::RobotGripper();
  EXPECT_EQ(g.name, "parallel_90");
  EXPECT_NEAR(g.width_min, 0.0, 1e-12);
  EXPECT_NEAR(g.width_max, 0.09, 1e-12);
  EXPECT_NEAR(g.force_max, 120.0, 1e-12);
  EXPECT_NEAR(g.speed_max, 0.3, 1e-12);
  EXPECT_NEAR(g.pad_length, 0.07, 1e-9);
  EXPECT_NEAR(g.pad_width, 0.02, 1e-9);
  EXPECT_NEAR(g.pad_center_z, -0.015, 1e-6);
  // The TCP is 0.12 m out of the palm, the palm 0.02 m beyond the flange along its z (the palm
  // joint turns it by π about x).
  EXPECT_NEAR(g.X_flange_tcp.translation().norm(), 0.14, 1e-6);
  // Housing: the palm box and the camera box, both in T.
  ASSERT_EQ(g.palm.size(), 2u);
  int cameras = 0;
  for (const model::PlacedShape& s : g.palm) {
    ASSERT_EQ(s.shape.type, model::ShapeType::kBox);
    Eigen::Vector3d sorted = s.shape.size;
    std::sort(sorted.data(), sorted.data() + 3);
    if (sorted.isApprox(Eigen::Vector3d(0.025, 0.025, 0.09), 1e-9)) ++cameras;
  }
  EXPECT_EQ(cameras, 1);
  // The palm box's face towards the part is where the pads start (T z = -0.05).
  const model::PlacedShape& palm = g.palm.front();
  EXPECT_NEAR(palm.X_parent_shape.translation().z() + 0.5 * palm.shape.size.z(), -0.05, 1e-6);
  // The finger in L: its contact face at y = 0, the jaw 12 mm thick behind it.
  ASSERT_EQ(g.finger.size(), 1u);
  const model::PlacedShape& finger = g.finger.front();
  EXPECT_NEAR(finger.X_parent_shape.translation().y() - 0.5 * finger.shape.size.y(), 0.0, 1e-9);
  EXPECT_NEAR(finger.shape.size.y(), 0.012, 1e-9);
  EXPECT_TRUE(ValidateGripper(g, "gripper").ok());
}

TEST(GripperFromRobotTest, MissingJointIsNotFound) {
  std::unique_ptr<model::RobotModel> robot = testing::LoadRobot();
  ASSERT_NE(robot, nullptr);
  GripperFromRobotOptions o;
  o.finger_joint = "no_such_joint";
  const absl::StatusOr<Gripper> g = GripperFromRobot(*robot, o);
  EXPECT_EQ(g.status().code(), absl::StatusCode::kNotFound);
  EXPECT_THAT(g.status().message(), HasSubstr("no_such_joint"));
  o = GripperFromRobotOptions();
  o.housing_links.push_back("no_such_link");
  EXPECT_THAT(GripperFromRobot(*robot, o).status().message(), HasSubstr("no_such_link"));
}

TEST(PlaceGripperTest, RightFingerMirrorsTheLeft) {
  const Gripper g = testing::RobotGripper();
  Eigen::Isometry3d X_A_T = Eigen::Isometry3d::Identity();
  X_A_T.linear() = Eigen::AngleAxisd(0.7, Eigen::Vector3d(1, 2, 3).normalized()).toRotationMatrix();
  X_A_T.translation() = Eigen::Vector3d(0.3, -0.2, 0.5);
  const double width = 0.05;
  const PlacedGripper placed = PlaceGripper(g, X_A_T, width);
  ASSERT_EQ(placed.left.size(), 1u);
  ASSERT_EQ(placed.right.size(), 1u);
  ASSERT_EQ(placed.palm.size(), g.palm.size());
  const Eigen::Isometry3d X_T_A = X_A_T.inverse();
  const Eigen::Vector3d left = X_T_A * placed.left[0].X_parent_shape.translation();
  const Eigen::Vector3d right = X_T_A * placed.right[0].X_parent_shape.translation();
  EXPECT_NEAR(left.y(), 0.5 * width + 0.006, 1e-9);
  EXPECT_NEAR(right.y(), -(0.5 * width + 0.006), 1e-9);
  EXPECT_NEAR(left.x(), right.x(), 1e-9);
  EXPECT_NEAR(left.z(), right.z(), 1e-9);
  EXPECT_NEAR(left.z(), g.pad_center_z, 1e-9);
  // Both jaws stay rotations (a mirror must not flip the handedness of a shape's frame).
  EXPECT_NEAR(placed.right[0].X_parent_shape.linear().determinant(), 1.0, 1e-9);
  // The palm follows the TCP pose.
  EXPECT_TRUE(placed.palm[0].X_parent_shape.isApprox(X_A_T * g.palm[0].X_parent_shape, 1e-12));
  EXPECT_NEAR(LeftFingerPose(g, width).translation().y(), 0.5 * width, 1e-12);
}

struct BadField {
  const char* field;
  std::function<void(Gripper&)> spoil;
};

TEST(ValidateGripperTest, RejectsEachBadFieldByName) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const std::vector<BadField> cases = {
      {"gripper.name", [](Gripper& g) { g.name.clear(); }},
      {"gripper.width_min", [](Gripper& g) { g.width_min = -0.01; }},
      {"gripper.width_max", [](Gripper& g) { g.width_max = g.width_min; }},
      {"gripper.width_max", [nan](Gripper& g) { g.width_max = nan; }},
      {"gripper.force_max", [](Gripper& g) { g.force_max = 0; }},
      {"gripper.speed_max", [](Gripper& g) { g.speed_max = -1; }},
      {"gripper.x_flange_tcp", [nan](Gripper& g) { g.X_flange_tcp.translation().x() = nan; }},
      {"gripper.palm", [](Gripper& g) { g.palm.clear(); }},
      {"gripper.finger", [](Gripper& g) { g.finger.clear(); }},
      {"gripper.finger[0].pose", [nan](Gripper& g) { g.finger[0].X_parent_shape(0, 3) = nan; }},
      {"gripper.palm[0].box.size", [](Gripper& g) { g.palm[0].shape.size.y() = 0; }},
      {"gripper.pad_length", [](Gripper& g) { g.pad_length = 0; }},
      {"gripper.pad_width", [nan](Gripper& g) { g.pad_width = nan; }},
      {"gripper.friction_coefficient", [](Gripper& g) { g.friction_coefficient = -0.1; }},
      {"gripper.pad_center_z", [nan](Gripper& g) { g.pad_center_z = nan; }},
  };
  for (const BadField& c : cases) {
    Gripper g = testing::RobotGripper();
    ASSERT_FALSE(g.palm.empty());
    c.spoil(g);
    const absl::Status s = ValidateGripper(g, "gripper");
    EXPECT_EQ(s.code(), absl::StatusCode::kInvalidArgument) << c.field;
    EXPECT_THAT(s.message(), HasSubstr(c.field)) << s;
  }
}

}  // namespace
}  // namespace cell::grasp
