#pragma once
// Scenes and image statistics shared by the renderer tests.

#include <cmath>
#include <memory>
#include <vector>

#include "Eigen/Core"
#include "Eigen/Geometry"
#include "gtest/gtest.h"
#include "services/common/model/shapes.h"
#include "sim/core/render/camera_model.h"
#include "sim/core/render/renderer.h"

namespace cell::sim::testing {

/// A 640x480 camera with about 58° horizontal field of view and no distortion.
inline CameraModel TestCamera() {
  CameraModel c;
  c.fx = c.fy = 580.0;
  c.cx = 319.5;
  c.cy = 239.5;
  c.min_depth = 0.15;
  c.max_depth = 3.0;
  return c;
}

inline std::unique_ptr<Renderer> MakeRenderer(int threads = 2) {
  auto r = Renderer::Create(threads);
  EXPECT_TRUE(r.ok()) << r.status();
  return std::move(r).value();
}

/// model::Tessellate of a box with full extents `size`.
inline model::TriangleMesh BoxMesh(const Eigen::Vector3d& size) {
  model::Shape box;
  box.type = model::ShapeType::kBox;
  box.size = size;
  auto mesh = model::Tessellate(box);
  EXPECT_TRUE(mesh.ok()) << mesh.status();
  return std::move(mesh).value();
}

inline Surface Matte(double albedo, double specular = 0.05) {
  Surface s;
  s.material.albedo = Eigen::Vector3d::Constant(albedo);
  s.material.specular = specular;
  s.material.shininess = 20.0;
  return s;
}

/// Pose of an object at p_C in the camera frame, the camera at the world origin.
inline Eigen::Isometry3d At(const Eigen::Vector3d& p,
                            const Eigen::Matrix3d& R = Eigen::Matrix3d::Identity()) {
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.linear() = R;
  X.translation() = p;
  return X;
}

/// A light next to the camera: irradiance about 1.6 at 1 m straight ahead.
inline std::vector<Light> HeadLight(double intensity = 0.4) {
  Light l;
  l.p_W = Eigen::Vector3d(0.0, -0.05, 0.0);
  l.kelvin = 6500.0;
  l.intensity = intensity;
  return {l};
}

/// A sensor with no randomness at all (for shading checks).
inline SensorModel Noiseless() {
  SensorModel s;
  s.noise_at_1m = 0.0;
  s.hole_probability = 0.0;
  s.flying_pixel_probability = 0.0;
  s.rgb_noise = 0.0;
  return s;
}

struct Region {
  int u0, v0, u1, v1;  // [u0, u1) x [v0, v1)
};

inline Region Centre(int half) { return {320 - half, 240 - half, 320 + half, 240 + half}; }

template <typename F>
void ForEachPixel(const Region& r, F&& f) {
  for (int v = r.v0; v < r.v1; ++v) {
    for (int u = r.u0; u < r.u1; ++u) f(u, v, v * 640 + u);
  }
}

inline double HoleFraction(const RgbdImage& im, const Region& r) {
  int holes = 0, n = 0;
  ForEachPixel(r, [&](int, int, int i) {
    ++n;
    holes += std::isnan(im.depth[i]) ? 1 : 0;
  });
  return static_cast<double>(holes) / n;
}

/// sRGB 0-255 back to linear [0, 1].
inline double SrgbToLinear(double s255) {
  const double s = s255 / 255.0;
  return s <= 0.04045 ? s / 12.92 : std::pow((s + 0.055) / 1.055, 2.4);
}

inline double MeanLinearGrey(const RgbdImage& im, const Region& r) {
  double sum = 0.0;
  int n = 0;
  ForEachPixel(r, [&](int, int, int i) {
    sum += SrgbToLinear(im.rgb[3 * i + 1]);
    ++n;
  });
  return sum / n;
}

}  // namespace cell::sim::testing
