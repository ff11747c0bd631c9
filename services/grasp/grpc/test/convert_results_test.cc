// Result conversions of the grasp adapter (grasps with their score terms, poses and IK seeds,
// the rejection tally, placements) and the value round trips (gripper, scene cloud, part).
#include "gmock/gmock.h"
#include "services/grasp/grpc/test/convert_fixture.h"

namespace cell::grasp::test {
namespace {

Eigen::Isometry3d Pose(double x, double y, double z, double yaw) {
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.linear() = Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  X.translation() = Eigen::Vector3d(x, y, z);
  return X;
}

Eigen::Isometry3d FromProto(const cpb::Pose& pose) {
  auto X = PoseFromProto(pose, "pose");
  EXPECT_TRUE(X.ok()) << X.status();
  return X.value_or(Eigen::Isometry3d::Identity());
}

Candidate Grasp(const std::string& id, Source source, double score) {
  Candidate c;
  c.instance_id = id;
  c.part_type = "bracket";
  c.cloud_label = 3;
  c.source = source;
  c.X_B_T_pregrasp = Pose(0.5, 0.1, 0.2, 0.3);
  c.X_B_T_grasp = Pose(0.5, 0.1, 0.12, 0.3);
  c.X_B_T_lift = Pose(0.5, 0.1, 0.24, 0.3);
  c.X_T_P = Pose(0, 0, 0.03, -0.3);
  c.open_width = 0.056;
  c.grasp_width = 0.044;
  c.grip_force = 80;
  c.terms = {0.9, 0.8, 0.7, 0.6, 0.5, 0.4};
  c.score = score;
  c.grasp_joint_positions = {0.1, -0.2, 0.3};
  return c;
}

TEST(ConvertResultsTest, GraspsKeepTheirOrderPosesTermsAndSeeds) {
  PlanGraspsOut out;
  out.ok = true;
  out.message = "2 grasps";
  out.grasps = {Grasp("f1-i1", Source::kAnnotation, 0.8), Grasp("f1-i2", Source::kModelFree, 0.6)};
  out.candidates_generated = 40;
  out.rejection_counts = {
      {Rejection::kCollisionBinWall, 31}, {Rejection::kUnreachable, 7}, {Rejection::kLowScore, 0}};
  Candidate rejected = Grasp("f1-i2", Source::kModelSampled, 0.1);
  rejected.rejection = Rejection::kCollisionBinWall;
  rejected.detail = "left finger 3.2 mm into the bin wall";
  out.rejected = {rejected};
  out.planning_time_s = 0.012;

  gpb::PlanGraspsResponse response;
  PlanGraspsOutToProto(out, 0.05, &response);
  EXPECT_EQ(response.outcome(), gpb::GRASP_OUTCOME_OK);
  EXPECT_EQ(response.message(), "2 grasps");
  ASSERT_EQ(response.grasps_size(), 2);
  const gpb::Grasp& g = response.grasps(0);
  EXPECT_EQ(g.grasp_id(), "g0");
  EXPECT_EQ(response.grasps(1).grasp_id(), "g1");
  EXPECT_EQ(g.instance_id(), "f1-i1");
  EXPECT_EQ(g.part_type(), "bracket");
  EXPECT_EQ(g.cloud_label(), 3u);
  EXPECT_EQ(g.source(), gpb::GRASP_SOURCE_ANNOTATION);
  EXPECT_EQ(response.grasps(1).source(), gpb::GRASP_SOURCE_MODEL_FREE);
  EXPECT_TRUE(FromProto(g.x_base_tcp_pregrasp()).isApprox(out.grasps[0].X_B_T_pregrasp, 1e-12));
  EXPECT_TRUE(FromProto(g.x_base_tcp_grasp()).isApprox(out.grasps[0].X_B_T_grasp, 1e-12));
  EXPECT_TRUE(FromProto(g.x_base_tcp_lift()).isApprox(out.grasps[0].X_B_T_lift, 1e-12));
  EXPECT_TRUE(FromProto(g.x_tcp_part()).isApprox(out.grasps[0].X_T_P, 1e-12));
  EXPECT_DOUBLE_EQ(g.open_width(), 0.056);
  EXPECT_DOUBLE_EQ(g.grasp_width(), 0.044);
  EXPECT_DOUBLE_EQ(g.grip_force(), 80);
  EXPECT_DOUBLE_EQ(g.close_speed(), 0.05);
  EXPECT_DOUBLE_EQ(g.score(), 0.8);
  EXPECT_DOUBLE_EQ(g.terms().antipodality(), 0.9);
  EXPECT_DOUBLE_EQ(g.terms().friction_margin(), 0.8);
  EXPECT_DOUBLE_EQ(g.terms().slip_margin(), 0.7);
  EXPECT_DOUBLE_EQ(g.terms().clearance(), 0.6);
  EXPECT_DOUBLE_EQ(g.terms().reachability(), 0.5);
  EXPECT_DOUBLE_EQ(g.terms().pickability(), 0.4);
  EXPECT_THAT(g.grasp_joint_positions(), ::testing::ElementsAre(0.1, -0.2, 0.3));
  EXPECT_EQ(response.candidates_generated(), 40u);
  // Zero counts are left out; the others in reason order.
  ASSERT_EQ(response.rejection_counts_size(), 2);
  EXPECT_EQ(response.rejection_counts(0).reason(), gpb::REJECTION_REASON_COLLISION_BIN_WALL);
  EXPECT_EQ(response.rejection_counts(0).count(), 31u);
  EXPECT_EQ(response.rejection_counts(1).reason(), gpb::REJECTION_REASON_UNREACHABLE);
  ASSERT_EQ(response.rejected_size(), 1);
  EXPECT_EQ(response.rejected(0).instance_id(), "f1-i2");
  EXPECT_EQ(response.rejected(0).source(), gpb::GRASP_SOURCE_MODEL_SAMPLED);
  EXPECT_EQ(response.rejected(0).reason(), gpb::REJECTION_REASON_COLLISION_BIN_WALL);
  EXPECT_EQ(response.rejected(0).detail(), "left finger 3.2 mm into the bin wall");
  EXPECT_TRUE(FromProto(response.rejected(0).x_base_tcp_grasp()).isApprox(rejected.X_B_T_grasp));
  EXPECT_DOUBLE_EQ(response.planning_time_s(), 0.012);
}

TEST(ConvertResultsTest, NoGraspIsAnOutcome) {
  PlanGraspsOut out;
  out.message = "no grasp: 12 of 12 COLLISION_BIN_WALL";
  gpb::PlanGraspsResponse response;
  PlanGraspsOutToProto(out, 0.05, &response);
  EXPECT_EQ(response.outcome(), gpb::GRASP_OUTCOME_NO_GRASP);
  EXPECT_EQ(response.message(), out.message);
  EXPECT_EQ(response.grasps_size(), 0);
}

TEST(ConvertResultsTest, EveryRejectionHasItsProtoReasonAndALabel) {
  // The core's enum follows the proto's order (grasp_types.h).
  for (int r = 1; r < kRejectionCount; ++r) {
    const auto rejection = static_cast<Rejection>(r);
    EXPECT_EQ(static_cast<int>(RejectionToProto(rejection)), r);
    const std::string proto_name =
        gpb::RejectionReason_Name(RejectionToProto(rejection)).substr(strlen("REJECTION_REASON_"));
    EXPECT_EQ(proto_name, RejectionName(rejection));
    EXPECT_EQ(RejectionLabel(rejection).size(), proto_name.size());
  }
  EXPECT_EQ(RejectionLabel(Rejection::kCollisionBinWall), "collision_bin_wall");
  EXPECT_STREQ(SourceLabel(Source::kModelSampled), "model_sampled");
}

TEST(ConvertResultsTest, APlacementCarriesEveryPoseAndFigure) {
  PlacementOut out;
  out.ok = true;
  out.message = "seated";
  out.X_B_T_preplace = Pose(0.6, -0.2, 0.25, 0.1);
  out.X_B_T_place = Pose(0.6, -0.2, 0.19, 0.1);
  out.X_B_T_retreat = Pose(0.6, -0.2, 0.27, 0.1);
  out.X_B_P = Pose(0.6, -0.2, 0.1, 0.1);
  out.insertion_direction_B = Eigen::Vector3d(0, 0, -1);
  out.insertion_distance = 0.06;
  out.max_insertion_force = 40;
  out.release_width = 0.054;
  out.seat_clearance = 0.0002;
  gpb::PlanPlacementResponse response;
  PlacementOutToProto(out, &response);
  EXPECT_EQ(response.outcome(), gpb::PLACEMENT_OUTCOME_OK);
  EXPECT_EQ(response.message(), "seated");
  const gpb::Placement& p = response.placement();
  EXPECT_TRUE(FromProto(p.x_base_tcp_preplace()).isApprox(out.X_B_T_preplace, 1e-12));
  EXPECT_TRUE(FromProto(p.x_base_tcp_place()).isApprox(out.X_B_T_place, 1e-12));
  EXPECT_TRUE(FromProto(p.x_base_tcp_retreat()).isApprox(out.X_B_T_retreat, 1e-12));
  EXPECT_TRUE(FromProto(p.x_base_part()).isApprox(out.X_B_P, 1e-12));
  EXPECT_DOUBLE_EQ(p.insertion_direction().z(), -1);
  EXPECT_DOUBLE_EQ(p.insertion_distance(), 0.06);
  EXPECT_DOUBLE_EQ(p.max_insertion_force(), 40);
  EXPECT_DOUBLE_EQ(p.release_width(), 0.054);
  EXPECT_DOUBLE_EQ(p.seat_clearance(), 0.0002);
  EXPECT_EQ(response.reasons_size(), 0);
}

TEST(ConvertResultsTest, NoPlacementGivesItsReasonsAndNoPoses) {
  PlacementOut out;
  out.reasons = {Rejection::kCollisionTarget, Rejection::kUnreachable};
  out.message = "pre-place unreachable";
  gpb::PlanPlacementResponse response;
  PlacementOutToProto(out, &response);
  EXPECT_EQ(response.outcome(), gpb::PLACEMENT_OUTCOME_NO_PLACEMENT);
  EXPECT_FALSE(response.has_placement());
  EXPECT_THAT(response.reasons(), ::testing::ElementsAre(gpb::REJECTION_REASON_COLLISION_TARGET,
                                                         gpb::REJECTION_REASON_UNREACHABLE));
}

TEST(ConvertRoundTripTest, SceneCloudAndPartSurviveTheWire) {
  SceneCloud cloud;
  cloud.points = {{0.1f, 0.2f, 0.3f}, {-0.4f, 0.5f, 0.0f}};
  cloud.labels = {7, 0};
  cpb::PointCloud proto;
  SceneCloudToProto(cloud, &proto);
  auto back = SceneCloudFromProto(proto, "scene_cloud");
  ASSERT_TRUE(back.ok()) << back.status();
  ASSERT_EQ(back->points.size(), 2u);
  EXPECT_EQ(back->points[1], cloud.points[1]);
  EXPECT_EQ(back->labels, cloud.labels);

  const Models& m = Models::Get();
  ASSERT_TRUE(m.error.empty()) << m.error;
  PartIn part;
  part.instance_id = "f3-i1";
  part.cloud_label = 4;
  part.part_type = "flange";
  part.X_B_P = Pose(0.5, 0.1, 0.03, 1.0);
  part.pickability = 0.6;
  part.pickable = false;
  part.position_stddev = 0.002;
  ppb::PartInstance instance;
  PartInToProto(part, &instance);
  auto again = PartInFromProto(instance, "parts[0]", m.Context());
  ASSERT_TRUE(again.ok()) << again.status();
  EXPECT_EQ(again->instance_id, part.instance_id);
  EXPECT_EQ(again->cloud_label, 4u);
  EXPECT_EQ(again->part_type, "flange");
  EXPECT_TRUE(again->X_B_P.isApprox(part.X_B_P, 1e-12));
  EXPECT_FALSE(again->pickable);
  EXPECT_DOUBLE_EQ(again->position_stddev, 0.002);

  Bin bin;
  bin.X_B_bin = Pose(0.6, 0, 0.01, 0.02);
  bin.inner_size = {0.4, 0.6, 0.2};
  bin.wall_thickness = 0.004;
  gpb::BinModel bin_proto;
  BinToProto(bin, &bin_proto);
  auto bin_back = BinFromProto(true, bin_proto, "bin");
  ASSERT_TRUE(bin_back.ok()) << bin_back.status();
  EXPECT_TRUE(bin_back->X_B_bin.isApprox(bin.X_B_bin, 1e-12));
  EXPECT_EQ(bin_back->inner_size, bin.inner_size);
}

}  // namespace
}  // namespace cell::grasp::test
