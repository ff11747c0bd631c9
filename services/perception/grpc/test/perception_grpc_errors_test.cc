// Every bad DetectParts input the proto comments list, through the service: the exact code and
// a fragment naming the field; none of them reaches the detector (its metrics stay unchanged).
#include <functional>

#include "services/perception/grpc/test/perception_service_fixture.h"

namespace cell::perception::test {
namespace {

struct BadCase {
  std::string name;
  std::function<void(ppb::DetectPartsRequest&)> mutate;
  std::vector<std::string> fragments;
  absl::StatusCode code = absl::StatusCode::kInvalidArgument;
};

std::vector<BadCase> Cases() {
  using R = ppb::DetectPartsRequest;
  const auto depth = [](R& r) { return r.mutable_frame()->mutable_depth(); };
  const auto intrinsics = [](R& r) { return r.mutable_frame()->mutable_intrinsics(); };
  const auto add_color = [](R& r, int w, int h) {
    cpb::Image* c = r.mutable_frame()->mutable_color();
    c->set_width(w);
    c->set_height(h);
    c->set_encoding(cpb::IMAGE_ENCODING_RGB8);
    c->set_data(std::string(3 * w * h, '\0'));
  };
  return {
      {"colour width differs from depth",
       [&](R& r) { add_color(r, 32, 48); },
       {"frame.color.width = 32", "frame.depth.width = 64"}},
      {"colour height differs from depth",
       [&](R& r) { add_color(r, 64, 24); },
       {"frame.color.height = 24"}},
      {"intrinsics size differs from the image",
       [&](R& r) { intrinsics(r)->set_width(640); },
       {"frame.intrinsics.width = 640"}},
      {"calibrated intrinsics size differs",
       [&](R& r) {
         *r.mutable_intrinsics() = r.frame().intrinsics();
         r.mutable_intrinsics()->set_height(480);
       },
       {"intrinsics.height = 480"}},
      {"empty depth", [&](R& r) { depth(r)->clear_data(); }, {"frame.depth.data is empty"}},
      {"all-NaN depth",
       [&](R& r) { depth(r)->set_data(Floats(std::vector<float>(64 * 48, std::nanf("")))); },
       {"frame.depth.data", "no valid depth"}},
      {"all-zero depth",
       [&](R& r) { depth(r)->set_data(Floats(std::vector<float>(64 * 48))); },
       {"frame.depth.data", "no valid depth"}},
      {"depth data size",
       [&](R& r) { depth(r)->mutable_data()->resize(100); },
       {"frame.depth.data has 100 bytes"}},
      {"non-depth encoding in depth",
       [&](R& r) { depth(r)->set_encoding(cpb::IMAGE_ENCODING_RGB8); },
       {"frame.depth.encoding = IMAGE_ENCODING_RGB8"}},
      {"u16 depth without depth_scale",
       [&](R& r) {
         depth(r)->set_encoding(cpb::IMAGE_ENCODING_DEPTH_U16_MM);
         depth(r)->set_data(std::string(2 * 64 * 48, '\x02'));
       },
       {"frame.depth.depth_scale = 0"}},
      {"NaN fx", [&](R& r) { intrinsics(r)->set_fx(kNaN); }, {"frame.intrinsics.fx = nan"}},
      {"zero fy", [&](R& r) { intrinsics(r)->set_fy(0); }, {"frame.intrinsics.fy = 0"}},
      {"NaN cx", [&](R& r) { intrinsics(r)->set_cx(kNaN); }, {"frame.intrinsics.cx = nan"}},
      {"distortion coefficient count",
       [&](R& r) {
         intrinsics(r)->set_distortion_model(cpb::DISTORTION_MODEL_BROWN_CONRADY);
         intrinsics(r)->add_distortion_coeffs(0.1);
       },
       {"frame.intrinsics.distortion_coeffs has 1"}},
      {"unsupported distortion model",
       [&](R& r) {
         intrinsics(r)->set_distortion_model(cpb::DISTORTION_MODEL_KANNALA_BRANDT);
         for (int i = 0; i < 4; ++i) intrinsics(r)->add_distortion_coeffs(0.0);
       },
       {"frame.intrinsics.distortion_model = DISTORTION_MODEL_KANNALA_BRANDT"}},
      {"unset x_base_camera", [&](R& r) { r.clear_x_base_camera(); }, {"x_base_camera is unset"}},
      {"non-unit x_base_camera",
       [&](R& r) { r.mutable_x_base_camera()->mutable_rotation()->set_w(0.5); },
       {"x_base_camera.rotation", "norm 0.5"}},
      {"NaN x_base_camera",
       [&](R& r) { r.mutable_x_base_camera()->mutable_rotation()->set_z(kNaN); },
       {"x_base_camera.rotation.z = nan"}},
      {"no part type", [&](R& r) { r.clear_part_types(); }, {"part_types is empty"}},
      {"malformed part type",
       [&](R& r) { r.set_part_types(0, "Bracket"); },
       {"part_types[0] = 'Bracket'"}},
      {"unknown part type",
       [&](R& r) { r.add_part_types("gear"); },
       {"part_types[1] = 'gear' is not a loaded part type"}},
      {"frame above the size limit",
       [&](R& r) {
         depth(r)->set_width(4097);
         depth(r)->set_height(3072);
       },
       {"frame.depth is 4097 x 3072", "max_frame_pixels"}},
      {"bin with a zero inner size",
       [&](R& r) {
         ppb::BinRegion* b = r.mutable_roi()->mutable_bin();
         Identity(b->mutable_x_base_bin());
         b->mutable_inner_size()->set_y(0.3);
         b->mutable_inner_size()->set_z(0.1);
       },
       {"roi.bin.inner_size.x = 0"}},
      {"bin without its pose",
       [&](R& r) {
         ppb::BinRegion* b = r.mutable_roi()->mutable_bin();
         b->mutable_inner_size()->set_x(0.4);
         b->mutable_inner_size()->set_y(0.3);
         b->mutable_inner_size()->set_z(0.1);
       },
       {"roi.bin.x_base_bin is unset"}},
      {"box with an invalid pose",
       [&](R& r) {
         cpb::OrientedBox* b = r.mutable_roi()->mutable_box();
         b->mutable_size()->set_x(0.1);
         b->mutable_size()->set_y(0.1);
         b->mutable_size()->set_z(0.1);
         b->mutable_pose()->mutable_rotation()->set_x(3);
       },
       {"roi.box.pose.rotation"}},
      {"min_score above 1",
       [&](R& r) { r.mutable_options()->set_min_score(1.2); },
       {"options.min_score = 1.2"}},
      {"negative scene voxel",
       [&](R& r) { r.mutable_options()->set_scene_voxel_size(-0.003); },
       {"options.scene_voxel_size = -0.003"}},
      {"too many instances",
       [&](R& r) { r.mutable_options()->set_max_instances(100000); },
       {"options.max_instances = 100000"}},
  };
}

TEST(DetectPartsErrors, EveryBadInputIsRefusedNamingItsField) {
  ASSERT_TRUE(common::SetupLogging("test", "warn", "text").ok());
  Served s;
  s.Start("errors");
  ASSERT_TRUE(s.error.empty()) << s.error;
  auto specs = internal::PreloadSpecs(*s.parts, {"bracket"}, EstimatorKind::kPpf);
  ASSERT_TRUE(specs.ok()) << specs.status();
  s.service->StartPreload(std::move(*specs));
  ASSERT_TRUE(s.service->WaitPreloaded().empty());

  for (const BadCase& c : Cases()) {
    SCOPED_TRACE(c.name);
    ppb::DetectPartsRequest r = FlatRequest();
    c.mutate(r);
    ExpectRefused(*s.stub, &ppb::Perception::Stub::DetectParts, r, c.code, c.fragments);
  }
  // None reached the detector.
  const std::string text = s.Scrape();
  EXPECT_EQ(Sample(text, "cell_perception_stage_seconds_count{stage=\"total\"}"), -1) << text;
  EXPECT_EQ(text.find("cell_perception_detections_total{"), std::string::npos);
}

}  // namespace
}  // namespace cell::perception::test
