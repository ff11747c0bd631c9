// Appearance tests of the renderer: light colour, Lambert shading, shadows, stains, PNG output.
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <random>

#include <unistd.h>

#include "gtest/gtest.h"
#include "opencv2/core.hpp"
#include "opencv2/imgcodecs.hpp"
#include "sim/core/render/perlin.h"
#include "sim/core/render/renderer.h"
#include "sim/core/render/test/render_test_util.h"

namespace cell::sim {
namespace {

using testing::At;
using testing::BoxMesh;
using testing::Centre;
using testing::ForEachPixel;
using testing::HeadLight;
using testing::MakeRenderer;
using testing::Matte;
using testing::MeanLinearGrey;
using testing::Noiseless;
using testing::TestCamera;

const Eigen::Isometry3d kCameraAtOrigin = Eigen::Isometry3d::Identity();

TEST(KelvinToRgbTest, WarmLightIsRedderThanDaylight) {
  const Eigen::Vector3d warm = KelvinToRgb(3500.0), day = KelvinToRgb(6500.0);
  EXPECT_GT(warm.x() / warm.z(), 1.5 * day.x() / day.z());
  EXPECT_DOUBLE_EQ(warm.maxCoeff(), 1.0);
  EXPECT_DOUBLE_EQ(day.maxCoeff(), 1.0);
  EXPECT_DOUBLE_EQ(warm.x(), 1.0);  // warm light peaks in red
  // A 6500 K black body is close to the sRGB white point.
  EXPECT_GT(day.minCoeff(), 0.85) << day.transpose();
  const Eigen::Vector3d cold = KelvinToRgb(15000.0);
  EXPECT_DOUBLE_EQ(cold.z(), 1.0);  // blue sky light peaks in blue
  EXPECT_LT(cold.x(), 0.8);
  // Out-of-range inputs are clamped, never NaN.
  EXPECT_EQ(KelvinToRgb(100.0), KelvinToRgb(1000.0));
  EXPECT_TRUE(KelvinToRgb(std::nan("")).allFinite());
}

TEST(ShadingTest, LambertFollowsTheCosineAndLightsAdd) {
  const CameraModel cam = TestCamera();
  SensorModel sensor = Noiseless();
  sensor.ambient = 0.0;
  // A light straight behind the camera, far away, so it shines along the optical axis.
  Light light;
  light.p_W = Eigen::Vector3d(0.0, 0.0, -20.0);
  light.kelvin = 6500.0;
  light.intensity = 35.0;  // irradiance 35 · (2 m / 21 m)² = 0.32 at the plate
  auto grey = [&](double tilt_deg, const std::vector<Light>& lights) {
    auto r = MakeRenderer();
    const int id = *r->AddObject(BoxMesh({0.6, 0.6, 0.01}), Matte(0.5, 0.0));
    r->SetPose(
        id, At({0.0, 0.0, 1.0}, Eigen::AngleAxisd(tilt_deg * M_PI / 180.0, Eigen::Vector3d::UnitY())
                                    .toRotationMatrix()));
    std::mt19937_64 rng(1);
    return MeanLinearGrey(r->Render(cam, kCameraAtOrigin, lights, sensor, rng), Centre(4));
  };
  const double facing = grey(0.0, {light});
  EXPECT_NEAR(facing, 0.5 * 35.0 * std::pow(2.0 / 21.0, 2) * KelvinToRgb(6500.0).y(), 0.005);
  EXPECT_NEAR(grey(60.0, {light}) / facing, 0.5, 0.02);
  EXPECT_NEAR(grey(0.0, {light, light}) / facing, 2.0, 0.04);
  EXPECT_EQ(grey(0.0, {}), 0.0);
}

TEST(ShadingTest, AnOccluderCastsAShadow) {
  const CameraModel cam = TestCamera();
  const SensorModel sensor = Noiseless();
  auto r = MakeRenderer();
  const int wall = *r->AddObject(BoxMesh({1.6, 1.2, 0.1}), Matte(0.6));
  r->SetPose(wall, At({0.0, 0.0, 1.25}));  // face at 1.2 m
  const int blocker = *r->AddObject(BoxMesh({0.1, 0.1, 0.02}), Matte(0.6));
  // Between a light at (0.6, 0, 0) and the wall point (0, 0, 1.2), off the camera's view of it.
  r->SetPose(blocker, At({0.3, 0.0, 0.6}));
  Light light;
  light.p_W = Eigen::Vector3d(0.6, 0.0, 0.0);
  light.intensity = 0.5;
  std::mt19937_64 rng(1);
  const RgbdImage im = r->Render(cam, kCameraAtOrigin, {light}, sensor, rng);
  ASSERT_EQ(im.object_id[240 * 640 + 320], wall);
  const double shadowed = MeanLinearGrey(im, Centre(3));
  const double lit = MeanLinearGrey(im, {320 - 3, 100 - 3, 320 + 3, 100 + 3});
  // In shadow only the ambient light remains.
  EXPECT_LT(shadowed, 0.3 * lit);
  EXPECT_NEAR(shadowed, 0.6 * sensor.ambient * KelvinToRgb(light.kelvin).y(), 0.005);

  // The same light without shadows lights the wall behind the blocker.
  light.cast_shadows = false;
  const RgbdImage unshadowed = r->Render(cam, kCameraAtOrigin, {light}, sensor, rng);
  EXPECT_GT(MeanLinearGrey(unshadowed, Centre(3)), 0.9 * lit);
}

TEST(StainTest, StainsDarkenTheObjectWhereTheNoiseSays) {
  const CameraModel cam = TestCamera();
  const SensorModel sensor = Noiseless();
  Surface s = Matte(0.6, 0.0);
  s.stain_coverage = 0.4;
  s.stain_scale = 0.03;
  s.stain_seed = 77;
  s.stain_darkness = 0.8;
  s.stain_specular = 0.0;
  auto r = MakeRenderer();
  const int id = *r->AddObject(BoxMesh({1.0, 0.8, 0.1}), s);
  const Eigen::Isometry3d X_C_O =
      At({0.02, -0.01, 0.85}, Eigen::AngleAxisd(0.3, Eigen::Vector3d::UnitZ()).toRotationMatrix());
  r->SetPose(id, X_C_O);
  std::mt19937_64 rng(1);
  const RgbdImage im = r->Render(cam, kCameraAtOrigin, HeadLight(0.1), sensor, rng);

  // Recompute the stain field at each pixel's surface point in the object's frame.
  const internal::StainNoise noise(s.stain_seed);
  const float threshold = internal::StainThreshold(s.stain_coverage);
  int stained = 0, n = 0, agree = 0, clear = 0;
  ForEachPixel(Centre(200), [&](int u, int v, int i) {
    ASSERT_EQ(im.object_id[i], id);
    const Eigen::Vector3d ray = cam.Ray(u, v);
    const Eigen::Vector3d p_O = X_C_O.inverse() * (ray * (im.depth[i] / ray.z()));
    const float f = noise.Fbm((p_O / s.stain_scale).cast<float>());
    if (std::abs(f - threshold) < 0.02f) return;  // too close to the stain's edge to judge
    const bool dark = im.rgb[3 * i + 1] < 128;
    ++n;
    agree += dark == (f > threshold) ? 1 : 0;
    stained += dark ? 1 : 0;
    clear += dark ? 0 : 1;
  });
  EXPECT_GT(agree, 0.995 * n);
  EXPECT_NEAR(static_cast<double>(stained) / n, s.stain_coverage, 0.15);

  // No coverage: no stains.
  s.stain_coverage = 0.0;
  r->SetSurface(id, s);
  const RgbdImage plain = r->Render(cam, kCameraAtOrigin, HeadLight(0.1), sensor, rng);
  int dark = 0;
  ForEachPixel(Centre(200), [&](int, int, int i) { dark += plain.rgb[3 * i + 1] < 128 ? 1 : 0; });
  EXPECT_EQ(dark, 0);

  // Out-of-range fields are clamped: coverage 3 stains everything.
  s.stain_coverage = 3.0;
  r->SetSurface(id, s);
  const RgbdImage all = r->Render(cam, kCameraAtOrigin, HeadLight(0.1), sensor, rng);
  dark = 0;
  ForEachPixel(Centre(200), [&](int, int, int i) { dark += all.rgb[3 * i + 1] < 128 ? 1 : 0; });
  EXPECT_EQ(dark, 400 * 400);
}

TEST(StainTest, StainsMoveWithTheObject) {
  const CameraModel cam = TestCamera();
  Surface s = Matte(0.6, 0.0);
  s.stain_coverage = 0.5;
  s.stain_darkness = 0.8;
  s.stain_specular = 0.0;  // no oil sheen: the head light would make stains bright
  auto r = MakeRenderer();
  const int id = *r->AddObject(BoxMesh({0.6, 0.6, 0.1}), s);
  r->SetPose(id, At({0.0, 0.0, 1.05}));  // face at 1 m
  const RgbdImage a = r->RenderIdeal(cam, kCameraAtOrigin, HeadLight(0.15));
  r->SetPose(id, At({0.05, 0.0, 1.05}));  // 580 px · 0.05 m / 1 m = 29 px to the right
  const RgbdImage b = r->RenderIdeal(cam, kCameraAtOrigin, HeadLight(0.15));
  int same = 0, stained = 0, n = 0;
  ForEachPixel(Centre(100), [&](int, int, int i) {
    const bool dark_a = a.rgb[3 * i + 1] < 128, dark_b = b.rgb[3 * (i + 29) + 1] < 128;
    same += dark_a == dark_b ? 1 : 0;
    stained += dark_a ? 1 : 0;
    ++n;
  });
  EXPECT_GT(stained, 0.2 * n);
  EXPECT_LT(stained, 0.8 * n);
  EXPECT_GT(same, 0.98 * n);
}

TEST(PngTest, WritesColourAndFalseColourDepthWithBlackHoles) {
  auto r = MakeRenderer();
  const int id = *r->AddObject(BoxMesh({0.4, 0.4, 0.4}), Matte(0.5));
  r->SetPose(id, At({0.0, 0.0, 1.0}));
  const RgbdImage im = r->RenderIdeal(TestCamera(), kCameraAtOrigin, HeadLight());
  const std::filesystem::path dir =
      std::filesystem::temp_directory_path() / ("sim_render_test_" + std::to_string(getpid()));
  std::filesystem::create_directories(dir);
  ASSERT_TRUE(WriteColorPng(im, (dir / "rgb.png").string()).ok());
  ASSERT_TRUE(WriteDepthPng(im, (dir / "depth.png").string()).ok());
  const cv::Mat rgb = cv::imread((dir / "rgb.png").string(), cv::IMREAD_COLOR);
  const cv::Mat depth = cv::imread((dir / "depth.png").string(), cv::IMREAD_COLOR);
  ASSERT_EQ(rgb.rows, 480);
  ASSERT_EQ(rgb.cols, 640);
  ASSERT_EQ(depth.rows, 480);
  // OpenCV stores BGR.
  const int i = 240 * 640 + 320;
  EXPECT_EQ(rgb.at<cv::Vec3b>(240, 320)[2], im.rgb[3 * i]);
  EXPECT_EQ(rgb.at<cv::Vec3b>(240, 320)[0], im.rgb[3 * i + 2]);
  EXPECT_EQ(depth.at<cv::Vec3b>(0, 0), cv::Vec3b(0, 0, 0));  // no depth: black
  EXPECT_NE(depth.at<cv::Vec3b>(240, 320), cv::Vec3b(0, 0, 0));
  std::filesystem::remove_all(dir);

  absl::Status s = WriteColorPng(im, "/nonexistent-dir/x.png");
  EXPECT_FALSE(s.ok());
  EXPECT_NE(s.message().find("/nonexistent-dir/x.png"), std::string::npos) << s;
  RgbdImage broken = im;
  broken.depth.pop_back();
  s = WriteDepthPng(broken, "/tmp/never-written.png");
  EXPECT_EQ(s.code(), absl::StatusCode::kInvalidArgument);
  EXPECT_NE(s.message().find("depth"), std::string::npos) << s;
}

}  // namespace
}  // namespace cell::sim
