// Scene sources: the cell's solids in the base frame with the door moved, MotionBenchMaker
// scenes and requests, and MoveIt YAML errors naming the key path.
#include <filesystem>

#include "gtest/gtest.h"
#include "services/motion/core/scene_sources.h"
#include "services/motion/core/test/collision_test_util.h"

namespace cell::motion {
namespace {

using testing::Cell;
using testing::MbmDir;
using testing::ReadFile;

TEST(SceneSourcesTest, CellObstaclesAreEverySolidInTheBaseFrame) {
  const model::CellDescription& cell = Cell();
  const Eigen::Isometry3d X_W_base = cell.FindStation("cnc")->X_W_base;
  const std::vector<Obstacle> closed = CellObstacles(cell, X_W_base, 0.0);
  int with_shapes = 0;
  for (const model::Solid& s : cell.solids) with_shapes += !s.shapes.empty();
  ASSERT_EQ(static_cast<int>(closed.size()), with_shapes);
  for (const Obstacle& o : closed) {
    const model::Solid* s = cell.FindSolid(o.name);
    ASSERT_NE(s, nullptr) << o.name;
    EXPECT_EQ(o.shapes.size(), s->shapes.size());
    if (o.name == cell.door.solid) continue;
    EXPECT_TRUE((X_W_base * o.X_base_obstacle).isApprox(s->X_W_solid, 1e-12)) << o.name;
  }
  // The door slides along open_direction_W by the opening, at most its travel.
  auto door = [&](double opening) {
    for (const Obstacle& o : CellObstacles(cell, X_W_base, opening)) {
      if (o.name == cell.door.solid)
        return Eigen::Vector3d((X_W_base * o.X_base_obstacle).translation());
    }
    return Eigen::Vector3d(NAN, NAN, NAN);
  };
  const Eigen::Vector3d closed_W = cell.FindSolid(cell.door.solid)->X_W_solid.translation();
  EXPECT_TRUE(door(0.0).isApprox(closed_W));
  EXPECT_TRUE(door(0.3).isApprox(closed_W + 0.3 * cell.door.open_direction_W.normalized()));
  EXPECT_TRUE(
      door(5.0).isApprox(closed_W + cell.door.travel * cell.door.open_direction_W.normalized()));
  EXPECT_TRUE(door(-1.0).isApprox(closed_W));
}

TEST(SceneSourcesTest, MotionBenchMakerSceneAndRequest) {
  absl::StatusOr<SceneGeometry> scene =
      LoadMoveItScene(ReadFile(MbmDir() + "/problems/box_panda/scene0001.yaml"));
  ASSERT_TRUE(scene.ok()) << scene.status();
  ASSERT_EQ(scene->obstacles.size(), 7u);
  const Obstacle& can = scene->obstacles[0];
  EXPECT_EQ(can.name, "Can1");
  ASSERT_EQ(can.shapes.size(), 1u);
  EXPECT_EQ(can.shapes[0].shape.type, model::ShapeType::kCylinder);
  EXPECT_DOUBLE_EQ(can.shapes[0].shape.length, 0.14);  // [height, radius]
  EXPECT_DOUBLE_EQ(can.shapes[0].shape.radius, 0.03);
  const Eigen::Isometry3d X = can.X_base_obstacle * can.shapes[0].X_parent_shape;
  EXPECT_TRUE(X.translation().isApprox(
      Eigen::Vector3d(0.5408380884576693, 0.3580155146897772, -0.3762264457751537)));
  EXPECT_TRUE(
      Eigen::Quaterniond(X.linear())
          .isApprox(Eigen::Quaterniond(0.9972531602635496, 0, 0, 0.07406844364750122), 1e-9));
  EXPECT_EQ(scene->obstacles[1].name, "base");
  EXPECT_TRUE(scene->obstacles[1].shapes[0].shape.size.isApprox(Eigen::Vector3d(0.7, 0.7, 0.04)));
  // ACM: true entries among the 11 links.
  EXPECT_EQ(scene->allowed.size(), 34u);
  EXPECT_NE(std::find(scene->allowed.begin(), scene->allowed.end(),
                      std::make_pair(std::string("panda_hand"), std::string("panda_leftfinger"))),
            scene->allowed.end());

  absl::StatusOr<MoveItRequest> request =
      LoadMoveItRequest(ReadFile(MbmDir() + "/problems/box_panda/request0001.yaml"));
  ASSERT_TRUE(request.ok()) << request.status();
  EXPECT_EQ(request->group, "panda_arm");
  EXPECT_EQ(request->goal.size(), 7u);
  EXPECT_DOUBLE_EQ(request->goal.at("panda_joint2"), 1.7628);
  EXPECT_DOUBLE_EQ(request->start.at("panda_joint4"), -2.356);
  EXPECT_DOUBLE_EQ(request->allowed_planning_time, 60);
}

TEST(SceneSourcesTest, EveryMotionBenchMakerFileLoads) {
  int scenes = 0, requests = 0;
  for (const auto& dir : std::filesystem::directory_iterator(MbmDir() + "/problems")) {
    for (const auto& f : std::filesystem::directory_iterator(dir.path())) {
      const std::string name = f.path().filename().string();
      if (name.rfind("scene", 0) == 0) {
        const auto s = LoadMoveItScene(ReadFile(f.path().string()));
        EXPECT_TRUE(s.ok()) << f.path() << ": " << s.status();
        EXPECT_GT(s.ok() ? s->obstacles.size() : 0, 3u) << f.path();
        ++scenes;
      } else if (name.rfind("request", 0) == 0) {
        const auto r = LoadMoveItRequest(ReadFile(f.path().string()));
        EXPECT_TRUE(r.ok()) << f.path() << ": " << r.status();
        ++requests;
      }
    }
  }
  EXPECT_EQ(scenes, 300);
  EXPECT_EQ(requests, 300);
}

TEST(SceneSourcesTest, FramesObjectPosesAndRobotPose) {
  // Robot base at (1, 0, 0) in the planning frame; a fixed frame "table" at (0, 2, 0) turned
  // 90° about z; an object in "table" at (1, 0, 0) with a box at (0, 0, 0.5) in the object.
  const std::string yaml = R"(
robot_state:
  multi_dof_joint_state:
    joint_names: [virtual_joint]
    transforms: [{translation: [1, 0, 0], rotation: [0, 0, 0, 1]}]
fixed_frame_transforms:
  - child_frame_id: table
    transform: {translation: {x: 0, y: 2, z: 0}, rotation: {x: 0, y: 0, z: 0.7071067811865476, w: 0.7071067811865476}}
world:
  collision_objects:
    - id: thing
      header: {frame_id: table}
      pose: {position: [1, 0, 0], orientation: [0, 0, 0, 1]}
      primitives: [{type: box, dimensions: [0.1, 0.2, 0.3]}, {type: sphere, dimensions: [0.05]}, {type: cone, dimensions: [0.2, 0.04]}]
      primitive_poses: [{position: [0, 0, 0.5]}, {position: [0, 0, 1]}, {position: [0, 0, 2]}]
    - id: in_base
      header: {frame_id: panda_link0}
      primitives: [{type: 1, dimensions: [1, 1, 1]}]
      primitive_poses: [{position: [0, 0, 0]}]
allowed_collision_matrix:
  entry_names: [a, b]
  entry_values: [{enabled: [false, false]}, {enabled: [true, false]}]
  default_entry_names: [thing]
  default_entry_values: [true]
)";
  absl::StatusOr<SceneGeometry> s = LoadMoveItScene(yaml, "panda_link0");
  ASSERT_TRUE(s.ok()) << s.status();
  ASSERT_EQ(s->obstacles.size(), 2u);
  const Obstacle& o = s->obstacles[0];
  ASSERT_EQ(o.shapes.size(), 3u);
  // table frame: object at (0, 2, 0) + R_z(90°) (1, 0, 0) = (0, 3, 0); box 0.5 up; base at x = 1.
  EXPECT_TRUE((o.X_base_obstacle * o.shapes[0].X_parent_shape)
                  .translation()
                  .isApprox(Eigen::Vector3d(-1, 3, 0.5), 1e-9));
  EXPECT_EQ(o.shapes[1].shape.type, model::ShapeType::kSphere);
  EXPECT_EQ(o.shapes[2].shape.type, model::ShapeType::kCylinder);  // cone -> its cylinder
  EXPECT_DOUBLE_EQ(o.shapes[2].shape.length, 0.2);
  EXPECT_TRUE(s->obstacles[1].X_base_obstacle.isApprox(Eigen::Isometry3d::Identity()));
  ASSERT_EQ(s->allowed.size(), 2u);
  EXPECT_EQ(s->allowed[0], std::make_pair(std::string("a"), std::string("b")));
  EXPECT_EQ(s->allowed[1], std::make_pair(std::string("thing"), std::string("*")));
}

void ExpectSceneError(const std::string& yaml, const std::string& fragment) {
  const absl::StatusOr<SceneGeometry> s = LoadMoveItScene(yaml);
  ASSERT_FALSE(s.ok()) << fragment;
  EXPECT_EQ(s.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_NE(s.status().message().find(fragment), std::string::npos) << s.status();
}

TEST(SceneSourcesTest, MoveItSceneErrorsNameTheKey) {
  const std::string head = "world:\n  collision_objects:\n    - id: can\n";
  ExpectSceneError(head +
                       "      primitives: [{type: cylinder, dimensions: [0.1, 0.2, 0.3]}]\n"
                       "      primitive_poses: [{position: [0, 0, 0]}]\n",
                   "world.collision_objects[0].primitives[0].dimensions: cylinder needs [height, "
                   "radius], got 3 values");
  ExpectSceneError(head +
                       "      primitives: [{type: box, dimensions: [0.1, -0.2, 0.3]}]\n"
                       "      primitive_poses: [{position: [0, 0, 0]}]\n",
                   "world.collision_objects[0].primitives[0].dimensions[1]");
  ExpectSceneError(
      head +
          "      primitives: [{type: torus, dimensions: [0.1]}]\n"
          "      primitive_poses: [{position: [0, 0, 0]}]\n",
      "world.collision_objects[0].primitives[0].type: unsupported primitive type 'torus'");
  ExpectSceneError(
      head +
          "      primitives: [{type: box, dimensions: [1, 1, 1]}]\n"
          "      primitive_poses: [{position: [0, 0, 0], orientation: [0, 0, 0, 0]}]\n",
      "world.collision_objects[0].primitive_poses[0].orientation");
  ExpectSceneError(head + "      primitives: [{type: box, dimensions: [1, 1, 1]}]\n",
                   "world.collision_objects[0].primitives: expected a non-empty sequence with one "
                   "primitive_poses entry each");
  ExpectSceneError(head +
                       "      header: {frame_id: shelf}\n"
                       "      primitives: [{type: box, dimensions: [1, 1, 1]}]\n"
                       "      primitive_poses: [{position: [0, 0, 0]}]\n",
                   "world.collision_objects[0].header.frame_id: unknown frame 'shelf'");
  ExpectSceneError(head +
                       "      primitives: [{type: box, dimensions: [1, 1, 1]}]\n"
                       "      primitive_poses: [{position: [0, x, 0]}]\n",
                   "world.collision_objects[0].primitive_poses[0].position[1]");
  ExpectSceneError("world:\n  collision_objects:\n    - primitives: []\n",
                   "world.collision_objects[0].id: missing");
  ExpectSceneError("allowed_collision_matrix:\n  entry_names: [a, b]\n  entry_values: [[true]]\n",
                   "allowed_collision_matrix.entry_values: expected 2 rows");
  ExpectSceneError(
      "allowed_collision_matrix:\n  entry_names: [a, b]\n"
      "  entry_values: [[false, maybe], [true, false]]\n",
      "allowed_collision_matrix.entry_values[0][1]");
  ExpectSceneError("world: {collision_objects: 3}\n",
                   "world.collision_objects: expected a sequence");
  ExpectSceneError("[1, 2", "malformed YAML");
}

TEST(SceneSourcesTest, MoveItRequestErrorsNameTheKey) {
  auto expect = [](const std::string& yaml, const std::string& fragment) {
    const absl::StatusOr<MoveItRequest> r = LoadMoveItRequest(yaml);
    ASSERT_FALSE(r.ok()) << fragment;
    EXPECT_EQ(r.status().code(), absl::StatusCode::kInvalidArgument);
    EXPECT_NE(r.status().message().find(fragment), std::string::npos) << r.status();
  };
  const std::string goal =
      "goal_constraints: [{joint_constraints: [{joint_name: j1, position: 0.5}]}]\n";
  expect(goal, "group_name: missing");
  expect("group_name: arm\n", "goal_constraints: missing");
  expect("group_name: arm\ngoal_constraints: [{joint_constraints: [{joint_name: j1}]}]\n",
         "goal_constraints[0].joint_constraints[0].position: missing");
  expect("group_name: arm\ngoal_constraints: [{position_constraints: [{link_name: tcp}]}]\n",
         "goal_constraints[0].position_constraints: only joint goals are supported");
  expect("group_name: arm\n" + goal +
             "start_state: {joint_state: {name: [j1, j2], position: [0.1]}}\n",
         "start_state.joint_state: name and position must be sequences of equal length");
}

}  // namespace
}  // namespace cell::motion
