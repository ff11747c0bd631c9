// The detection overlay: silhouettes of a box at known poses, outline and axis pixels, the
// image left alone elsewhere, the depth fallback, PNG round trip and the bad-input cases.
#include "services/perception/core/overlay.h"

#include <cmath>
#include <cstdio>
#include <fstream>
#include <numeric>

#include "gtest/gtest.h"
#include "opencv2/core.hpp"
#include "opencv2/imgcodecs.hpp"

namespace cell::perception {
namespace {

constexpr int kW = 320, kH = 240;

Intrinsics Camera() {
  Intrinsics K;
  K.width = kW;
  K.height = kH;
  K.fx = K.fy = 300.0;
  K.cx = 159.5;
  K.cy = 119.5;
  return K;
}

RgbdImage Image(bool colour) {
  RgbdImage im;
  im.width = kW;
  im.height = kH;
  im.depth.resize(kW * kH);
  for (int v = 0; v < kH; ++v) {
    for (int u = 0; u < kW; ++u) im.depth[v * kW + u] = 1.0f + 0.001f * static_cast<float>(u);
  }
  im.depth[0] = std::nanf("");  // a hole
  if (colour) {
    im.rgb.resize(3 * kW * kH);
    for (size_t i = 0; i < im.rgb.size(); i += 3) {
      im.rgb[i] = 40;
      im.rgb[i + 1] = 60;
      im.rgb[i + 2] = 80;
    }
  }
  return im;
}

PartModel BoxModel(const Eigen::Vector3d& size) {
  model::Shape box;
  box.type = model::ShapeType::kBox;
  box.size = size;
  PartModel m;
  m.part_type = "box";
  m.mesh = *model::Tessellate(box);
  m.diameter = size.norm();
  return m;
}

Eigen::Isometry3d Pose(const Eigen::Vector3d& p, double angle_y) {
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.linear() = Eigen::AngleAxisd(angle_y, Eigen::Vector3d::UnitY()).toRotationMatrix() *
               Eigen::AngleAxisd(0.3, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  X.translation() = p;
  return X;
}

const uint8_t* Px(const std::vector<uint8_t>& rgb, int u, int v) { return &rgb[3 * (v * kW + u)]; }

double SegmentDistance(const Eigen::Vector2d& p, const Eigen::Vector2d& a,
                       const Eigen::Vector2d& b) {
  const Eigen::Vector2d d = b - a;
  const double t =
      d.squaredNorm() > 0 ? std::clamp((p - a).dot(d) / d.squaredNorm(), 0.0, 1.0) : 0.0;
  return (a + t * d - p).norm();
}

TEST(OverlayTest, SilhouetteAreaOfABoxFacingTheCamera) {
  const PartModel box = BoxModel({0.1, 0.06, 0.02});
  Eigen::Isometry3d X_CP = Eigen::Isometry3d::Identity();
  X_CP.translation() = Eigen::Vector3d(0.01, -0.02, 0.8);
  const std::vector<uint8_t> mask = ProjectSilhouette(box.mesh, Camera(), X_CP);
  ASSERT_EQ(mask.size(), static_cast<size_t>(kW * kH));
  const double area = std::accumulate(mask.begin(), mask.end(), 0.0);
  // The near face (z = 0.79) bounds the silhouette: (0.1 · 300 / 0.79) x (0.06 · 300 / 0.79).
  const double expected = (0.1 * 300 / 0.79) * (0.06 * 300 / 0.79);
  EXPECT_NEAR(area, expected, 0.08 * expected);
  // Behind the camera: nothing.
  X_CP.translation().z() = -0.8;
  const std::vector<uint8_t> behind = ProjectSilhouette(box.mesh, Camera(), X_CP);
  EXPECT_EQ(std::accumulate(behind.begin(), behind.end(), 0), 0);
  EXPECT_FALSE(ProjectPoint(Camera(), Eigen::Vector3d(0, 0, -1)).has_value());
}

TEST(OverlayTest, OutlineAndAxesDrawnAndTheRestUnchanged) {
  const PartModel box = BoxModel({0.1, 0.06, 0.02});
  const Intrinsics K = Camera();
  Eigen::Isometry3d X_BC = Eigen::Isometry3d::Identity();
  X_BC.translation() = Eigen::Vector3d(0.05, 0.0, -0.2);  // B is not C
  const Eigen::Isometry3d X_CP = Pose({0.02, 0.01, 0.8}, 0.5);
  const Eigen::Isometry3d X_BP = X_BC * X_CP;
  const RgbdImage image = Image(true);
  auto drawn = DrawDetections(image, K, X_BC, {{&box, X_BP, "", 1, false}});
  ASSERT_TRUE(drawn.ok()) << drawn.status();
  const std::vector<uint8_t>& out = *drawn;
  ASSERT_EQ(out.size(), image.rgb.size());

  const std::vector<uint8_t> mask = ProjectSilhouette(box.mesh, K, X_CP);
  const std::array<uint8_t, 3> outline = PartColour(1, false);
  int boundary = 0, coloured = 0;
  for (int v = 1; v + 1 < kH; ++v) {
    for (int u = 1; u + 1 < kW; ++u) {
      const int i = v * kW + u;
      if (!mask[i] || (mask[i - 1] && mask[i + 1] && mask[i - kW] && mask[i + kW])) continue;
      ++boundary;
      const uint8_t* p = Px(out, u, v);
      coloured += p[0] == outline[0] && p[1] == outline[1] && p[2] == outline[2];
    }
  }
  ASSERT_GT(boundary, 100);
  EXPECT_GT(coloured, 0.85 * boundary) << coloured << " of " << boundary;

  // Axes: x end red, and nothing changed away from the silhouette and the axis segments.
  const Eigen::Vector2d o = *ProjectPoint(K, X_CP.translation());
  std::array<Eigen::Vector2d, 3> ends;
  for (int a = 0; a < 3; ++a) {
    ends[a] = *ProjectPoint(K, X_CP * (box.diameter / 3 * Eigen::Vector3d::Unit(a)));
  }
  const int ux = static_cast<int>(std::lround(ends[0].x())),
            vx = static_cast<int>(std::lround(ends[0].y()));
  const uint8_t* xend = Px(out, ux, vx);
  EXPECT_GT(xend[0], 200);
  EXPECT_LT(xend[1], 60);
  EXPECT_LT(xend[2], 60);
  int changed_far = 0, far = 0;
  for (int v = 0; v < kH; ++v) {
    for (int u = 0; u < kW; ++u) {
      bool near = false;
      for (int dv = -3; dv <= 3 && !near; ++dv) {
        for (int du = -3; du <= 3 && !near; ++du) {
          const int uu = u + du, vv = v + dv;
          near = uu >= 0 && vv >= 0 && uu < kW && vv < kH && mask[vv * kW + uu];
        }
      }
      for (int a = 0; a < 3 && !near; ++a) near = SegmentDistance({u, v}, o, ends[a]) < 3.0;
      if (near) continue;
      ++far;
      changed_far += std::memcmp(Px(out, u, v), Px(image.rgb, u, v), 3) != 0;
    }
  }
  EXPECT_GT(far, kW * kH / 2);
  EXPECT_EQ(changed_far, 0);

  // A label writes text; a rejected part is outlined grey.
  auto labelled = DrawDetections(image, K, X_BC, {{&box, X_BP, "#1 0.93", 1, false}});
  ASSERT_TRUE(labelled.ok());
  EXPECT_NE(*labelled, out);
  auto rejected = DrawDetections(image, K, X_BC, {{&box, X_BP, "", 0, true}});
  ASSERT_TRUE(rejected.ok());
  int grey = 0;
  for (size_t i = 0; i < mask.size(); ++i) {
    const uint8_t* p = &(*rejected)[3 * i];
    grey += p[0] == 150 && p[1] == 150 && p[2] == 150;
  }
  EXPECT_GT(grey, 50);
}

TEST(OverlayTest, GreyDepthWhenThereIsNoColour) {
  const PartModel box = BoxModel({0.1, 0.06, 0.02});
  const RgbdImage image = Image(false);
  auto drawn = DrawDetections(image, Camera(), Eigen::Isometry3d::Identity(),
                              {{&box, Pose({0, 0, 0.8}, 0.2), "#1", 1, false}});
  ASSERT_TRUE(drawn.ok()) << drawn.status();
  EXPECT_EQ(Px(*drawn, 0, 0)[0], 0);  // the hole
  // Near (left) bright, far (right) dark, grey (R = G = B).
  const uint8_t* left = Px(*drawn, 0, 5);
  const uint8_t* right = Px(*drawn, kW - 1, 5);
  EXPECT_EQ(left[0], 230);
  EXPECT_EQ(left[1], 230);
  EXPECT_EQ(right[0], 40);
  EXPECT_EQ(right[2], 40);
}

TEST(OverlayTest, WritePngRoundTrip) {
  std::vector<uint8_t> rgb(3 * kW * kH, 0);
  rgb[0] = 250;  // pixel (0, 0) red
  rgb[1] = 10;
  rgb[2] = 20;
  const std::string path = ::testing::TempDir() + "/overlay_test.png";
  ASSERT_TRUE(WritePng(rgb, kW, kH, path).ok());
  std::ifstream f(path, std::ios::binary);
  char magic[8] = {};
  f.read(magic, 8);
  EXPECT_EQ(std::string(magic + 1, 3), "PNG");
  const cv::Mat back = cv::imread(path, cv::IMREAD_COLOR);
  ASSERT_EQ(back.cols, kW);
  ASSERT_EQ(back.rows, kH);
  const cv::Vec3b bgr = back.at<cv::Vec3b>(0, 0);
  EXPECT_EQ(bgr[2], 250);
  EXPECT_EQ(bgr[1], 10);
  EXPECT_EQ(bgr[0], 20);
  std::remove(path.c_str());

  const absl::Status bad_dir = WritePng(rgb, kW, kH, "/nonexistent-dir/x.png");
  EXPECT_EQ(bad_dir.code(), absl::StatusCode::kInternal);
  EXPECT_NE(bad_dir.message().find("/nonexistent-dir/x.png"), std::string::npos);
  EXPECT_EQ(WritePng(rgb, kW, kH + 1, path).code(), absl::StatusCode::kInvalidArgument);
}

TEST(OverlayTest, BadInputIsInvalidArgumentNamingTheField) {
  const PartModel box = BoxModel({0.1, 0.06, 0.02});
  const Eigen::Isometry3d X = Pose({0, 0, 0.8}, 0.0);
  auto expect = [](const absl::StatusOr<std::vector<uint8_t>>& r, const std::string& field) {
    EXPECT_EQ(r.status().code(), absl::StatusCode::kInvalidArgument) << field;
    EXPECT_NE(r.status().message().find(field), std::string::npos) << r.status();
  };
  RgbdImage im = Image(true);
  im.depth.pop_back();
  expect(DrawDetections(im, Camera(), X, {}), "image.depth");
  im = Image(true);
  im.rgb.resize(10);
  expect(DrawDetections(im, Camera(), X, {}), "image.rgb");
  im = Image(true);
  im.width = 0;
  expect(DrawDetections(im, Camera(), X, {}), "image size");
  Intrinsics K = Camera();
  K.width = 640;
  expect(DrawDetections(Image(true), K, X, {}), "intrinsics size");
  K = Camera();
  K.fx = std::nan("");
  expect(DrawDetections(Image(true), K, X, {}), "fx");
  K = Camera();
  K.distortion = {0.1, 0.0, 0.0};
  expect(DrawDetections(Image(true), K, X, {}), "distortion");
  expect(DrawDetections(Image(true), Camera(), X, {{nullptr, X, "", 1, false}}), "parts[0].model");
  Eigen::Isometry3d nan_pose = X;
  nan_pose.translation().x() = std::nan("");
  expect(DrawDetections(Image(true), Camera(), X, {{&box, nan_pose, "", 1, false}}),
         "parts[0].X_BP");
  expect(DrawDetections(Image(true), Camera(), nan_pose, {}), "X_BC");
  EXPECT_EQ(DepthToGrey({1.0f}, 2, 2).status().code(), absl::StatusCode::kInvalidArgument);
}

}  // namespace
}  // namespace cell::perception
