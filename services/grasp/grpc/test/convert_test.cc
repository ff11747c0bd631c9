// Request conversions of the grasp adapter: a valid PlanGrasps / PlanPlacement request converts
// field by field, and every malformed field (one per case) is INVALID_ARGUMENT naming its proto
// field path.
#include <functional>

#include "gmock/gmock.h"
#include "services/grasp/grpc/test/convert_fixture.h"

namespace cell::grasp::test {
namespace {

using ::testing::HasSubstr;

template <typename Request>
struct Case {
  std::string name;
  std::function<void(Request&)> breaks;
  std::string fragment;  ///< must appear in the message (the field path)
};

template <typename Request>
std::string CaseName(const ::testing::TestParamInfo<Case<Request>>& info) {
  return info.param.name;
}

const Models& M() { return Models::Get(); }

// --- PlanGrasps -----------------------------------------------------------------------------

using GraspsCase = Case<gpb::PlanGraspsRequest>;

class PlanGraspsInvalidTest : public ::testing::TestWithParam<GraspsCase> {};

TEST_P(PlanGraspsInvalidTest, IsInvalidArgumentNamingTheField) {
  ASSERT_TRUE(M().error.empty()) << M().error;
  gpb::PlanGraspsRequest request = GoodGraspsRequest();
  ASSERT_TRUE(PlanGraspsFromProto(request, M().Context()).ok());
  GetParam().breaks(request);
  const auto converted = PlanGraspsFromProto(request, M().Context());
  ASSERT_FALSE(converted.ok()) << "accepted: " << request.ShortDebugString().substr(0, 400);
  EXPECT_EQ(converted.status().code(), absl::StatusCode::kInvalidArgument) << converted.status();
  EXPECT_THAT(std::string(converted.status().message()), HasSubstr(GetParam().fragment));
}

gpb::GripperModel* Model(gpb::PlanGraspsRequest& r) {
  *r.mutable_gripper()->mutable_model() = RobotGripperModel();
  return r.mutable_gripper()->mutable_model();
}

const GraspsCase kGraspsCases[] = {
    {"NoParts", [](auto& r) { r.clear_parts(); }, "parts is empty"},
    {"UnknownPartType", [](auto& r) { r.mutable_parts(1)->set_part_type("foo"); },
     "parts[1].part_type = 'foo' is not in the part library"},
    {"NaNPosition",
     [](auto& r) { r.mutable_parts(0)->mutable_x_base_part()->mutable_translation()->set_x(kNaN); },
     "parts[0].x_base_part.translation.x"},
    {"NonUnitQuaternion",
     [](auto& r) { r.mutable_parts(0)->mutable_x_base_part()->mutable_rotation()->set_w(2); },
     "parts[0].x_base_part.rotation"},
    {"PoseUnset", [](auto& r) { r.mutable_parts(1)->clear_x_base_part(); },
     "parts[1].x_base_part is unset"},
    {"NoInstanceId", [](auto& r) { r.mutable_parts(1)->clear_instance_id(); },
     "parts[1].instance_id is empty"},
    {"InstanceIdTwice", [](auto& r) { r.mutable_parts(1)->set_instance_id("f1-i1"); },
     "parts[1].instance_id = 'f1-i1' is listed twice"},
    {"PickabilityAboveOne", [](auto& r) { r.mutable_parts(0)->set_pickability(1.5); },
     "parts[0].pickability"},
    {"NegativeStddev", [](auto& r) { r.mutable_parts(0)->set_position_stddev(-1); },
     "parts[0].position_stddev"},
    {"UnknownTarget", [](auto& r) { r.set_target_instance_ids(0, "nope"); },
     "target_instance_ids[0] = 'nope'"},
    {"TargetTwice", [](auto& r) { r.add_target_instance_ids("f1-i1"); },
     "target_instance_ids[1] = 'f1-i1' is listed twice"},
    {"EmptyCloudForModelFree", [](auto& r) { r.clear_scene_cloud(); }, "scene_cloud is empty"},
    {"CloudBytesShort", [](auto& r) { r.mutable_scene_cloud()->set_num_points(4); },
     "scene_cloud.xyz has 36 bytes"},
    {"CloudLabelsShort", [](auto& r) { r.mutable_scene_cloud()->set_labels(Labels({1})); },
     "scene_cloud.labels"},
    {"CloudNaNPoint",
     [](auto& r) {
       r.mutable_scene_cloud()->set_xyz(Floats({0, 0, 0, 0, static_cast<float>(kNaN), 0, 0, 0, 0}));
     },
     "scene_cloud.xyz point 1"},
    {"CloudInWorld", [](auto& r) { r.mutable_scene_cloud()->set_frame("world"); },
     "scene_cloud.frame = 'world'"},
    {"GripperUnset", [](auto& r) { r.clear_gripper(); }, "gripper is unset"},
    {"GripperSelectionEmpty", [](auto& r) { r.mutable_gripper()->clear_gripper(); },
     "gripper is unset"},
    {"UnknownGripperId", [](auto& r) { r.mutable_gripper()->set_gripper_id("robotiq"); },
     "gripper.gripper_id = 'robotiq' is not a configured gripper"},
    {"ModelWithoutPalm", [](auto& r) { Model(r)->clear_palm(); }, "gripper.model.palm"},
    {"ModelWithoutFinger", [](auto& r) { Model(r)->clear_finger(); }, "gripper.model.finger"},
    {"ModelMeshFinger",
     [](auto& r) {
       Model(r)->mutable_finger(0)->mutable_shape()->mutable_mesh()->set_uri("f.stl");
     },
     "gripper.model.finger[0].shape.mesh"},
    {"ModelShapeWithoutGeometry",
     [](auto& r) { Model(r)->mutable_palm(0)->mutable_shape()->Clear(); },
     "gripper.model.palm[0].shape has no geometry"},
    {"ModelNegativeBox",
     [](auto& r) {
       Model(r)->mutable_palm(0)->mutable_shape()->mutable_box()->mutable_size()->set_x(-0.01);
     },
     "gripper.model.palm[0].shape.box.size.x"},
    {"ModelShapePoseUnset", [](auto& r) { Model(r)->mutable_finger(0)->clear_pose(); },
     "gripper.model.finger[0].pose is unset"},
    {"ModelStrokeInverted", [](auto& r) { Model(r)->set_width_max(0); }, "gripper.model.width_max"},
    {"ModelNoForce", [](auto& r) { Model(r)->set_force_max(0); }, "gripper.model.force_max"},
    {"ModelNoPad", [](auto& r) { Model(r)->set_pad_length(0); }, "gripper.model.pad_length"},
    {"ModelNoName", [](auto& r) { Model(r)->clear_name(); }, "gripper.model.name"},
    {"ModelFlangeUnset", [](auto& r) { Model(r)->clear_x_flange_tcp(); },
     "gripper.model.x_flange_tcp is unset"},
    {"BinUnset", [](auto& r) { r.clear_bin(); }, "bin is unset"},
    {"BinPoseUnset", [](auto& r) { r.mutable_bin()->clear_x_base_bin(); },
     "bin.x_base_bin is unset"},
    {"BinZeroWidth", [](auto& r) { r.mutable_bin()->mutable_inner_size()->set_y(0); },
     "bin.inner_size.y = 0"},
    {"BinNegativeWall", [](auto& r) { r.mutable_bin()->set_wall_thickness(-0.004); },
     "bin.wall_thickness"},
    {"BinNaNClearance", [](auto& r) { r.mutable_bin()->set_wall_clearance(kNaN); },
     "bin.wall_clearance"},
    {"UnknownStation", [](auto& r) { r.set_station_id("moon"); }, "station_id = 'moon'"},
    {"StartNotParallel", [](auto& r) { r.mutable_start()->add_names("arm_joint_1"); },
     "start.positions has 1 values for 2 names"},
    {"StartNaN", [](auto& r) { r.mutable_start()->set_positions(0, kNaN); },
     "start.positions[0] (waist_yaw)"},
    {"CarryPostureNotParallel", [](auto& r) { r.mutable_carry_posture()->add_positions(1); },
     "carry_posture.positions"},
    {"SceneWithoutBase", [](auto& r) { r.mutable_scene()->clear_x_world_base(); },
     "scene.x_world_base is unset"},
    {"SceneWithOccupancy",
     [](auto& r) { r.mutable_scene()->mutable_occupancy()->set_resolution(1); },
     "scene.occupancy is set"},
    {"MinScoreAboveOne", [](auto& r) { r.mutable_options()->set_min_score(1.5); },
     "options.min_score = 1.5"},
    {"TooManyGrasps", [](auto& r) { r.mutable_options()->set_max_grasps(5000); },
     "options.max_grasps = 5000"},
    {"NegativeApproach", [](auto& r) { r.mutable_options()->set_approach_distance(-0.1); },
     "options.approach_distance"},
    {"NaNLift", [](auto& r) { r.mutable_options()->set_lift_height(kNaN); }, "options.lift_height"},
    {"TooManyRejectedReported",
     [](auto& r) { r.mutable_options()->set_max_rejected_reported(kMaxRejectedReported + 1); },
     "options.max_rejected_reported"},
};

INSTANTIATE_TEST_SUITE_P(Cases, PlanGraspsInvalidTest, ::testing::ValuesIn(kGraspsCases),
                         CaseName<gpb::PlanGraspsRequest>);

class PlanGraspsConvertTest : public ::testing::Test {
 protected:
  void SetUp() override { ASSERT_TRUE(M().error.empty()) << M().error; }
};

TEST_F(PlanGraspsConvertTest, AValidRequestConvertsFieldByField) {
  const gpb::PlanGraspsRequest request = GoodGraspsRequest();
  const auto in = PlanGraspsFromProto(request, M().Context());
  ASSERT_TRUE(in.ok()) << in.status();
  ASSERT_EQ(in->parts.size(), 2u);
  EXPECT_EQ(in->parts[0].instance_id, "f1-i1");
  EXPECT_EQ(in->parts[1].cloud_label, 2u);
  EXPECT_EQ(in->parts[0].part_type, "bracket");
  EXPECT_TRUE(in->parts[0].X_B_P.translation().isApprox(Eigen::Vector3d(0.55, 0, 0.02)));
  EXPECT_TRUE(in->parts[0].pickable);
  EXPECT_FALSE(in->parts[1].pickable);  // OCCLUDED
  EXPECT_DOUBLE_EQ(in->parts[0].pickability, 0.8);
  EXPECT_DOUBLE_EQ(in->parts[0].position_stddev, 0.001);
  EXPECT_DOUBLE_EQ(in->parts[0].rotation_stddev, 0.01);
  EXPECT_EQ(in->target_instance_ids, std::vector<std::string>{"f1-i1"});
  ASSERT_EQ(in->cloud.points.size(), 3u);
  EXPECT_TRUE(in->cloud.points[1].isApprox(Eigen::Vector3f(0.7f, 0, 0.03f)));
  EXPECT_EQ(in->cloud.labels, (std::vector<uint32_t>{1, 2, 0}));
  EXPECT_EQ(in->gripper.name, "parallel_90");
  EXPECT_DOUBLE_EQ(in->gripper.width_max, M().grippers.at("parallel_90").width_max);
  EXPECT_TRUE(in->bin.X_B_bin.translation().isApprox(Eigen::Vector3d(0.6, 0, 0)));
  EXPECT_TRUE(in->bin.inner_size.isApprox(Eigen::Vector3d(0.4, 0.6, 0.2)));
  EXPECT_DOUBLE_EQ(in->bin.wall_thickness, 0.004);
  EXPECT_DOUBLE_EQ(in->bin.wall_clearance, 0.003);
  EXPECT_EQ(in->max_grasps, 5u);
  EXPECT_DOUBLE_EQ(in->min_score, 0.3);
  EXPECT_TRUE(in->model_free_fallback);
  EXPECT_DOUBLE_EQ(in->approach_distance, 0.07);
  EXPECT_DOUBLE_EQ(in->lift_height, 0.1);
  EXPECT_EQ(in->max_rejected_reported, 8u);
  EXPECT_EQ(in->reachability, nullptr);  // the service's
}

TEST_F(PlanGraspsConvertTest, AGripperModelConvertsLikeTheConfiguredOne) {
  gpb::PlanGraspsRequest request = GoodGraspsRequest();
  *request.mutable_gripper()->mutable_model() = RobotGripperModel();
  const auto in = PlanGraspsFromProto(request, M().Context());
  ASSERT_TRUE(in.ok()) << in.status();
  const Gripper& want = M().grippers.at("parallel_90");
  const Gripper& got = in->gripper;
  EXPECT_EQ(got.name, want.name);
  EXPECT_DOUBLE_EQ(got.width_min, want.width_min);
  EXPECT_DOUBLE_EQ(got.width_max, want.width_max);
  EXPECT_DOUBLE_EQ(got.force_max, want.force_max);
  EXPECT_DOUBLE_EQ(got.speed_max, want.speed_max);
  EXPECT_TRUE(got.X_flange_tcp.isApprox(want.X_flange_tcp, 1e-12));
  ASSERT_EQ(got.palm.size(), want.palm.size());
  ASSERT_EQ(got.finger.size(), want.finger.size());
  for (size_t i = 0; i < got.finger.size(); ++i) {
    EXPECT_TRUE(got.finger[i].shape.size.isApprox(want.finger[i].shape.size));
    EXPECT_TRUE(got.finger[i].X_parent_shape.isApprox(want.finger[i].X_parent_shape, 1e-12));
  }
  EXPECT_DOUBLE_EQ(got.pad_length, want.pad_length);
  EXPECT_DOUBLE_EQ(got.pad_width, want.pad_width);
  EXPECT_NEAR(got.pad_center_z, want.pad_center_z, 1e-12);  // from the first finger shape
}

TEST_F(PlanGraspsConvertTest, WithoutReachabilityTheSceneIsNotNeeded) {
  gpb::PlanGraspsRequest request = GoodGraspsRequest();
  request.clear_scene();
  request.mutable_options()->set_skip_reachability(true);
  EXPECT_TRUE(PlanGraspsFromProto(request, M().Context()).ok());
}

// The carry orientation the slip check follows: the configured carry posture by forward
// kinematics, the request's carry_posture joints over it; an unknown joint is refused by name.
TEST_F(PlanGraspsConvertTest, TheCarryPostureBecomesTheTcpOrientationAtTheTransfer) {
  const model::RobotModel& robot = *M().robot;
  const Eigen::VectorXd view = robot.named_poses().at("bin_view");
  ConvertContext context = M().Context();
  gpb::PlanGraspsRequest request = GoodGraspsRequest();
  auto none = PlanGraspsFromProto(request, context);
  ASSERT_TRUE(none.ok()) << none.status();
  EXPECT_FALSE(none->R_B_T_carry.has_value());  // no robot: no carry check
  context.robot = &robot;
  context.carry_default = &view;
  auto in = PlanGraspsFromProto(request, context);
  ASSERT_TRUE(in.ok()) << in.status();
  ASSERT_TRUE(in->R_B_T_carry.has_value());
  EXPECT_TRUE(in->R_B_T_carry->isApprox(robot.ForwardKinematics(view, "tcp")->linear(), 1e-12));
  // One joint of the request over the configured posture.
  request.mutable_carry_posture()->add_names("arm_joint_7");
  request.mutable_carry_posture()->add_positions(view[7] - 0.5);
  Eigen::VectorXd turned = view;
  turned[7] -= 0.5;
  ASSERT_EQ(robot.actuated_joints()[7], "arm_joint_7");
  in = PlanGraspsFromProto(request, context);
  ASSERT_TRUE(in.ok()) << in.status();
  EXPECT_TRUE(in->R_B_T_carry->isApprox(robot.ForwardKinematics(turned, "tcp")->linear(), 1e-12));
  request.mutable_carry_posture()->set_names(0, "elbow_x");
  in = PlanGraspsFromProto(request, context);
  EXPECT_EQ(in.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_THAT(in.status().message(), HasSubstr("carry_posture.names[0] = 'elbow_x'"));
}

TEST_F(PlanGraspsConvertTest, WithoutModelFreeFallbackTheCloudMayBeEmpty) {
  gpb::PlanGraspsRequest request = GoodGraspsRequest();
  request.clear_scene_cloud();
  request.mutable_options()->set_model_free_fallback(false);
  const auto in = PlanGraspsFromProto(request, M().Context());
  ASSERT_TRUE(in.ok()) << in.status();
  EXPECT_TRUE(in->cloud.points.empty());
  EXPECT_TRUE(in->cloud.labels.empty());
}

TEST_F(PlanGraspsConvertTest, ACapsuleBecomesACylinderAndTwoSpheres) {
  gpb::PlanGraspsRequest request = GoodGraspsRequest();
  gpb::GripperModel* model = Model(request);
  cpb::PlacedShape* extra = model->add_palm();
  SetPose(extra->mutable_pose(), 0, 0, -0.1);
  extra->mutable_shape()->mutable_capsule()->set_radius(0.02);
  extra->mutable_shape()->mutable_capsule()->set_length(0.06);
  const auto in = PlanGraspsFromProto(request, M().Context());
  ASSERT_TRUE(in.ok()) << in.status();
  const size_t n = M().grippers.at("parallel_90").palm.size();
  ASSERT_EQ(in->gripper.palm.size(), n + 3);
  EXPECT_EQ(in->gripper.palm[n].shape.type, model::ShapeType::kCylinder);
  EXPECT_EQ(in->gripper.palm[n + 1].shape.type, model::ShapeType::kSphere);
  EXPECT_NEAR(in->gripper.palm[n + 1].X_parent_shape.translation().z(), -0.13, 1e-12);
  EXPECT_NEAR(in->gripper.palm[n + 2].X_parent_shape.translation().z(), -0.07, 1e-12);
}

// --- PlanPlacement --------------------------------------------------------------------------

using PlacementCase = Case<gpb::PlanPlacementRequest>;

class PlanPlacementInvalidTest : public ::testing::TestWithParam<PlacementCase> {};

TEST_P(PlanPlacementInvalidTest, IsInvalidArgumentNamingTheField) {
  ASSERT_TRUE(M().error.empty()) << M().error;
  gpb::PlanPlacementRequest request = GoodPlacementRequest();
  ASSERT_TRUE(PlanPlacementFromProto(request, M().Context()).ok());
  GetParam().breaks(request);
  const auto converted = PlanPlacementFromProto(request, M().Context());
  ASSERT_FALSE(converted.ok()) << "accepted: " << request.ShortDebugString().substr(0, 400);
  EXPECT_EQ(converted.status().code(), absl::StatusCode::kInvalidArgument) << converted.status();
  EXPECT_THAT(std::string(converted.status().message()), HasSubstr(GetParam().fragment));
}

void ToConveyor(gpb::PlanPlacementRequest& r) {
  SetPose(r.mutable_conveyor()->mutable_x_base_conveyor(), 0.3, 0.6, 0.2);
  r.mutable_conveyor()->set_release_height(0.01);
}

const PlacementCase kPlacementCases[] = {
    {"UnknownPartType", [](auto& r) { r.set_part_type("foo"); },
     "part_type = 'foo' is not in the part library"},
    {"HeldPoseUnset", [](auto& r) { r.clear_x_tcp_part(); }, "x_tcp_part is unset"},
    {"HeldPoseNaN", [](auto& r) { r.mutable_x_tcp_part()->mutable_translation()->set_z(kNaN); },
     "x_tcp_part.translation.z"},
    {"HeldPoseNonUnit", [](auto& r) { r.mutable_x_tcp_part()->mutable_rotation()->set_x(0.5); },
     "x_tcp_part.rotation"},
    {"TargetUnset", [](auto& r) { r.clear_target(); }, "target is unset"},
    {"FixtureIdEmpty", [](auto& r) { r.mutable_fixture()->clear_fixture_id(); },
     "fixture.fixture_id is empty"},
    {"FixtureIdUnknown", [](auto& r) { r.mutable_fixture()->set_fixture_id("lathe"); },
     "fixture.fixture_id = 'lathe'"},
    {"FixturePoseUnset", [](auto& r) { r.mutable_fixture()->clear_x_base_fixture(); },
     "fixture.x_base_fixture is unset"},
    {"ConveyorPoseUnset",
     [](auto& r) {
       ToConveyor(r);
       r.mutable_conveyor()->clear_x_base_conveyor();
     },
     "conveyor.x_base_conveyor is unset"},
    {"ConveyorNegativeRelease",
     [](auto& r) {
       ToConveyor(r);
       r.mutable_conveyor()->set_release_height(-0.01);
     },
     "conveyor.release_height = -0.01"},
    {"ConveyorNaNRelease",
     [](auto& r) {
       ToConveyor(r);
       r.mutable_conveyor()->set_release_height(kNaN);
     },
     "conveyor.release_height"},
    {"GripperUnset", [](auto& r) { r.clear_gripper(); }, "gripper is unset"},
    {"UnknownGripperId", [](auto& r) { r.mutable_gripper()->set_gripper_id("x"); },
     "gripper.gripper_id = 'x'"},
    {"NegativeWidth", [](auto& r) { r.set_grasp_width(-0.01); }, "grasp_width = -0.01"},
    {"WidthBeyondStroke", [](auto& r) { r.set_grasp_width(0.5); },
     "grasp_width = 0.5 m exceeds the gripper's width_max"},
    {"LongRetreat", [](auto& r) { r.mutable_options()->set_retreat_distance(2); },
     "options.retreat_distance = 2"},
    {"NaNApproach", [](auto& r) { r.mutable_options()->set_approach_distance(kNaN); },
     "options.approach_distance"},
    {"SceneWithoutBase", [](auto& r) { r.mutable_scene()->clear_x_world_base(); },
     "scene.x_world_base is unset"},
    {"StartNaN",
     [](auto& r) {
       r.mutable_start()->add_names("waist_yaw");
       r.mutable_start()->add_positions(kNaN);
     },
     "start.positions[0]"},
};

INSTANTIATE_TEST_SUITE_P(Cases, PlanPlacementInvalidTest, ::testing::ValuesIn(kPlacementCases),
                         CaseName<gpb::PlanPlacementRequest>);

class PlanPlacementConvertTest : public ::testing::Test {
 protected:
  void SetUp() override { ASSERT_TRUE(M().error.empty()) << M().error; }
};

TEST_F(PlanPlacementConvertTest, AFixtureRequestConvertsFieldByField) {
  const auto in = PlanPlacementFromProto(GoodPlacementRequest(), M().Context());
  ASSERT_TRUE(in.ok()) << in.status();
  EXPECT_EQ(in->part_type, "bracket");
  ASSERT_NE(in->request.part, nullptr);
  EXPECT_EQ(in->request.part, M().parts->Find("bracket"));
  EXPECT_TRUE(in->request.X_T_P.translation().isApprox(Eigen::Vector3d(0, 0, 0.03)));
  EXPECT_DOUBLE_EQ(in->request.grasp_width, 0.0435);
  EXPECT_EQ(in->request.target, PlacementRequestIn::Target::kFixture);
  EXPECT_TRUE(in->request.X_B_fixture.translation().isApprox(Eigen::Vector3d(0.6, -0.2, 0.1)));
  EXPECT_DOUBLE_EQ(in->request.approach_distance, 0.05);
  EXPECT_DOUBLE_EQ(in->request.retreat_distance, 0.07);
  EXPECT_DOUBLE_EQ(in->request.release_margin, 0.008);
  EXPECT_EQ(in->gripper.name, "parallel_90");
  EXPECT_EQ(in->reachability, nullptr);
}

TEST_F(PlanPlacementConvertTest, AConveyorRequestConverts) {
  gpb::PlanPlacementRequest request = GoodPlacementRequest();
  ToConveyor(request);
  const auto in = PlanPlacementFromProto(request, M().Context());
  ASSERT_TRUE(in.ok()) << in.status();
  EXPECT_EQ(in->request.target, PlacementRequestIn::Target::kConveyor);
  EXPECT_TRUE(in->request.X_B_conveyor.translation().isApprox(Eigen::Vector3d(0.3, 0.6, 0.2)));
  EXPECT_DOUBLE_EQ(in->request.release_height, 0.01);
}

TEST_F(PlanPlacementConvertTest, TheFixtureMayBeNamedByItsSolid) {
  gpb::PlanPlacementRequest request = GoodPlacementRequest();
  request.mutable_fixture()->set_fixture_id(M().cell->fixture.solid);
  EXPECT_TRUE(PlanPlacementFromProto(request, M().Context()).ok());
}

}  // namespace
}  // namespace cell::grasp::test
