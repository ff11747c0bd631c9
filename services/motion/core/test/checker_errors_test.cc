// Invalid scenes and robots are INVALID_ARGUMENT / NOT_FOUND naming the offending entry;
// adjacency and SRDF pairs are never checked.
#include "gtest/gtest.h"
#include "services/motion/core/collision_checker.h"
#include "services/motion/core/fcl_baseline_checker.h"
#include "services/motion/core/test/checker_test_util.h"

namespace cell::motion {
namespace {

using testing::BoxObstacle;
using testing::BoxShape;
using testing::Humanoid;
using testing::Panda;

void ExpectError(const SceneGeometry& scene, absl::StatusCode code, const std::string& fragment) {
  const absl::StatusOr<std::unique_ptr<CollisionChecker>> c =
      CollisionChecker::Create(*Panda().model, scene);
  ASSERT_FALSE(c.ok()) << fragment;
  EXPECT_EQ(c.status().code(), code) << c.status();
  EXPECT_NE(c.status().message().find(fragment), std::string::npos) << c.status();
  const auto b = FclBaselineChecker::Create(*Panda().model, scene);
  ASSERT_FALSE(b.ok());
  EXPECT_EQ(b.status().code(), code);
}

TEST(CheckerErrorsTest, BadScenesNameTheEntry) {
  const Eigen::Isometry3d I = Eigen::Isometry3d::Identity();
  const Eigen::Vector3d size(0.1, 0.1, 0.1);
  SceneGeometry s;
  s.obstacles = {BoxObstacle("shelf", I, size), BoxObstacle("shelf", I, size)};
  ExpectError(s, absl::StatusCode::kInvalidArgument, "'shelf'");
  s.obstacles = {BoxObstacle("panda_link3", I, size)};
  ExpectError(s, absl::StatusCode::kInvalidArgument, "'panda_link3'");
  s.obstacles = {BoxObstacle("flat", I, Eigen::Vector3d(0.1, 0.0, 0.1))};
  ExpectError(s, absl::StatusCode::kInvalidArgument, "obstacle 'flat' shape 0: box size");
  model::PlacedShape mesh;
  mesh.shape.type = model::ShapeType::kMesh;
  mesh.shape.mesh_path = "/nonexistent/part.stl";
  s.obstacles = {{"part", I, {mesh}}};
  ExpectError(s, absl::StatusCode::kNotFound, "/nonexistent/part.stl");
  s.obstacles = {BoxObstacle("shelf", I, size)};
  s.allowed = {{"panda_hand", "shelf_top"}};
  ExpectError(s, absl::StatusCode::kInvalidArgument, "'shelf_top'");
  s.allowed = {};
  s.padding = -0.001;
  ExpectError(s, absl::StatusCode::kInvalidArgument, "padding");
  s.padding = 0;
  s.occupancy_points = {Eigen::Vector3d(1, 1, 1)};
  s.occupancy_resolution = 0;
  ExpectError(s, absl::StatusCode::kInvalidArgument, "occupancy_resolution");
  s.occupancy_resolution = 0.01;
  s.occupancy_points = {Eigen::Vector3d(1, NAN, 1)};
  ExpectError(s, absl::StatusCode::kInvalidArgument, "occupancy point 0");
  s.occupancy_points.clear();
  AttachedBody a;
  a.id = "part";
  a.link = 99;
  a.shapes = {BoxShape(size)};
  s.attached = {a};
  ExpectError(s, absl::StatusCode::kInvalidArgument, "attached body 0 'part': link index 99");
  s.attached[0].link = 3;
  s.attached[0].touch_links = {"gripper_pad"};
  ExpectError(s, absl::StatusCode::kInvalidArgument, "'gripper_pad'");
  s.attached[0].touch_links = {};
  s.attached[0].id = "shelf";
  ExpectError(s, absl::StatusCode::kInvalidArgument, "'shelf'");
}

TEST(CheckerErrorsTest, UnknownLinkInDisabledPairs) {
  const absl::StatusOr<RobotCollisionModel> m =
      RobotCollisionModel::Create(*Panda().robot, {{"panda_link1", "panda_link99"}});
  ASSERT_FALSE(m.ok());
  EXPECT_EQ(m.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_NE(m.status().message().find("'panda_link99'"), std::string::npos) << m.status();
}

TEST(CheckerErrorsTest, AdjacentLinksAndSrdfPairsAreDisabled) {
  const RobotCollisionModel& m = *Panda().model;
  auto disabled = [&](const char* a, const char* b) {
    return m.IsDisabled(m.LinkIndex(a), m.LinkIndex(b));
  };
  EXPECT_TRUE(disabled("panda_link0", "panda_link1"));        // joint
  EXPECT_TRUE(disabled("panda_link7", "panda_hand"));         // fixed chain via panda_link8
  EXPECT_TRUE(disabled("panda_hand", "panda_leftfinger"));    // fixed
  EXPECT_TRUE(disabled("panda_link6", "panda_rightfinger"));  // joint 7, then fixed joints
  EXPECT_TRUE(disabled("panda_link2", "panda_link4"));        // SRDF "Never"
  EXPECT_FALSE(disabled("panda_link5", "panda_hand"));
  EXPECT_FALSE(disabled("panda_link0", "panda_link5"));
  EXPECT_EQ(m.self_pairs().size(), 21u);

  const RobotCollisionModel& h = *Humanoid().model;
  auto hd = [&](const char* a, const char* b) {
    return h.IsDisabled(h.LinkIndex(a), h.LinkIndex(b));
  };
  EXPECT_TRUE(hd("base_link", "torso_mount"));  // fixed
  EXPECT_TRUE(hd("torso_mount", "torso"));      // waist
  EXPECT_TRUE(hd("torso", "arm_link_1"));       // shoulder fixed to the torso, then arm_joint_1
  EXPECT_FALSE(hd("torso", "arm_link_2"));
  EXPECT_FALSE(hd("base_link", "palm"));
}

TEST(CheckerErrorsTest, CollidingPairsAreTheSelfContacts) {
  const RobotCollisionModel& h = *Humanoid().model;
  const model::RobotModel& robot = *Humanoid().robot;
  for (const auto& [name, q] : robot.named_poses()) {
    const auto X = testing::LinkPoses(robot, q);
    const auto pairs = h.CollidingPairs(X);
    const bool free = testing::MakeChecker(h, SceneGeometry())->IsFree(X);
    EXPECT_EQ(pairs.empty(), free) << name;
  }
  // Closed jaws touch each other.
  Eigen::VectorXd closed = robot.named_poses().at("home");
  closed[closed.size() - 1] = 0.0;
  const auto pairs = h.CollidingPairs(testing::LinkPoses(robot, closed));
  ASSERT_EQ(pairs.size(), 1u);
  EXPECT_EQ(pairs[0].first, "finger_left_link");
  EXPECT_EQ(pairs[0].second, "finger_right_link");
}

}  // namespace
}  // namespace cell::motion
