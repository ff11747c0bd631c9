// Result conversions of the perception adapter: every field of DetectPartsResponse, the packed
// little-endian scene cloud, enum mappings, model figures and localization results.
#include <cstring>
#include <vector>

#include "gmock/gmock.h"
#include "gtest/gtest.h"
#include "services/perception/grpc/convert.h"

namespace cell::perception {
namespace {

namespace cpb = ::cell::common::v1;

std::vector<float> ReadFloats(const std::string& bytes) {
  std::vector<float> v(bytes.size() / 4);
  std::memcpy(v.data(), bytes.data(), 4 * v.size());
  return v;
}

Eigen::Isometry3d Pose(double x, double yaw) {
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.linear() = Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  X.translation() = Eigen::Vector3d(x, 0.1, 0.2);
  return X;
}

Eigen::Isometry3d FromProto(const cpb::Pose& p) {
  absl::StatusOr<Eigen::Isometry3d> X = PoseFromProto(p, "test");
  EXPECT_TRUE(X.ok()) << X.status();
  return X.value_or(Eigen::Isometry3d::Identity());
}

DetectResult TwoInstances() {
  DetectResult r;
  r.outcome = Outcome::kOk;
  r.message = "1 pickable, 1 COVERED";
  Instance a;
  a.part_type = "bracket";
  a.label = 3;
  a.X_BP = Pose(0.5, 0.3);
  a.score = 0.91;
  a.visibility = 0.8;
  a.pickability = 0.77;
  a.rank = 1;
  a.fit_rmse = 0.0011;
  a.inlier_points = 812;
  a.free_space_violation = 0.01;
  a.height_above_bin_floor = 0.04;
  a.position_stddev = 0.0004;
  a.rotation_stddev = 0.006;
  a.estimator = EstimatorKind::kFpfhRansac;
  Instance b = a;
  b.label = 5;
  b.rank = 0;
  b.rejection = Rejection::kCovered;
  b.rejection_detail = "covered 0.31 > 0.12";
  b.estimator = EstimatorKind::kPpf;
  r.instances = {a, b};
  r.scene_cloud.points = {{1, 2, 3}, {-4, 5.5f, 6}};
  r.scene_cloud.normals = {{0, 0, 1}, {1, 0, 0}};
  r.scene_labels = {3, 0};
  r.X_B_bin = Pose(0.7, 0.05);
  r.bin_refined = true;
  r.valid_depth_fraction = 0.93;
  r.timings = {0.001, 0.002, 0.003, 0.004, 0.005, 0.016};
  return r;
}

TEST(DetectResultToProto, FillsEveryField) {
  v1::DetectPartsRequest request;
  request.mutable_frame()->set_frame_id(42);
  request.mutable_frame()->mutable_stamp()->set_robot_time_s(12.5);
  request.mutable_roi()->mutable_bin();
  v1::DetectPartsResponse out;
  DetectResultToProto(TwoInstances(), request, &out);

  EXPECT_EQ(out.outcome(), v1::DETECTION_OUTCOME_OK);
  EXPECT_EQ(out.message(), "1 pickable, 1 COVERED");
  ASSERT_EQ(out.instances_size(), 2);
  const v1::PartInstance& a = out.instances(0);
  EXPECT_EQ(a.instance_id(), "f42-i1");
  EXPECT_EQ(a.cloud_label(), 3u);
  EXPECT_EQ(a.part_type(), "bracket");
  EXPECT_TRUE(FromProto(a.x_base_part()).isApprox(Pose(0.5, 0.3), 1e-12));
  EXPECT_EQ(a.score(), 0.91);
  EXPECT_EQ(a.visibility(), 0.8);
  EXPECT_EQ(a.pickability(), 0.77);
  EXPECT_EQ(a.rank(), 1u);
  EXPECT_EQ(a.rejection(), v1::INSTANCE_REJECTION_NONE);
  EXPECT_EQ(a.fit_rmse(), 0.0011);
  EXPECT_EQ(a.inlier_points(), 812u);
  EXPECT_EQ(a.free_space_violation(), 0.01);
  EXPECT_EQ(a.height_above_bin_floor(), 0.04);
  EXPECT_EQ(a.position_stddev(), 0.0004);
  EXPECT_EQ(a.rotation_stddev(), 0.006);
  EXPECT_EQ(a.estimator(), v1::POSE_ESTIMATOR_FPFH_RANSAC);
  const v1::PartInstance& b = out.instances(1);
  EXPECT_EQ(b.instance_id(), "f42-i2");
  EXPECT_EQ(b.rank(), 0u);
  EXPECT_EQ(b.rejection(), v1::INSTANCE_REJECTION_COVERED);
  EXPECT_EQ(b.rejection_detail(), "covered 0.31 > 0.12");
  EXPECT_EQ(b.estimator(), v1::POSE_ESTIMATOR_PPF);

  const cpb::PointCloud& cloud = out.scene_cloud();
  EXPECT_EQ(cloud.frame(), "base");
  EXPECT_EQ(cloud.num_points(), 2u);
  EXPECT_EQ(ReadFloats(cloud.xyz()), (std::vector<float>{1, 2, 3, -4, 5.5f, 6}));
  EXPECT_EQ(ReadFloats(cloud.normals()), (std::vector<float>{0, 0, 1, 1, 0, 0}));
  ASSERT_EQ(cloud.labels().size(), 8u);
  uint32_t labels[2];
  std::memcpy(labels, cloud.labels().data(), 8);
  EXPECT_EQ(labels[0], 3u);
  EXPECT_EQ(labels[1], 0u);
  EXPECT_EQ(cloud.stamp().robot_time_s(), 12.5);

  EXPECT_TRUE(out.has_x_base_bin());
  EXPECT_TRUE(FromProto(out.x_base_bin()).isApprox(Pose(0.7, 0.05), 1e-12));
  EXPECT_TRUE(out.bin_refined());
  EXPECT_EQ(out.valid_depth_fraction(), 0.93);
  EXPECT_TRUE(out.used_nominal_intrinsics());
  EXPECT_EQ(out.frame_id(), 42u);
  EXPECT_EQ(out.timings().preprocess_s(), 0.001);
  EXPECT_EQ(out.timings().segmentation_s(), 0.002);
  EXPECT_EQ(out.timings().pose_s(), 0.003);
  EXPECT_EQ(out.timings().refine_s(), 0.004);
  EXPECT_EQ(out.timings().verify_s(), 0.005);
  EXPECT_EQ(out.timings().total_s(), 0.016);
}

TEST(DetectResultToProto, WithoutBinCalibratedIntrinsicsOrCloud) {
  v1::DetectPartsRequest request;
  request.mutable_intrinsics()->set_fx(1);
  request.mutable_options()->set_omit_scene_cloud(true);
  v1::DetectPartsResponse out;
  DetectResultToProto(TwoInstances(), request, &out);
  EXPECT_FALSE(out.has_x_base_bin());
  EXPECT_FALSE(out.used_nominal_intrinsics());
  EXPECT_FALSE(out.has_scene_cloud());
}

TEST(SceneCloudToProto, OmitsNormalsAndLabelsThatAreNotParallel) {
  Cloud c;
  c.points = {{1, 2, 3}};
  cpb::PointCloud out;
  SceneCloudToProto(c, {1, 2}, &out);
  EXPECT_EQ(out.num_points(), 1u);
  EXPECT_EQ(out.xyz().size(), 12u);
  EXPECT_TRUE(out.normals().empty());
  EXPECT_TRUE(out.labels().empty());
}

TEST(Enums, EveryOutcomeAndRejectionHasItsProtoValueAndLabel) {
  EXPECT_EQ(OutcomeToProto(Outcome::kOk), v1::DETECTION_OUTCOME_OK);
  EXPECT_EQ(OutcomeToProto(Outcome::kNoPartFound), v1::DETECTION_OUTCOME_NO_PART_FOUND);
  EXPECT_EQ(OutcomeToProto(Outcome::kNonePickable), v1::DETECTION_OUTCOME_NONE_PICKABLE);
  EXPECT_STREQ(OutcomeLabel(Outcome::kNonePickable), "none_pickable");
  const std::vector<std::pair<Rejection, v1::InstanceRejection>> rejections = {
      {Rejection::kNone, v1::INSTANCE_REJECTION_NONE},
      {Rejection::kLowScore, v1::INSTANCE_REJECTION_LOW_SCORE},
      {Rejection::kOccluded, v1::INSTANCE_REJECTION_OCCLUDED},
      {Rejection::kCovered, v1::INSTANCE_REJECTION_COVERED},
      {Rejection::kFreeSpaceViolation, v1::INSTANCE_REJECTION_FREE_SPACE_VIOLATION},
      {Rejection::kOutsideRoi, v1::INSTANCE_REJECTION_OUTSIDE_ROI},
      {Rejection::kGraspSideHidden, v1::INSTANCE_REJECTION_GRASP_SIDE_HIDDEN},
      {Rejection::kUncertainPose, v1::INSTANCE_REJECTION_UNCERTAIN_POSE},
      {Rejection::kOutOfView, v1::INSTANCE_REJECTION_OUT_OF_VIEW}};
  for (const auto& [core, proto] : rejections) {
    EXPECT_EQ(RejectionToProto(core), proto);
    // The metric label is the proto name without its prefix, in lower case.
    std::string name = v1::InstanceRejection_Name(proto).substr(strlen("INSTANCE_REJECTION_"));
    for (char& ch : name) ch = static_cast<char>(std::tolower(ch));
    EXPECT_EQ(RejectionLabel(core), name);
  }
  EXPECT_EQ(EstimatorToProto(EstimatorKind::kPpf), v1::POSE_ESTIMATOR_PPF);
  EXPECT_STREQ(EstimatorLabel(EstimatorKind::kFpfhRansac), "fpfh_ransac");
}

TEST(PartModelInfoToProto, FiguresAndSymmetries) {
  PartModel m;
  m.part_type = "flange";
  m.digest = "ab12";
  m.estimator_kind = EstimatorKind::kFpfhRansac;
  m.points.points.resize(321);
  m.diameter = 0.12;
  m.symmetries = {Pose(0, M_PI), Pose(0, M_PI / 2)};
  v1::PartModelInfo out;
  PartModelInfoToProto(m, &out);
  EXPECT_EQ(out.part_type(), "flange");
  EXPECT_EQ(out.model_digest(), "ab12");
  EXPECT_EQ(out.estimator(), v1::POSE_ESTIMATOR_FPFH_RANSAC);
  EXPECT_EQ(out.model_points(), 321u);
  EXPECT_EQ(out.diameter(), 0.12);
  ASSERT_EQ(out.symmetries_size(), 2);
  EXPECT_TRUE(FromProto(out.symmetries(1)).isApprox(Pose(0, M_PI / 2), 1e-12));
}

TEST(LocalizationResults, FixtureAndStation) {
  LocalizationResult r;
  r.outcome = LocalizationOutcome::kLowConfidence;
  r.message = "residual 2.1 mm";
  r.X_B_target = Pose(0.4, 0.1);
  r.X_W_base = Pose(2.0, 0.2);
  r.X_station_base = Pose(0.01, 0.003);
  r.correction = Pose(0.02, 0.004);
  r.quality.method = LocalizationMethod::kFiducials;
  r.quality.residual = 0.0021;
  r.quality.fiducial_ids = {3, 7};
  v1::LocateFixtureResponse f;
  LocateFixtureResultToProto(r, &f);
  EXPECT_EQ(f.outcome(), v1::LOCALIZATION_OUTCOME_LOW_CONFIDENCE);
  EXPECT_EQ(f.message(), "residual 2.1 mm");
  EXPECT_TRUE(FromProto(f.x_base_fixture()).isApprox(Pose(0.4, 0.1), 1e-12));
  EXPECT_TRUE(FromProto(f.x_world_base()).isApprox(Pose(2.0, 0.2), 1e-12));
  EXPECT_TRUE(FromProto(f.correction()).isApprox(Pose(0.02, 0.004), 1e-12));
  EXPECT_EQ(f.quality().method(), v1::LOCALIZATION_METHOD_FIDUCIALS);
  EXPECT_EQ(f.quality().residual(), 0.0021);
  EXPECT_THAT(f.quality().fiducial_ids(), ::testing::ElementsAre(3u, 7u));
  v1::LocateStationResponse s;
  LocateStationResultToProto(r, &s);
  EXPECT_TRUE(FromProto(s.x_station_base()).isApprox(Pose(0.01, 0.003), 1e-12));
  r.outcome = LocalizationOutcome::kNotVisible;
  v1::LocateStationResponse none;
  LocateStationResultToProto(r, &none);
  EXPECT_EQ(none.outcome(), v1::LOCALIZATION_OUTCOME_NOT_VISIBLE);
  EXPECT_FALSE(none.has_x_world_base());  // no measurement: no pose
}

}  // namespace
}  // namespace cell::perception
