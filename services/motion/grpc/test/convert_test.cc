// The motion adapter's request conversions on their own (no planner): every message-level
// defect is INVALID_ARGUMENT naming the field, and valid messages convert to the core's values.
#include "services/motion/grpc/convert.h"

#include <cmath>
#include <cstdlib>
#include <limits>
#include <string>

#include "gmock/gmock.h"
#include "gtest/gtest.h"

namespace cell::motion {
namespace {

namespace cpb = ::cell::common::v1;
namespace mpb = ::cell::motion::v1;
using ::testing::HasSubstr;

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

std::string SourceDir() {
  const char* dir = std::getenv("CELL_SOURCE_DIR");
  return dir != nullptr ? dir : ".";
}

ConvertContext Context() { return {{SourceDir() + "/sim/assets"}}; }

void SetPose(cpb::Pose* pose, double x, double y, double z) {
  pose->mutable_translation()->set_x(x);
  pose->mutable_translation()->set_y(y);
  pose->mutable_translation()->set_z(z);
  pose->mutable_rotation()->set_w(1);
}

template <typename T>
void ExpectInvalid(const absl::StatusOr<T>& result, const std::string& fragment) {
  ASSERT_FALSE(result.ok()) << "expected INVALID_ARGUMENT naming " << fragment;
  EXPECT_EQ(result.status().code(), absl::StatusCode::kInvalidArgument) << result.status();
  EXPECT_THAT(std::string(result.status().message()), HasSubstr(fragment));
}

/// A valid PlanToJoints request (names need not be the robot's: the core checks them).
mpb::PlanToJointsRequest ValidPlanToJoints() {
  mpb::PlanToJointsRequest r;
  r.set_group("arm");
  r.mutable_start()->add_names("j1");
  r.mutable_start()->add_positions(0.1);
  r.mutable_goal()->add_names("j1");
  r.mutable_goal()->add_positions(0.2);
  SetPose(r.mutable_scene()->mutable_x_world_base(), 1, 2, 0);
  return r;
}

cpb::PlacedShape* AddBox(mpb::CollisionObject* o, double x, double y, double z) {
  cpb::PlacedShape* s = o->add_shapes();
  cpb::Vector3* size = s->mutable_shape()->mutable_box()->mutable_size();
  size->set_x(x);
  size->set_y(y);
  size->set_z(z);
  SetPose(s->mutable_pose(), 0, 0, 0);
  return s;
}

mpb::CollisionObject* AddObject(mpb::PlanningScene* scene, const std::string& id) {
  mpb::CollisionObject* o = scene->add_objects();
  o->set_id(id);
  o->set_frame("world");
  SetPose(o->mutable_pose(), 0.5, 0, 0.8);
  return o;
}

// --- Poses ----------------------------------------------------------------------------------

TEST(PoseFromProto, ConvertsAUnitQuaternionAndTranslation) {
  cpb::Pose pose;
  SetPose(&pose, 1, 2, 3);
  const double s = std::sqrt(0.5);
  pose.mutable_rotation()->set_w(s);
  pose.mutable_rotation()->set_z(s);  // 90 degrees about z
  auto X = PoseFromProto(pose, "x_base_tip");
  ASSERT_TRUE(X.ok()) << X.status();
  EXPECT_TRUE(X->translation().isApprox(Eigen::Vector3d(1, 2, 3)));
  EXPECT_TRUE((X->linear() * Eigen::Vector3d::UnitX()).isApprox(Eigen::Vector3d::UnitY(), 1e-12));
  cpb::Pose back;
  PoseToProto(*X, &back);
  EXPECT_NEAR(back.rotation().w(), s, 1e-12);
  EXPECT_NEAR(back.rotation().z(), s, 1e-12);
}

TEST(PoseFromProto, NormalizesNearUnitQuaternionsAndRejectsOthers) {
  // geometry.proto: receivers normalize quaternions within 1e-3 of unit norm, reject others.
  cpb::Pose pose;
  SetPose(&pose, 0, 0, 0);
  pose.mutable_rotation()->set_w(1 + 2e-3);
  ExpectInvalid(PoseFromProto(pose, "goal.x_base_tcp_grasp"), "goal.x_base_tcp_grasp.rotation");
  ExpectInvalid(PoseFromProto(pose, "goal.x_base_tcp_grasp"), "unit quaternion");
  pose.mutable_rotation()->set_w(1 + 5e-4);  // within the tolerance: normalized
  auto X = PoseFromProto(pose, "p");
  ASSERT_TRUE(X.ok());
  EXPECT_NEAR((X->linear() - Eigen::Matrix3d::Identity()).norm(), 0.0, 1e-12);
  pose.mutable_rotation()->set_w(0);  // the unset default
  ExpectInvalid(PoseFromProto(pose, "p"), "norm 0 (unset)");
}

TEST(PoseFromProto, RejectsNaNAndInfinityNamingTheComponent) {
  cpb::Pose pose;
  SetPose(&pose, 0, kNaN, 0);
  ExpectInvalid(PoseFromProto(pose, "waypoints[2]"), "waypoints[2].translation.y = nan");
  SetPose(&pose, 0, 0, 0);
  pose.mutable_rotation()->set_x(std::numeric_limits<double>::infinity());
  ExpectInvalid(PoseFromProto(pose, "x_base_tip"), "x_base_tip.rotation.x = inf");
}

TEST(RequiredPoseFromProto, AnUnsetPoseIsNeverIdentity) {
  ExpectInvalid(RequiredPoseFromProto(false, cpb::Pose(), "targets[0].x_base_tip"),
                "targets[0].x_base_tip is unset");
}

// --- Shapes ---------------------------------------------------------------------------------

TEST(ShapesFromProto, RejectsNonPositiveSizesAndMissingGeometry) {
  mpb::CollisionObject o;
  AddBox(&o, 0.1, -0.2, 0.3);
  ExpectInvalid(ShapesFromProto(o.shapes(), "scene.objects[0].shapes", Context()),
                "scene.objects[0].shapes[0].shape.box.size.y = -0.2 must be finite and > 0");
  o.clear_shapes();
  SetPose(o.add_shapes()->mutable_pose(), 0, 0, 0);
  ExpectInvalid(ShapesFromProto(o.shapes(), "s", Context()), "s[0].shape has no geometry");
  o.clear_shapes();
  cpb::PlacedShape* cyl = o.add_shapes();
  cyl->mutable_shape()->mutable_cylinder()->set_radius(0.1);
  SetPose(cyl->mutable_pose(), 0, 0, 0);
  ExpectInvalid(ShapesFromProto(o.shapes(), "s", Context()), "s[0].shape.cylinder.length = 0");
  o.clear_shapes();
  cpb::PlacedShape* sphere = o.add_shapes();
  sphere->mutable_shape()->mutable_sphere()->set_radius(0.1);
  ExpectInvalid(ShapesFromProto(o.shapes(), "s", Context()), "s[0].pose is unset");
}

TEST(ShapesFromProto, ACapsuleIsTheUnionOfACylinderAndTwoSpheres) {
  mpb::CollisionObject o;
  cpb::PlacedShape* s = o.add_shapes();
  s->mutable_shape()->mutable_capsule()->set_radius(0.05);
  s->mutable_shape()->mutable_capsule()->set_length(0.4);
  SetPose(s->mutable_pose(), 0, 0, 1);
  auto shapes = ShapesFromProto(o.shapes(), "s", Context());
  ASSERT_TRUE(shapes.ok()) << shapes.status();
  ASSERT_EQ(shapes->size(), 3u);
  EXPECT_EQ((*shapes)[0].shape.type, model::ShapeType::kCylinder);
  EXPECT_DOUBLE_EQ((*shapes)[0].shape.length, 0.4);
  EXPECT_EQ((*shapes)[1].shape.type, model::ShapeType::kSphere);
  EXPECT_NEAR((*shapes)[1].X_parent_shape.translation().z(), 0.8, 1e-12);
  EXPECT_NEAR((*shapes)[2].X_parent_shape.translation().z(), 1.2, 1e-12);
  s->mutable_shape()->mutable_capsule()->set_length(0);  // a sphere
  shapes = ShapesFromProto(o.shapes(), "s", Context());
  ASSERT_TRUE(shapes.ok()) << shapes.status();
  ASSERT_EQ(shapes->size(), 1u);
  EXPECT_EQ((*shapes)[0].shape.type, model::ShapeType::kSphere);
}

TEST(ShapesFromProto, MeshUrisResolveToExistingFiles) {
  mpb::CollisionObject o;
  cpb::PlacedShape* s = o.add_shapes();
  SetPose(s->mutable_pose(), 0, 0, 0);
  cpb::Mesh* mesh = s->mutable_shape()->mutable_mesh();
  mesh->set_uri("package://parts/bracket/mesh.stl");
  auto shapes = ShapesFromProto(o.shapes(), "s", Context());
  ASSERT_TRUE(shapes.ok()) << shapes.status();
  EXPECT_EQ((*shapes)[0].shape.mesh_path, SourceDir() + "/sim/assets/parts/bracket/mesh.stl");
  EXPECT_EQ((*shapes)[0].shape.mesh_scale, Eigen::Vector3d::Ones());
  mesh->mutable_scale()->set_x(0.001);  // y and z left 0
  ExpectInvalid(ShapesFromProto(o.shapes(), "s", Context()), "s[0].shape.mesh.scale.y = 0");
  mesh->clear_scale();
  mesh->set_uri("package://parts/bracket/missing.stl");
  ExpectInvalid(ShapesFromProto(o.shapes(), "s", Context()), "s[0].shape.mesh.uri");
  mesh->set_uri("parts/bracket/mesh.stl");
  ExpectInvalid(ShapesFromProto(o.shapes(), "s", Context()), "must be an absolute path");
  mesh->set_uri(SourceDir() + "/sim/assets/parts/bracket/part.yaml");
  ExpectInvalid(ShapesFromProto(o.shapes(), "s", Context()), "is not an STL, PLY or OBJ file");
}

// --- Joints and trajectories ----------------------------------------------------------------

TEST(JointStateFromProto, RejectsWrongCountsAndNaNNamingTheJoint) {
  cpb::JointState state;
  state.add_names("a");
  state.add_names("b");
  state.add_positions(0.1);
  ExpectInvalid(JointStateFromProto(state, "start"), "start.positions has 1 values for 2 names");
  state.add_positions(kNaN);
  ExpectInvalid(JointStateFromProto(state, "start"), "start.positions[1] (b) = nan");
  state.set_positions(1, 0.2);
  state.add_velocities(0);
  ExpectInvalid(JointStateFromProto(state, "start"), "start.velocities has 1 values");
  state.add_velocities(0.5);
  auto in = JointStateFromProto(state, "start");
  ASSERT_TRUE(in.ok()) << in.status();
  EXPECT_EQ(in->name, (std::vector<std::string>{"a", "b"}));
  EXPECT_EQ(in->position, (std::vector<double>{0.1, 0.2}));
  EXPECT_EQ(in->velocity, (std::vector<double>{0, 0.5}));
}

cpb::JointTrajectory ValidTrajectory() {
  cpb::JointTrajectory t;
  t.add_joint_names("a");
  t.add_joint_names("b");
  for (double s : {0.0, 0.5, 1.0}) {
    cpb::JointTrajectoryPoint* p = t.add_points();
    p->set_time_from_start_s(s);
    p->add_positions(s);
    p->add_positions(-s);
  }
  return t;
}

TEST(TrajectoryFromProto, RejectsMalformedTrajectoriesNamingThePoint) {
  EXPECT_TRUE(TrajectoryFromProto(ValidTrajectory(), "trajectory").ok());
  cpb::JointTrajectory t = ValidTrajectory();
  t.mutable_points(2)->set_time_from_start_s(0.5);
  ExpectInvalid(TrajectoryFromProto(t, "trajectory"),
                "trajectory.points[2].time_from_start_s = 0.5 must be > 0.5");
  t = ValidTrajectory();
  t.mutable_points(0)->set_time_from_start_s(0.1);
  ExpectInvalid(TrajectoryFromProto(t, "trajectory"), "must be 0 (the first point)");
  t = ValidTrajectory();
  t.mutable_points(1)->add_positions(3);
  ExpectInvalid(TrajectoryFromProto(t, "trajectory"),
                "trajectory.points[1].positions has 3 values for 2 joint_names");
  t = ValidTrajectory();
  t.mutable_points(1)->add_accelerations(1);
  ExpectInvalid(TrajectoryFromProto(t, "trajectory"), "trajectory.points[1].accelerations");
  t = ValidTrajectory();
  t.mutable_points(1)->set_positions(1, kNaN);
  ExpectInvalid(TrajectoryFromProto(t, "trajectory"), "trajectory.points[1].positions[1] (b)");
  t.clear_points();
  ExpectInvalid(TrajectoryFromProto(t, "trajectory"), "trajectory.points is empty");
}

TEST(TrajectoryToProto, WritesEverySample) {
  TimedTrajectory timed;
  for (int i = 0; i < 3; ++i) {
    timed.t.push_back(0.1 * i);
    timed.q.push_back(Eigen::Vector2d(i, -i));
    timed.qd.push_back(Eigen::Vector2d(1, -1));
    timed.qdd.push_back(Eigen::Vector2d(0, 0));
  }
  cpb::JointTrajectory out;
  TrajectoryToProto({"a", "b"}, timed, &out);
  ASSERT_EQ(out.points_size(), 3);
  EXPECT_EQ(out.joint_names_size(), 2);
  EXPECT_DOUBLE_EQ(out.points(2).time_from_start_s(), 0.2);
  EXPECT_DOUBLE_EQ(out.points(2).positions(1), -2);
  EXPECT_DOUBLE_EQ(out.points(2).velocities(0), 1);
  EXPECT_EQ(out.points(2).accelerations_size(), 2);
  // What goes out comes back in.
  EXPECT_TRUE(TrajectoryFromProto(out, "trajectory").ok());
}

// --- Scene ----------------------------------------------------------------------------------

TEST(SceneFromProto, XWorldBaseIsRequiredUnlessAMoveItSceneIsGiven) {
  mpb::PlanningScene scene;
  ExpectInvalid(SceneFromProto(scene, "scene", Context()), "scene.x_world_base is unset");
  scene.set_moveit_scene_yaml("world: {}");
  auto in = SceneFromProto(scene, "scene", Context());
  ASSERT_TRUE(in.ok()) << in.status();
  EXPECT_FALSE(in->X_world_base.has_value());
  SetPose(scene.mutable_x_world_base(), 1, 2, 0);
  in = SceneFromProto(scene, "scene", Context());
  ASSERT_TRUE(in.ok()) << in.status();
  ASSERT_TRUE(in->X_world_base.has_value());
  EXPECT_DOUBLE_EQ(in->X_world_base->translation().y(), 2);
}

TEST(SceneFromProto, RejectsMalformedObjects) {
  mpb::PlanningScene scene;
  SetPose(scene.mutable_x_world_base(), 0, 0, 0);
  mpb::CollisionObject* o = AddObject(&scene, "cart");
  ExpectInvalid(SceneFromProto(scene, "scene", Context()), "scene.objects[0].shapes is empty");
  AddBox(o, 0.1, 0.1, 0.1);
  EXPECT_TRUE(SceneFromProto(scene, "scene", Context()).ok());
  o->set_frame("tcp");
  ExpectInvalid(SceneFromProto(scene, "scene", Context()),
                "scene.objects[0].frame = 'tcp' is not a frame");
  o->set_frame("base");
  o->clear_pose();
  ExpectInvalid(SceneFromProto(scene, "scene", Context()), "scene.objects[0].pose is unset");
  SetPose(o->mutable_pose(), 0, 0, 0);
  AddBox(AddObject(&scene, "cart"), 0.1, 0.1, 0.1);
  ExpectInvalid(SceneFromProto(scene, "scene", Context()),
                "scene.objects[1].id = 'cart' is not unique");
  scene.mutable_objects(1)->set_id("");
  ExpectInvalid(SceneFromProto(scene, "scene", Context()), "scene.objects[1].id is empty");
}

TEST(SceneFromProto, RejectsMalformedAttachedObjects) {
  mpb::PlanningScene scene;
  SetPose(scene.mutable_x_world_base(), 0, 0, 0);
  mpb::AttachedObject* a = scene.add_attached();
  a->set_id("held_part");
  a->set_link("tcp");
  SetPose(a->mutable_pose(), 0, 0, 0.02);
  ExpectInvalid(SceneFromProto(scene, "scene", Context()),
                "scene.attached[0] has no geometry (set part_type or shapes)");
  a->set_part_type("bracket");
  a->clear_pose();
  ExpectInvalid(SceneFromProto(scene, "scene", Context()), "scene.attached[0].pose is unset");
  SetPose(a->mutable_pose(), 0, 0, 0.02);
  auto in = SceneFromProto(scene, "scene", Context());
  ASSERT_TRUE(in.ok()) << in.status();
  ASSERT_EQ(in->attached.size(), 1u);
  EXPECT_EQ(in->attached[0].part_type, "bracket");
  EXPECT_NEAR(in->attached[0].X_link_object.translation().z(), 0.02, 1e-15);
}

TEST(SceneFromProto, ChecksTheOccupancyCloudBytes) {
  mpb::PlanningScene scene;
  SetPose(scene.mutable_x_world_base(), 0, 0, 0);
  cpb::PointCloud* cloud = scene.mutable_occupancy()->mutable_cloud();
  cloud->set_frame("base");
  cloud->set_num_points(2);
  const float xyz[6] = {0.5f, 0.f, 0.8f, 0.6f, 0.1f, 0.8f};
  cloud->set_xyz(std::string(reinterpret_cast<const char*>(xyz), 20));
  ExpectInvalid(SceneFromProto(scene, "scene", Context()),
                "scene.occupancy.cloud.xyz has 20 bytes, expected 12 x num_points = 24");
  cloud->set_xyz(std::string(reinterpret_cast<const char*>(xyz), sizeof(xyz)));
  const uint32_t labels[2] = {0, 7};
  cloud->set_labels(std::string(reinterpret_cast<const char*>(labels), sizeof(labels)));
  auto in = SceneFromProto(scene, "scene", Context());
  ASSERT_TRUE(in.ok()) << in.status();
  ASSERT_EQ(in->occupancy.points.size(), 2u);
  EXPECT_FLOAT_EQ(static_cast<float>(in->occupancy.points[1].y()), 0.1f);
  EXPECT_EQ(in->occupancy.labels, (std::vector<uint32_t>{0, 7}));
  scene.mutable_occupancy()->set_resolution(0.5);
  ExpectInvalid(SceneFromProto(scene, "scene", Context()), "scene.occupancy.resolution = 0.5");
  scene.mutable_occupancy()->set_resolution(0);
  float bad[6] = {0.5f, 0.f, 0.8f, 0.6f, std::numeric_limits<float>::quiet_NaN(), 0.8f};
  cloud->set_xyz(std::string(reinterpret_cast<const char*>(bad), sizeof(bad)));
  ExpectInvalid(SceneFromProto(scene, "scene", Context()), "scene.occupancy.cloud.xyz point 1");
  cloud->set_xyz(std::string(reinterpret_cast<const char*>(xyz), sizeof(xyz)));
  cloud->set_frame("camera");
  ExpectInvalid(SceneFromProto(scene, "scene", Context()), "scene.occupancy.cloud.frame");
}

TEST(SceneFromProto, RejectsNegativePaddingAndBadArticulations) {
  mpb::PlanningScene scene;
  SetPose(scene.mutable_x_world_base(), 0, 0, 0);
  scene.set_padding(-0.01);
  ExpectInvalid(SceneFromProto(scene, "scene", Context()), "scene.padding = -0.01");
  scene.set_padding(0.01);
  mpb::ArticulationState* door = scene.add_articulations();
  door->set_name("cnc_door");
  door->set_position(kNaN);
  ExpectInvalid(SceneFromProto(scene, "scene", Context()), "scene.articulations[0].position");
  door->set_position(0.4);
  *scene.add_articulations() = *door;
  ExpectInvalid(SceneFromProto(scene, "scene", Context()), "is listed twice");
  scene.mutable_articulations()->RemoveLast();
  scene.add_allowed_collisions()->set_a("palm");
  ExpectInvalid(SceneFromProto(scene, "scene", Context()), "scene.allowed_collisions[0].b");
  scene.mutable_allowed_collisions(0)->set_b("*");
  auto in = SceneFromProto(scene, "scene", Context());
  ASSERT_TRUE(in.ok()) << in.status();
  EXPECT_DOUBLE_EQ(in->articulations.at("cnc_door"), 0.4);
  EXPECT_DOUBLE_EQ(in->padding, 0.01);
  EXPECT_LT(in->gripper_width, 0);  // 0: from the start state
}

// --- Options --------------------------------------------------------------------------------

TEST(PlanningOptionsFromProto, ChecksRangesAndEnums) {
  mpb::PlanningOptions o;
  auto in = PlanningOptionsFromProto(o, "options");
  ASSERT_TRUE(in.ok()) << in.status();
  EXPECT_EQ(in->planner, PlannerKind::kDefault);
  EXPECT_DOUBLE_EQ(in->velocity_scaling, 1.0);
  o.set_planner(mpb::PLANNER_TYPE_BIT_STAR);
  o.set_velocity_scaling(0.5);
  in = PlanningOptionsFromProto(o, "options");
  ASSERT_TRUE(in.ok()) << in.status();
  EXPECT_EQ(in->planner, PlannerKind::kBitStar);
  EXPECT_DOUBLE_EQ(in->velocity_scaling, 0.5);
  o.set_planner(static_cast<mpb::PlannerType>(42));
  ExpectInvalid(PlanningOptionsFromProto(o, "options"), "options.planner = 42");
  o.set_planner(mpb::PLANNER_TYPE_DEFAULT);
  o.set_acceleration_scaling(1.5);
  ExpectInvalid(PlanningOptionsFromProto(o, "options"),
                "options.acceleration_scaling = 1.5 must lie in (0, 1]");
  o.set_acceleration_scaling(0);
  o.set_jerk_scaling(-0.1);
  ExpectInvalid(PlanningOptionsFromProto(o, "options"), "options.jerk_scaling = -0.1");
  o.set_jerk_scaling(0);
  o.set_validation_step(0.006);
  ExpectInvalid(PlanningOptionsFromProto(o, "options"),
                "options.validation_step = 0.006 must lie in (0, 0.005]");
  o.set_validation_step(0.002);
  o.set_timeout_s(-1);
  ExpectInvalid(PlanningOptionsFromProto(o, "options"), "options.timeout_s = -1");
  o.set_timeout_s(kNaN);
  ExpectInvalid(PlanningOptionsFromProto(o, "options"), "options.timeout_s = nan");
}

TEST(CartesianOptionsFromProto, RejectsNegativeValues) {
  mpb::CartesianOptions o;
  o.set_min_manipulability(-1e-3);
  ExpectInvalid(CartesianOptionsFromProto(o, "cartesian"), "cartesian.min_manipulability");
}

// --- Requests -------------------------------------------------------------------------------

TEST(RequestsFromProto, PlanToJointsConvertsEveryField) {
  mpb::PlanToJointsRequest r = ValidPlanToJoints();
  r.mutable_options()->set_seed(7);
  r.mutable_options()->set_skip_smoothing(true);
  auto in = PlanToJointsFromProto(r, Context());
  ASSERT_TRUE(in.ok()) << in.status();
  EXPECT_EQ(in->group, "arm");
  EXPECT_EQ(in->goal.position, (std::vector<double>{0.2}));
  EXPECT_EQ(in->options.seed, 7u);
  EXPECT_TRUE(in->options.skip_smoothing);
  r.mutable_goal()->set_positions(0, kNaN);
  ExpectInvalid(PlanToJointsFromProto(r, Context()), "goal.positions[0] (j1) = nan");
}

TEST(RequestsFromProto, RequiredMessagesAreChecked) {
  mpb::PlanToPoseRequest pose;
  *pose.mutable_scene() = ValidPlanToJoints().scene();
  ExpectInvalid(PlanToPoseFromProto(pose, Context()), "x_base_tip is unset");
  SetPose(pose.mutable_x_base_tip(), 0.4, 0, 1);
  pose.set_position_tolerance(-1e-3);
  ExpectInvalid(PlanToPoseFromProto(pose, Context()), "position_tolerance = -0.001");

  mpb::PlanCartesianRequest cartesian;
  ExpectInvalid(PlanCartesianFromProto(cartesian, Context()), "waypoints is empty");

  mpb::ComputeIkRequest ik;
  ExpectInvalid(ComputeIkFromProto(ik, Context()), "targets is empty");
  ik.add_targets();
  ExpectInvalid(ComputeIkFromProto(ik, Context()), "targets[0].x_base_tip is unset");
  SetPose(ik.mutable_targets(0)->mutable_x_base_tip(), 0.4, 0, 1);
  ik.set_max_solutions(kMaxIkSolutions + 1);
  ExpectInvalid(ComputeIkFromProto(ik, Context()), "max_solutions = 101");
  ik.set_max_solutions(0);
  auto ik_in = ComputeIkFromProto(ik, Context());
  ASSERT_TRUE(ik_in.ok()) << ik_in.status();
  EXPECT_EQ(ik_in->max_solutions, 1u);
  EXPECT_FALSE(ik_in->scene.has_value());  // unset scene: kinematics only

  mpb::PlanPickRequest pick;
  ExpectInvalid(PlanPickFromProto(pick, Context()), "goal.x_base_tcp_pregrasp is unset");
  SetPose(pick.mutable_goal()->mutable_x_base_tcp_pregrasp(), 0.4, 0, 1.1);
  SetPose(pick.mutable_goal()->mutable_x_base_tcp_grasp(), 0.4, 0, 1.0);
  SetPose(pick.mutable_goal()->mutable_x_base_tcp_lift(), 0.4, 0, 1.2);
  ExpectInvalid(PlanPickFromProto(pick, Context()), "goal.transfer_goal is unset");
  *pick.mutable_goal()->mutable_transfer_goal() = ValidPlanToJoints().goal();
  ExpectInvalid(PlanPickFromProto(pick, Context()), "goal.part is unset");

  mpb::PlanPlaceRequest place;
  SetPose(place.mutable_goal()->mutable_x_base_tcp_preplace(), 0.4, 0, 1.1);
  SetPose(place.mutable_goal()->mutable_x_base_tcp_place(), 0.4, 0, 1.0);
  SetPose(place.mutable_goal()->mutable_x_base_tcp_retreat(), 0.4, 0, 1.2);
  ExpectInvalid(PlanPlaceFromProto(place, Context()), "goal.max_insertion_force = 0");
  place.mutable_goal()->set_max_insertion_force(20);
  ExpectInvalid(PlanPlaceFromProto(place, Context()), "goal.attached_object_id is empty");

  mpb::CheckTrajectoryRequest check;
  *check.mutable_trajectory() = ValidTrajectory();
  ExpectInvalid(CheckTrajectoryFromProto(check, Context()), "scene.x_world_base is unset");
  *check.mutable_scene() = ValidPlanToJoints().scene();
  check.set_validation_step(-0.001);
  ExpectInvalid(CheckTrajectoryFromProto(check, Context()), "validation_step = -0.001");
}

TEST(RequestsFromProto, APickPartIsHeldAtTheTcpWithAnIdNewInTheScene) {
  mpb::PlanPickRequest pick;
  *pick.mutable_scene() = ValidPlanToJoints().scene();
  mpb::PickGoal* g = pick.mutable_goal();
  SetPose(g->mutable_x_base_tcp_pregrasp(), 0.4, 0, 1.1);
  SetPose(g->mutable_x_base_tcp_grasp(), 0.4, 0, 1.0);
  SetPose(g->mutable_x_base_tcp_lift(), 0.4, 0, 1.2);
  *g->mutable_transfer_goal() = ValidPlanToJoints().goal();
  g->set_open_width(0.08);
  g->mutable_part()->set_id("held_part");
  g->mutable_part()->set_part_type("bracket");
  SetPose(g->mutable_part()->mutable_pose(), 0, 0, 0.01);
  auto in = PlanPickFromProto(pick, Context());
  ASSERT_TRUE(in.ok()) << in.status();
  EXPECT_EQ(in->goal.part.link, "tcp");
  EXPECT_DOUBLE_EQ(in->goal.open_width, 0.08);
  AddBox(AddObject(pick.mutable_scene(), "held_part"), 0.1, 0.1, 0.1);
  ExpectInvalid(PlanPickFromProto(pick, Context()), "goal.part.id = 'held_part' is not unique");
  pick.mutable_scene()->clear_objects();
  g->mutable_close()->set_force(-5);
  ExpectInvalid(PlanPickFromProto(pick, Context()), "goal.close.force = -5");
}

}  // namespace
}  // namespace cell::motion
