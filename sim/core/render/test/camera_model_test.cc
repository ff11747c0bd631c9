#include "sim/core/render/camera_model.h"

#include <cmath>
#include <random>

#include "Eigen/Geometry"
#include "gtest/gtest.h"

namespace cell::sim {
namespace {

CameraModel Distorted() {
  CameraModel c;
  c.fx = 612.0;
  c.fy = 611.0;
  c.cx = 321.3;
  c.cy = 238.7;
  c.k1 = -0.12;
  c.k2 = 0.08;
  c.p1 = 0.0012;
  c.p2 = -0.0008;
  c.k3 = -0.015;
  return c;
}

TEST(CameraModelTest, PinholeProjectsAndCastsThroughTheCentre) {
  CameraModel c;
  c.fx = 500.0;
  c.fy = 400.0;
  c.cx = 320.0;
  c.cy = 240.0;
  const Eigen::Vector2d uv = c.Project(Eigen::Vector3d(0.2, -0.1, 2.0));
  EXPECT_NEAR(uv.x(), 320.0 + 500.0 * 0.1, 1e-12);
  EXPECT_NEAR(uv.y(), 240.0 - 400.0 * 0.05, 1e-12);
  const Eigen::Vector3d r = c.Ray(320.0, 240.0);
  EXPECT_NEAR((r - Eigen::Vector3d::UnitZ()).norm(), 0.0, 1e-15);
  EXPECT_TRUE(c.Project(Eigen::Vector3d(0.1, 0.1, -1.0)).hasNaN());
}

TEST(CameraModelTest, RayThenProjectReturnsThePixelWithDistortion) {
  const CameraModel c = Distorted();
  double worst = 0.0;
  for (int v = 0; v < c.height; v += 7) {
    for (int u = 0; u < c.width; u += 7) {
      const Eigen::Vector3d ray = c.Ray(u, v);
      EXPECT_NEAR(ray.norm(), 1.0, 1e-12);
      EXPECT_GT(ray.z(), 0.0);
      worst = std::max(worst, (c.Project(ray) - Eigen::Vector2d(u, v)).norm());
    }
  }
  // The image corners included (the largest distortion).
  for (const auto& [u, v] : {std::pair{0, 0}, {639, 0}, {0, 479}, {639, 479}}) {
    worst = std::max(worst, (c.Project(c.Ray(u, v)) - Eigen::Vector2d(u, v)).norm());
  }
  EXPECT_LT(worst, 1e-8) << "px";
}

TEST(CameraModelTest, ProjectThenRayIsParallelToThePoint) {
  const CameraModel c = Distorted();
  std::mt19937_64 rng(11);
  // Points in the field of view (|x/z| < 0.55, |y/z| < 0.42, a little past the image edges),
  // where the distortion map is one-to-one.
  std::uniform_real_distribution<double> sx(-0.55, 0.55), sy(-0.42, 0.42), depth(0.3, 3.0);
  for (int i = 0; i < 2000; ++i) {
    const double z = depth(rng);
    const Eigen::Vector3d p(sx(rng) * z, sy(rng) * z, z);
    const Eigen::Vector2d uv = c.Project(p);
    const Eigen::Vector3d ray = c.Ray(uv.x(), uv.y());
    EXPECT_LT(ray.cross(p.normalized()).norm(), 1e-10) << p.transpose();
  }
}

TEST(CameraModelTest, DistortionMovesPixels) {
  const CameraModel c = Distorted();
  CameraModel pinhole = c;
  pinhole.k1 = pinhole.k2 = pinhole.p1 = pinhole.p2 = pinhole.k3 = 0.0;
  const Eigen::Vector3d p(0.4, 0.3, 1.0);
  // Barrel distortion (k1 < 0) pulls a corner point toward the centre by several pixels.
  const Eigen::Vector2d d = c.Project(p) - Eigen::Vector2d(c.cx, c.cy);
  const Eigen::Vector2d u = pinhole.Project(p) - Eigen::Vector2d(c.cx, c.cy);
  EXPECT_LT(d.norm(), u.norm() - 5.0);
}

TEST(CameraModelTest, ValidateNamesTheBadField) {
  CameraModel c = Distorted();
  EXPECT_TRUE(c.Validate().ok());
  c.fx = 0.0;
  absl::Status s = c.Validate();
  EXPECT_EQ(s.code(), absl::StatusCode::kInvalidArgument);
  EXPECT_NE(s.message().find("fx"), std::string::npos) << s;
  c = Distorted();
  c.width = 0;
  EXPECT_NE(c.Validate().message().find("width"), std::string::npos);
  c = Distorted();
  c.k2 = std::nan("");
  EXPECT_NE(c.Validate().message().find("k2"), std::string::npos);
  c = Distorted();
  c.max_depth = c.min_depth;
  s = c.Validate();
  EXPECT_EQ(s.code(), absl::StatusCode::kInvalidArgument);
  EXPECT_NE(s.message().find("max_depth"), std::string::npos) << s;
}

}  // namespace
}  // namespace cell::sim
