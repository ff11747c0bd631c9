// Request conversions of the perception adapter: every bad input of the proto comments is
// INVALID_ARGUMENT (NOT_FOUND for a missing mesh file) naming the field path and the value;
// good input converts exactly (depth encodings, row padding, intrinsics, poses).
#include <cmath>
#include <cstring>
#include <limits>
#include <string>
#include <vector>

#include "gmock/gmock.h"
#include "gtest/gtest.h"
#include "services/perception/grpc/convert.h"

namespace cell::perception {
namespace {

namespace cpb = ::cell::common::v1;
using ::testing::HasSubstr;

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr int kW = 64, kH = 48;

std::string Floats(const std::vector<float>& v) {
  std::string s(4 * v.size(), '\0');
  std::memcpy(s.data(), v.data(), s.size());
  return s;
}

void Identity(cpb::Pose* pose) { pose->mutable_rotation()->set_w(1); }

/// A valid request: 64 x 48 F32 depth at 0.5 m, colour, pinhole intrinsics, one part type.
v1::DetectPartsRequest Valid() {
  v1::DetectPartsRequest r;
  cpb::RgbdFrame* f = r.mutable_frame();
  f->set_frame_id(42);
  cpb::Image* d = f->mutable_depth();
  d->set_width(kW);
  d->set_height(kH);
  d->set_encoding(cpb::IMAGE_ENCODING_DEPTH_F32_M);
  d->set_data(Floats(std::vector<float>(kW * kH, 0.5f)));
  cpb::Image* c = f->mutable_color();
  c->set_width(kW);
  c->set_height(kH);
  c->set_encoding(cpb::IMAGE_ENCODING_RGB8);
  c->set_data(std::string(3 * kW * kH, '\x7f'));
  cpb::CameraIntrinsics* k = f->mutable_intrinsics();
  k->set_width(kW);
  k->set_height(kH);
  k->set_fx(60);
  k->set_fy(61);
  k->set_cx(31.5);
  k->set_cy(23.5);
  k->set_distortion_model(cpb::DISTORTION_MODEL_NONE);
  f->set_depth_min(0.2);
  f->set_depth_max(2.0);
  Identity(r.mutable_x_base_camera());
  r.add_part_types("bracket");
  return r;
}

void ExpectCode(const v1::DetectPartsRequest& r, absl::StatusCode code,
                const std::vector<std::string>& fragments, const ConvertLimits& limits = {}) {
  const absl::StatusOr<DetectRequest> out = DetectRequestFromProto(r, limits);
  ASSERT_FALSE(out.ok()) << "accepted";
  EXPECT_EQ(out.status().code(), code) << out.status();
  for (const std::string& f : fragments) {
    EXPECT_THAT(std::string(out.status().message()), HasSubstr(f));
  }
}

void ExpectInvalid(const v1::DetectPartsRequest& r, const std::vector<std::string>& fragments,
                   const ConvertLimits& limits = {}) {
  ExpectCode(r, absl::StatusCode::kInvalidArgument, fragments, limits);
}

TEST(DetectRequestFromProto, ConvertsAValidRequest) {
  v1::DetectPartsRequest r = Valid();
  r.mutable_frame()->mutable_depth()->set_data(Floats([] {
    std::vector<float> v(kW * kH, 0.5f);
    v[3] = std::numeric_limits<float>::quiet_NaN();
    v[4] = 0.0f;
    v[5] = -1.0f;
    v[6] = 0.75f;
    return v;
  }()));
  r.mutable_x_base_camera()->mutable_translation()->set_z(1.25);
  const absl::StatusOr<DetectRequest> out = DetectRequestFromProto(r, {});
  ASSERT_TRUE(out.ok()) << out.status();
  EXPECT_EQ(out->image.width, kW);
  EXPECT_EQ(out->image.height, kH);
  ASSERT_EQ(out->image.depth.size(), size_t{kW * kH});
  EXPECT_FLOAT_EQ(out->image.depth[0], 0.5f);
  EXPECT_TRUE(std::isnan(out->image.depth[3]));
  EXPECT_TRUE(std::isnan(out->image.depth[4]));  // 0 is a hole
  EXPECT_TRUE(std::isnan(out->image.depth[5]));  // so is a negative depth
  EXPECT_FLOAT_EQ(out->image.depth[6], 0.75f);
  EXPECT_EQ(out->image.rgb.size(), size_t{3 * kW * kH});
  EXPECT_EQ(out->intrinsics.fx, 60);
  EXPECT_EQ(out->intrinsics.fy, 61);
  EXPECT_EQ(out->intrinsics.cx, 31.5);
  EXPECT_TRUE(out->intrinsics.distortion.empty());
  EXPECT_FLOAT_EQ(out->depth_min, 0.2f);
  EXPECT_FLOAT_EQ(out->depth_max, 2.0f);
  EXPECT_NEAR(out->X_BC.translation().z(), 1.25, 1e-15);
  EXPECT_EQ(out->part_types, std::vector<std::string>{"bracket"});
  EXPECT_FALSE(out->bin.has_value());
  EXPECT_FALSE(out->X_B_box.has_value());
  EXPECT_TRUE(out->want_scene_cloud);
  EXPECT_FALSE(out->estimator.has_value());
}

TEST(DetectRequestFromProto, ReadsU16DepthWithItsScaleAndPaddedRows) {
  v1::DetectPartsRequest r = Valid();
  cpb::Image* d = r.mutable_frame()->mutable_depth();
  d->set_encoding(cpb::IMAGE_ENCODING_DEPTH_U16_MM);
  d->set_depth_scale(0.001);
  const int step = 2 * kW + 6;  // 6 padding bytes per row
  d->set_row_step(step);
  std::string data(static_cast<size_t>(step) * kH, '\xff');
  for (int v = 0; v < kH; ++v) {
    for (int u = 0; u < kW; ++u) {
      const uint16_t mm = (u == 1 && v == 2) ? 0 : static_cast<uint16_t>(400 + u);
      std::memcpy(&data[v * step + 2 * u], &mm, 2);
    }
  }
  d->set_data(data);
  // Colour with padded rows too.
  cpb::Image* c = r.mutable_frame()->mutable_color();
  c->set_row_step(3 * kW + 2);
  std::string rgb(static_cast<size_t>(3 * kW + 2) * kH, '\0');
  rgb[(3 * kW + 2) * 5 + 3 * 7 + 1] = 'g';
  c->set_data(rgb);
  const absl::StatusOr<DetectRequest> out = DetectRequestFromProto(r, {});
  ASSERT_TRUE(out.ok()) << out.status();
  EXPECT_FLOAT_EQ(out->image.depth[2 * kW + 10], 0.410f);
  EXPECT_TRUE(std::isnan(out->image.depth[2 * kW + 1]));  // 0 = hole
  EXPECT_EQ(out->image.rgb[3 * (5 * kW + 7) + 1], 'g');
}

TEST(DetectRequestFromProto, NormalizesNearUnitQuaternionsAndReadsTheRegionAndOptions) {
  v1::DetectPartsRequest r = Valid();
  r.mutable_x_base_camera()->mutable_rotation()->set_w(1.0005);
  v1::BinRegion* bin = r.mutable_roi()->mutable_bin();
  Identity(bin->mutable_x_base_bin());
  bin->mutable_x_base_bin()->mutable_translation()->set_x(0.6);
  bin->mutable_inner_size()->set_x(0.4);
  bin->mutable_inner_size()->set_y(0.3);
  bin->mutable_inner_size()->set_z(0.15);
  bin->set_refine(true);
  r.mutable_options()->set_max_instances(7);
  r.mutable_options()->set_min_score(0.6);
  r.mutable_options()->set_scene_voxel_size(0.005);
  r.mutable_options()->set_estimator(v1::POSE_ESTIMATOR_FPFH_RANSAC);
  r.mutable_options()->set_omit_scene_cloud(true);
  r.mutable_options()->set_include_rejected(true);
  const absl::StatusOr<DetectRequest> out = DetectRequestFromProto(r, {});
  ASSERT_TRUE(out.ok()) << out.status();
  EXPECT_NEAR(Eigen::Quaterniond(out->X_BC.rotation()).norm(), 1.0, 1e-12);
  ASSERT_TRUE(out->bin.has_value());
  EXPECT_NEAR(out->bin->X_B_bin.translation().x(), 0.6, 1e-15);
  EXPECT_EQ(out->bin->inner_size, Eigen::Vector3d(0.4, 0.3, 0.15));
  EXPECT_TRUE(out->refine_bin);
  EXPECT_EQ(out->max_instances, 7);
  EXPECT_EQ(out->min_score, 0.6);
  EXPECT_FLOAT_EQ(out->scene_voxel, 0.005f);
  EXPECT_EQ(out->estimator, EstimatorKind::kFpfhRansac);
  EXPECT_FALSE(out->want_scene_cloud);
  EXPECT_TRUE(out->include_rejected);
}

// --- Frame ----------------------------------------------------------------------------------

TEST(DetectRequestErrors, FrameUnsetOrWithoutDepth) {
  v1::DetectPartsRequest r = Valid();
  r.clear_frame();
  ExpectInvalid(r, {"frame is unset"});
  r = Valid();
  r.mutable_frame()->mutable_depth()->set_width(0);
  ExpectInvalid(r, {"frame.depth", "0 x 48"});
}

TEST(DetectRequestErrors, ColourAndDepthSizesDiffer) {
  v1::DetectPartsRequest r = Valid();
  r.mutable_frame()->mutable_color()->set_width(32);
  ExpectInvalid(r, {"frame.color.width = 32", "frame.depth.width = 64"});
  r = Valid();
  r.mutable_frame()->mutable_color()->set_height(47);
  ExpectInvalid(r, {"frame.color.height = 47", "frame.depth.height = 48"});
}

TEST(DetectRequestErrors, IntrinsicsSizeDiffersFromTheImage) {
  v1::DetectPartsRequest r = Valid();
  r.mutable_frame()->mutable_intrinsics()->set_width(640);
  ExpectInvalid(r, {"frame.intrinsics.width = 640", "frame.depth.width = 64"});
  r = Valid();
  *r.mutable_intrinsics() = r.frame().intrinsics();
  r.mutable_intrinsics()->set_height(480);
  ExpectInvalid(r, {"intrinsics.height = 480"});
}

TEST(DetectRequestErrors, EmptyAllNanAndAllZeroDepth) {
  v1::DetectPartsRequest r = Valid();
  r.mutable_frame()->mutable_depth()->clear_data();
  ExpectInvalid(r, {"frame.depth.data is empty"});
  r = Valid();
  r.mutable_frame()->mutable_depth()->set_data(
      Floats(std::vector<float>(kW * kH, std::numeric_limits<float>::quiet_NaN())));
  ExpectInvalid(r, {"frame.depth.data", "no valid depth"});
  r = Valid();
  r.mutable_frame()->mutable_depth()->set_data(Floats(std::vector<float>(kW * kH, 0.0f)));
  ExpectInvalid(r, {"frame.depth.data", "no valid depth"});
  r = Valid();
  cpb::Image* d = r.mutable_frame()->mutable_depth();
  d->set_encoding(cpb::IMAGE_ENCODING_DEPTH_U16_MM);
  d->set_depth_scale(0.001);
  d->set_data(std::string(2 * kW * kH, '\0'));
  ExpectInvalid(r, {"frame.depth.data", "no valid depth"});
}

TEST(DetectRequestErrors, DataSizeIsNotHeightTimesRowStep) {
  v1::DetectPartsRequest r = Valid();
  r.mutable_frame()->mutable_depth()->mutable_data()->pop_back();
  ExpectInvalid(r, {"frame.depth.data has 12287 bytes", "12288"});
  r = Valid();
  r.mutable_frame()->mutable_depth()->set_row_step(4 * kW + 4);
  ExpectInvalid(r, {"frame.depth.data", "row_step 260"});
  r = Valid();
  r.mutable_frame()->mutable_depth()->set_row_step(4 * kW - 4);
  ExpectInvalid(r, {"frame.depth.row_step = 252"});
  r = Valid();
  r.mutable_frame()->mutable_color()->mutable_data()->append("x");
  ExpectInvalid(r, {"frame.color.data has 9217 bytes"});
}

TEST(DetectRequestErrors, NonDepthEncodingInDepth) {
  for (const cpb::ImageEncoding e :
       {cpb::IMAGE_ENCODING_RGB8, cpb::IMAGE_ENCODING_MONO8, cpb::IMAGE_ENCODING_UNSPECIFIED}) {
    v1::DetectPartsRequest r = Valid();
    r.mutable_frame()->mutable_depth()->set_encoding(e);
    ExpectInvalid(r,
                  {"frame.depth.encoding = " + cpb::ImageEncoding_Name(e), "not a depth encoding"});
  }
  v1::DetectPartsRequest r = Valid();
  r.mutable_frame()->mutable_depth()->set_encoding(static_cast<cpb::ImageEncoding>(17));
  ExpectInvalid(r, {"frame.depth.encoding = 17"});
}

TEST(DetectRequestErrors, DepthScaleRules) {
  v1::DetectPartsRequest r = Valid();
  r.mutable_frame()->mutable_depth()->set_depth_scale(0.001);
  ExpectInvalid(r, {"frame.depth.depth_scale = 0.001", "must be 0"});
  for (const double scale : {0.0, -0.001, kNaN}) {
    r = Valid();
    cpb::Image* d = r.mutable_frame()->mutable_depth();
    d->set_encoding(cpb::IMAGE_ENCODING_DEPTH_U16_MM);
    d->set_depth_scale(scale);
    d->set_data(std::string(2 * kW * kH, '\x01'));
    ExpectInvalid(r, {"frame.depth.depth_scale", "> 0"});
  }
  r = Valid();
  r.mutable_frame()->mutable_color()->set_depth_scale(0.001);
  ExpectInvalid(r, {"frame.color.depth_scale = 0.001"});
}

TEST(DetectRequestErrors, ColourEncodingAndEmptyColour) {
  v1::DetectPartsRequest r = Valid();
  r.mutable_frame()->mutable_color()->set_encoding(cpb::IMAGE_ENCODING_MONO8);
  ExpectInvalid(r, {"frame.color.encoding = IMAGE_ENCODING_MONO8"});
  r = Valid();
  r.mutable_frame()->mutable_color()->set_width(0);
  ExpectInvalid(r, {"frame.color.width = 0", "frame.color.data has 9216 bytes"});
  r = Valid();
  r.mutable_frame()->clear_color();  // depth only: fine
  const absl::StatusOr<DetectRequest> out = DetectRequestFromProto(r, {});
  ASSERT_TRUE(out.ok()) << out.status();
  EXPECT_TRUE(out->image.rgb.empty());
}

TEST(DetectRequestErrors, FrameAboveTheSizeLimit) {
  ConvertLimits limits;
  limits.max_frame_pixels = 3000;
  ExpectInvalid(Valid(),
                {"frame.depth is 64 x 48 = 3072 pixels", "limit of 3000", "max_frame_pixels"},
                limits);
  // The default limit, 4096 x 3072: one column more is refused before the data is read.
  v1::DetectPartsRequest r = Valid();
  r.mutable_frame()->mutable_depth()->set_width(4097);
  r.mutable_frame()->mutable_depth()->set_height(3072);
  ExpectInvalid(r, {"frame.depth is 4097 x 3072", "limit of 12582912"});
}

TEST(DetectRequestErrors, DepthRange) {
  v1::DetectPartsRequest r = Valid();
  r.mutable_frame()->set_depth_min(2.5);
  ExpectInvalid(r, {"frame.depth_max = 2", "frame.depth_min = 2.5"});
  r = Valid();
  r.mutable_frame()->set_depth_max(kNaN);
  ExpectInvalid(r, {"frame.depth_max = nan"});
}

// --- Intrinsics -----------------------------------------------------------------------------

TEST(DetectRequestErrors, NanOrNonPositiveFocalLengthsAndNanPrincipalPoint) {
  struct Case {
    const char* field;
    double value;
  };
  for (const Case c :
       {Case{"fx", kNaN}, Case{"fx", 0.0}, Case{"fx", -5.0}, Case{"fy", kNaN}, Case{"fy", 0.0},
        Case{"cx", kNaN}, Case{"cy", kNaN}, Case{"cy", std::numeric_limits<double>::infinity()}}) {
    v1::DetectPartsRequest r = Valid();
    cpb::CameraIntrinsics* k = r.mutable_frame()->mutable_intrinsics();
    const std::string f = c.field;
    if (f == "fx") k->set_fx(c.value);
    if (f == "fy") k->set_fy(c.value);
    if (f == "cx") k->set_cx(c.value);
    if (f == "cy") k->set_cy(c.value);
    ExpectInvalid(r, {"frame.intrinsics." + f + " = "});
  }
  v1::DetectPartsRequest r = Valid();
  *r.mutable_intrinsics() = r.frame().intrinsics();
  r.mutable_intrinsics()->set_fx(kNaN);
  ExpectInvalid(r, {"intrinsics.fx = nan"});
}

TEST(DetectRequestErrors, DistortionCoefficientCountAndModel) {
  v1::DetectPartsRequest r = Valid();
  cpb::CameraIntrinsics* k = r.mutable_frame()->mutable_intrinsics();
  k->set_distortion_model(cpb::DISTORTION_MODEL_BROWN_CONRADY);
  for (int i = 0; i < 4; ++i) k->add_distortion_coeffs(0.01);
  ExpectInvalid(r, {"frame.intrinsics.distortion_coeffs has 4", "takes 5"});
  k->add_distortion_coeffs(0.0);
  ASSERT_TRUE(DetectRequestFromProto(r, {}).ok());  // Brown-Conrady with 5 is supported
  k->set_distortion_coeffs(2, kNaN);
  ExpectInvalid(r, {"frame.intrinsics.distortion_coeffs[2] = nan"});

  r = Valid();
  r.mutable_frame()->mutable_intrinsics()->add_distortion_coeffs(0.1);
  ExpectInvalid(r, {"frame.intrinsics.distortion_coeffs has 1", "DISTORTION_MODEL_NONE takes 0"});

  r = Valid();
  r.mutable_frame()->mutable_intrinsics()->set_distortion_model(cpb::DISTORTION_MODEL_UNSPECIFIED);
  ExpectInvalid(r, {"frame.intrinsics.distortion_model is unset"});
  r.mutable_frame()->mutable_intrinsics()->set_distortion_model(
      static_cast<cpb::DistortionModel>(9));
  ExpectInvalid(r, {"frame.intrinsics.distortion_model = 9"});

  for (auto [model, count] : {std::pair{cpb::DISTORTION_MODEL_RATIONAL_POLYNOMIAL, 8},
                              std::pair{cpb::DISTORTION_MODEL_KANNALA_BRANDT, 4}}) {
    r = Valid();
    k = r.mutable_frame()->mutable_intrinsics();
    k->set_distortion_model(model);
    ExpectInvalid(r, {"frame.intrinsics.distortion_coeffs has 0"});
    for (int i = 0; i < count; ++i) k->add_distortion_coeffs(0.0);
    ExpectInvalid(r, {"frame.intrinsics.distortion_model = " + cpb::DistortionModel_Name(model),
                      "not supported"});
  }
}

// --- Poses, part types, region, options -----------------------------------------------------

TEST(DetectRequestErrors, UnsetOrInvalidCameraPose) {
  v1::DetectPartsRequest r = Valid();
  r.clear_x_base_camera();
  ExpectInvalid(r, {"x_base_camera is unset"});
  r = Valid();
  r.mutable_x_base_camera()->mutable_rotation()->set_w(0);
  ExpectInvalid(r, {"x_base_camera.rotation", "norm 0 (unset)"});
  r = Valid();
  r.mutable_x_base_camera()->mutable_rotation()->set_w(1.01);
  ExpectInvalid(r, {"x_base_camera.rotation", "norm 1.01"});
  r = Valid();
  r.mutable_x_base_camera()->mutable_rotation()->set_x(kNaN);
  ExpectInvalid(r, {"x_base_camera.rotation.x = nan"});
  r = Valid();
  r.mutable_x_base_camera()->mutable_translation()->set_y(kNaN);
  ExpectInvalid(r, {"x_base_camera.translation.y = nan"});
}

TEST(DetectRequestErrors, PartTypes) {
  v1::DetectPartsRequest r = Valid();
  r.clear_part_types();
  ExpectInvalid(r, {"part_types is empty"});
  r = Valid();
  r.add_part_types("Flange!");
  ExpectInvalid(r, {"part_types[1] = 'Flange!'", "[a-z0-9_]{1,64}"});
  r = Valid();
  r.add_part_types(std::string(65, 'a'));
  ExpectInvalid(r, {"part_types[1]"});
  r = Valid();
  r.add_part_types("bracket");
  ExpectInvalid(r, {"part_types[1] = 'bracket' is listed twice"});
}

TEST(DetectRequestErrors, BadRegionOfInterest) {
  v1::DetectPartsRequest r = Valid();
  v1::BinRegion* bin = r.mutable_roi()->mutable_bin();
  bin->mutable_inner_size()->set_x(0.4);
  bin->mutable_inner_size()->set_y(0.3);
  bin->mutable_inner_size()->set_z(0.1);
  ExpectInvalid(r, {"roi.bin.x_base_bin is unset"});
  Identity(bin->mutable_x_base_bin());
  bin->mutable_inner_size()->set_y(0);
  ExpectInvalid(r, {"roi.bin.inner_size.y = 0", "> 0"});
  bin->mutable_inner_size()->set_y(0.3);
  bin->mutable_x_base_bin()->mutable_rotation()->set_w(2);
  ExpectInvalid(r, {"roi.bin.x_base_bin.rotation"});

  r = Valid();
  cpb::OrientedBox* box = r.mutable_roi()->mutable_box();
  box->mutable_size()->set_x(0.1);
  box->mutable_size()->set_y(0.1);
  box->mutable_size()->set_z(-0.1);
  Identity(box->mutable_pose());
  ExpectInvalid(r, {"roi.box.size.z = -0.1"});
  box->mutable_size()->set_z(0.1);
  box->mutable_pose()->mutable_translation()->set_x(kNaN);
  ExpectInvalid(r, {"roi.box.pose.translation.x = nan"});
  box->clear_pose();
  ExpectInvalid(r, {"roi.box.pose is unset"});
}

TEST(DetectRequestErrors, OptionsOutOfRange) {
  for (const double s : {1.5, -0.1, kNaN}) {
    v1::DetectPartsRequest r = Valid();
    r.mutable_options()->set_min_score(s);
    ExpectInvalid(r, {"options.min_score", "[0, 1]"});
  }
  for (const double v : {-0.001, 0.5, kNaN}) {
    v1::DetectPartsRequest r = Valid();
    r.mutable_options()->set_scene_voxel_size(v);
    ExpectInvalid(r, {"options.scene_voxel_size"});
  }
  v1::DetectPartsRequest r = Valid();
  r.mutable_options()->set_max_instances(5000);
  ExpectInvalid(r, {"options.max_instances = 5000", "at most 1000"});
  r = Valid();
  r.mutable_options()->set_estimator(static_cast<v1::PoseEstimator>(7));
  ExpectInvalid(r, {"options.estimator = 7"});
}

}  // namespace
}  // namespace cell::perception
