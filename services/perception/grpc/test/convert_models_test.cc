// Request conversions of LocateFixture/LocateStation inputs and LoadPartModel: bad input is
// INVALID_ARGUMENT (NOT_FOUND for a missing mesh file) naming the field path and the value.
#include <cmath>
#include <cstdlib>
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

std::string Root() {
  const char* dir = std::getenv("CELL_SOURCE_DIR");
  return dir != nullptr ? dir : ".";
}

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

// --- Localization ---------------------------------------------------------------------------

TEST(LocalizationRequestFromProto, ValidatesTheInputsUnderInput) {
  const v1::DetectPartsRequest d = Valid();
  v1::LocalizationInput in;
  *in.mutable_frame() = d.frame();
  *in.mutable_x_base_camera() = d.x_base_camera();
  Identity(in.mutable_x_world_base_prior());
  in.mutable_x_world_base_prior()->mutable_translation()->set_y(2.0);
  in.set_method(v1::LOCALIZATION_METHOD_FIDUCIALS);
  absl::StatusOr<LocalizationRequest> out = LocalizationRequestFromProto(in, "input", {});
  ASSERT_TRUE(out.ok()) << out.status();
  EXPECT_EQ(out->method, LocalizationMethod::kFiducials);
  EXPECT_NEAR(out->X_W_base_prior.translation().y(), 2.0, 1e-15);
  EXPECT_EQ(out->image.width, kW);

  auto expect = [](const v1::LocalizationInput& i, const std::string& fragment) {
    const absl::StatusOr<LocalizationRequest> o = LocalizationRequestFromProto(i, "input", {});
    ASSERT_FALSE(o.ok());
    EXPECT_EQ(o.status().code(), absl::StatusCode::kInvalidArgument);
    EXPECT_THAT(std::string(o.status().message()), HasSubstr(fragment));
  };
  v1::LocalizationInput bad = in;
  bad.clear_x_world_base_prior();
  expect(bad, "input.x_world_base_prior is unset");
  bad = in;
  bad.clear_x_base_camera();
  expect(bad, "input.x_base_camera is unset");
  bad = in;
  bad.set_method(static_cast<v1::LocalizationMethod>(9));
  expect(bad, "input.method = 9");
  bad = in;
  bad.mutable_frame()->mutable_depth()->set_encoding(cpb::IMAGE_ENCODING_RGB8);
  expect(bad, "input.frame.depth.encoding");
  bad = in;
  bad.mutable_frame()->mutable_intrinsics()->set_fx(kNaN);
  expect(bad, "input.frame.intrinsics.fx = nan");
  bad = in;
  bad.clear_frame();
  expect(bad, "input.frame is unset");
}

// --- LoadPartModel --------------------------------------------------------------------------

v1::LoadPartModelRequest ValidLoad() {
  v1::LoadPartModelRequest r;
  r.set_part_type("bracket");
  r.set_mesh_path(Root() + "/sim/assets/parts/bracket/mesh.ply");
  return r;
}

void ExpectLoadCode(const v1::LoadPartModelRequest& r, absl::StatusCode code,
                    const std::string& fragment) {
  const absl::StatusOr<PartModelSpec> out = PartModelSpecFromProto(r, EstimatorKind::kPpf);
  ASSERT_FALSE(out.ok()) << "accepted";
  EXPECT_EQ(out.status().code(), code) << out.status();
  EXPECT_THAT(std::string(out.status().message()), HasSubstr(fragment));
}

TEST(PartModelSpecFromProto, ConvertsPathAndContent) {
  v1::LoadPartModelRequest r = ValidLoad();
  absl::StatusOr<PartModelSpec> spec = PartModelSpecFromProto(r, EstimatorKind::kFpfhRansac);
  ASSERT_TRUE(spec.ok()) << spec.status();
  EXPECT_EQ(spec->part_type, "bracket");
  EXPECT_EQ(spec->format, MeshFormat::kFromPath);
  EXPECT_EQ(spec->scale, 1.0);                             // 0 means 1
  EXPECT_EQ(spec->estimator, EstimatorKind::kFpfhRansac);  // UNSPECIFIED: the configured one
  EXPECT_FALSE(spec->rebuild);

  r.set_mesh_data("solid x\nendsolid x\n");
  r.set_format(v1::MESH_FORMAT_STL);
  r.set_scale(0.001);
  r.set_estimator(v1::POSE_ESTIMATOR_PPF);
  r.set_rebuild(true);
  spec = PartModelSpecFromProto(r, EstimatorKind::kFpfhRansac);
  ASSERT_TRUE(spec.ok()) << spec.status();
  EXPECT_EQ(spec->format, MeshFormat::kStl);
  EXPECT_TRUE(spec->mesh_path.empty());
  EXPECT_EQ(spec->scale, 0.001);
  EXPECT_EQ(spec->estimator, EstimatorKind::kPpf);
  EXPECT_TRUE(spec->rebuild);
}

TEST(PartModelSpecFromProto, RefusesWhatTheProtoLists) {
  const absl::StatusCode kInvalid = absl::StatusCode::kInvalidArgument;
  v1::LoadPartModelRequest r = ValidLoad();
  r.set_part_type("");
  ExpectLoadCode(r, kInvalid, "part_type = ''");
  r.set_part_type("Bracket A");
  ExpectLoadCode(r, kInvalid, "part_type = 'Bracket A'");

  r = ValidLoad();
  r.clear_mesh_path();
  ExpectLoadCode(r, kInvalid, "mesh is unset");
  r.set_mesh_path(Root() + "/sim/assets/parts/bracket/no_such.stl");
  ExpectLoadCode(r, absl::StatusCode::kNotFound, "mesh_path = '");
  r.set_mesh_path(Root() + "/sim/assets/parts/bracket/part.yaml");
  ExpectLoadCode(r, kInvalid, "extension '.yaml'");

  r = ValidLoad();
  r.set_mesh_data("");
  r.set_format(v1::MESH_FORMAT_PLY);
  ExpectLoadCode(r, kInvalid, "mesh_data is empty");
  r.set_mesh_data("ply\n");
  r.set_format(v1::MESH_FORMAT_UNSPECIFIED);
  ExpectLoadCode(r, kInvalid, "format is unset");
  r.set_format(static_cast<v1::MeshFormat>(11));
  ExpectLoadCode(r, kInvalid, "format = 11");

  for (const double scale : {-0.001, kNaN}) {
    r = ValidLoad();
    r.set_scale(scale);
    ExpectLoadCode(r, kInvalid, "scale = ");
  }
  r = ValidLoad();
  r.set_estimator(static_cast<v1::PoseEstimator>(5));
  ExpectLoadCode(r, kInvalid, "estimator = 5");
}

}  // namespace
}  // namespace cell::perception
