// Geometry and sensor-model tests of the renderer: depth of a known box, range-squared noise,
// holes, flying pixels, object ids, determinism.
#include "sim/core/render/renderer.h"

#include <cmath>
#include <random>

#include "gtest/gtest.h"
#include "sim/core/render/test/render_test_util.h"

namespace cell::sim {
namespace {

using testing::At;
using testing::BoxMesh;
using testing::Centre;
using testing::ForEachPixel;
using testing::HeadLight;
using testing::HoleFraction;
using testing::MakeRenderer;
using testing::Matte;
using testing::TestCamera;

const Eigen::Isometry3d kCameraAtOrigin = Eigen::Isometry3d::Identity();

// A 1.6 m x 1.2 m x 0.1 m box whose front face is at optical z = `face_z`.
int AddWall(Renderer& r, double face_z, const Surface& s) {
  const int id = *r.AddObject(BoxMesh({1.6, 1.2, 0.1}), s);
  r.SetPose(id, At({0.0, 0.0, face_z + 0.05}));
  return id;
}

struct Stats {
  double mean = 0.0, sigma = 0.0;
  int n = 0;
};

Stats DepthError(const RgbdImage& im, const testing::Region& region, double truth) {
  Stats s;
  double sum = 0.0, sum2 = 0.0;
  ForEachPixel(region, [&](int, int, int i) {
    if (std::isnan(im.depth[i])) return;
    const double e = im.depth[i] - truth;
    sum += e;
    sum2 += e * e;
    ++s.n;
  });
  s.mean = sum / s.n;
  s.sigma = std::sqrt(sum2 / s.n - s.mean * s.mean);
  return s;
}

TEST(RendererTest, CreateRejectsBadThreadCounts) {
  auto r = Renderer::Create(0);
  EXPECT_EQ(r.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_NE(r.status().message().find("threads"), std::string::npos) << r.status();
}

TEST(RendererTest, AddObjectRejectsBadMeshesAndSurfaces) {
  auto r = MakeRenderer();
  model::TriangleMesh empty;
  auto id = r->AddObject(empty, Surface());
  EXPECT_EQ(id.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_NE(id.status().message().find("empty"), std::string::npos) << id.status();

  model::TriangleMesh bad = BoxMesh({0.1, 0.1, 0.1});
  bad.triangles[5][1] = static_cast<int>(bad.vertices.size());
  id = r->AddObject(bad, Surface());
  EXPECT_EQ(id.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_NE(id.status().message().find("triangle 5 index 24 outside [0, 24)"), std::string::npos)
      << id.status();

  bad = BoxMesh({0.1, 0.1, 0.1});
  bad.normals.pop_back();
  id = r->AddObject(bad, Surface());
  EXPECT_NE(id.status().message().find("normals"), std::string::npos) << id.status();

  Surface s;
  s.stain_coverage = 1.5;
  id = r->AddObject(BoxMesh({0.1, 0.1, 0.1}), s);
  EXPECT_EQ(id.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_NE(id.status().message().find("stain_coverage = 1.5"), std::string::npos) << id.status();

  EXPECT_EQ(*r->AddObject(BoxMesh({0.1, 0.1, 0.1}), Surface()), 0);
  EXPECT_EQ(*r->AddObject(BoxMesh({0.1, 0.1, 0.1}), Surface()), 1);
}

TEST(RendererTest, BoxAtOneMetreRendersToOneMetreWithinTheNoise) {
  auto r = MakeRenderer();
  const int id = *r->AddObject(BoxMesh({0.4, 0.4, 0.1}), Matte(0.5));
  r->SetPose(id, At({0.0, 0.0, 1.05}));  // front face at z = 1.0
  const CameraModel cam = TestCamera();
  const SensorModel sensor;
  std::mt19937_64 rng(1);
  const RgbdImage im = r->Render(cam, kCameraAtOrigin, HeadLight(), sensor, rng);
  ASSERT_EQ(im.width, 640);
  ASSERT_EQ(im.height, 480);
  ASSERT_EQ(im.depth.size(), 640u * 480u);

  // The face spans ±116 px around the centre; stay 16 px inside its edges.
  const testing::Region centre = Centre(100);
  const double sigma = sensor.noise_at_1m * 1.0 * 1.0;
  int within_3_sigma = 0, n = 0;
  ForEachPixel(centre, [&](int u, int v, int i) {
    ASSERT_FALSE(std::isnan(im.depth[i])) << "hole at " << u << ", " << v;
    EXPECT_EQ(im.object_id[i], id);
    EXPECT_LT(std::abs(im.depth[i] - 1.0), 5.0 * sigma) << u << ", " << v;
    within_3_sigma += std::abs(im.depth[i] - 1.0) < 3.0 * sigma ? 1 : 0;
    ++n;
  });
  EXPECT_GT(within_3_sigma, 0.99 * n);
  const Stats e = DepthError(im, centre, 1.0);
  EXPECT_LT(std::abs(e.mean), 4.0 * sigma / std::sqrt(e.n));
  EXPECT_NEAR(e.sigma, sigma, 0.05 * sigma);

  const RgbdImage ideal = r->RenderIdeal(cam, kCameraAtOrigin, HeadLight());
  ForEachPixel(centre, [&](int, int, int i) { EXPECT_NEAR(ideal.depth[i], 1.0, 1e-4); });
  // Outside the box: nothing.
  EXPECT_TRUE(std::isnan(ideal.depth[0]));
  EXPECT_EQ(ideal.object_id[0], -1);
}

TEST(RendererTest, DepthNoiseGrowsWithRangeSquared) {
  const SensorModel sensor;
  const CameraModel cam = TestCamera();
  double sigma[2];
  const double z[2] = {0.5, 1.5};
  for (int k = 0; k < 2; ++k) {
    auto r = MakeRenderer();
    AddWall(*r, z[k], Matte(0.6));
    std::mt19937_64 rng(7 + k);
    const RgbdImage im = r->Render(cam, kCameraAtOrigin, HeadLight(z[k] * z[k]), sensor, rng);
    const Stats e = DepthError(im, Centre(120), z[k]);
    ASSERT_GT(e.n, 50000);
    sigma[k] = e.sigma;
    EXPECT_NEAR(sigma[k], sensor.noise_at_1m * z[k] * z[k], 0.05 * sensor.noise_at_1m * z[k] * z[k])
        << "at " << z[k] << " m";
  }
  EXPECT_NEAR(sigma[1] / sigma[0], 9.0, 0.6);
}

TEST(RendererTest, DarkOrSpecularSurfacesDropOutButMatteGreyDoesNot) {
  const SensorModel sensor;
  const CameraModel cam = TestCamera();
  auto holes = [&](const Surface& s, const std::vector<Light>& lights) {
    auto r = MakeRenderer();
    AddWall(*r, 0.8, s);
    std::mt19937_64 rng(3);
    return HoleFraction(r->Render(cam, kCameraAtOrigin, lights, sensor, rng), Centre(60));
  };
  EXPECT_EQ(holes(Matte(0.5), HeadLight()), 0.0);
  // Dark: luminance of albedo · light under dark_albedo_hole everywhere.
  EXPECT_NEAR(holes(Matte(0.01), HeadLight()), sensor.hole_probability, 0.05);
  // Specular: a mirror-like highlight straight back to the camera.
  Surface shiny = Matte(0.5, 0.9);
  shiny.material.shininess = 4.0;
  EXPECT_GT(holes(shiny, HeadLight()), 0.6);
  // The same shiny surface lit from far to the side has no highlight toward the camera.
  Light side;
  side.p_W = Eigen::Vector3d(4.0, 0.0, 0.0);
  side.intensity = 1.5;
  EXPECT_EQ(holes(shiny, {side}), 0.0);
}

TEST(RendererTest, GrazingSurfacesDropOut) {
  const SensorModel sensor;
  const CameraModel cam = TestCamera();
  auto holes = [&](double tilt_deg) {
    auto r = MakeRenderer();
    const int id = *r->AddObject(BoxMesh({0.6, 0.6, 0.01}), Matte(0.6));
    // Tilted about the camera's y axis: |cos(incidence)| = cos(tilt) at the centre pixel.
    r->SetPose(
        id, At({0.0, 0.0, 1.0}, Eigen::AngleAxisd(tilt_deg * M_PI / 180.0, Eigen::Vector3d::UnitY())
                                    .toRotationMatrix()));
    std::mt19937_64 rng(5);
    return HoleFraction(r->Render(cam, kCameraAtOrigin, HeadLight(1.0), sensor, rng),
                        {316, 200, 324, 280});
  };
  EXPECT_EQ(holes(45.0), 0.0);
  EXPECT_NEAR(holes(86.0), sensor.hole_probability, 0.12);  // cos 86° = 0.07 < 0.17
}

TEST(RendererTest, ObjectIdsVisibilityAndPoses) {
  auto r = MakeRenderer();
  const int left = *r->AddObject(BoxMesh({0.2, 0.2, 0.2}), Matte(0.5));
  const int right = *r->AddObject(BoxMesh({0.2, 0.2, 0.2}), Matte(0.5));
  r->SetPose(left, At({-0.3, 0.0, 1.2}));
  r->SetPose(right, At({0.3, 0.0, 1.2}));
  const CameraModel cam = TestCamera();
  auto id_at = [&](const RgbdImage& im, const Eigen::Vector3d& p) {
    const Eigen::Vector2d uv = cam.Project(p);
    return im.object_id[static_cast<int>(std::lround(uv.y())) * 640 +
                        static_cast<int>(std::lround(uv.x()))];
  };
  RgbdImage im = r->RenderIdeal(cam, kCameraAtOrigin, HeadLight());
  EXPECT_EQ(id_at(im, {-0.3, 0.0, 1.1}), left);
  EXPECT_EQ(id_at(im, {0.3, 0.0, 1.1}), right);
  EXPECT_EQ(id_at(im, {0.0, 0.0, 1.1}), -1);
  int counted[2] = {0, 0};
  for (int32_t id : im.object_id) {
    if (id >= 0) ++counted[id];
  }
  EXPECT_NEAR(counted[left], counted[right], 0.02 * counted[left]);

  r->SetVisible(left, false);
  im = r->RenderIdeal(cam, kCameraAtOrigin, HeadLight());
  EXPECT_EQ(id_at(im, {-0.3, 0.0, 1.1}), -1);
  r->SetVisible(left, true);
  r->SetPose(right, At({0.0, 0.0, 1.2}));
  im = r->RenderIdeal(cam, kCameraAtOrigin, HeadLight());
  EXPECT_EQ(id_at(im, {-0.3, 0.0, 1.1}), left);
  EXPECT_EQ(id_at(im, {0.0, 0.0, 1.1}), right);
  EXPECT_EQ(id_at(im, {0.3, 0.0, 1.1}), -1);
  EXPECT_NEAR(im.depth[240 * 640 + 320], 1.1, 1e-4);
}

TEST(RendererTest, CameraPoseMovesTheView) {
  auto r = MakeRenderer();
  const int id = *r->AddObject(BoxMesh({0.2, 0.2, 0.2}), Matte(0.5));
  // A box 1 m above the floor at (2, 0, 1); the camera 0.9 m above it looking down.
  r->SetPose(id, At({2.0, 0.0, 1.0}));
  Eigen::Isometry3d X_W_C =
      At({2.0, 0.0, 2.0}, Eigen::AngleAxisd(M_PI, Eigen::Vector3d::UnitX()).toRotationMatrix());
  const RgbdImage im = r->RenderIdeal(TestCamera(), X_W_C, HeadLight());
  EXPECT_EQ(im.object_id[240 * 640 + 320], id);
  EXPECT_NEAR(im.depth[240 * 640 + 320], 0.9, 1e-4);  // top face at z = 1.1
}

TEST(RendererTest, FlyingPixelsOnlyAtDepthEdges) {
  auto r = MakeRenderer();
  const int box = *r->AddObject(BoxMesh({0.3, 0.3, 0.1}), Matte(0.5));
  r->SetPose(box, At({0.0, 0.0, 0.85}));  // face at 0.8 m
  AddWall(*r, 1.2, Matte(0.5));
  const CameraModel cam = TestCamera();
  SensorModel sensor;
  sensor.flying_pixel_probability = 0.5;
  sensor.hole_probability = 0.0;
  std::mt19937_64 rng(9);
  const RgbdImage im = r->Render(cam, kCameraAtOrigin, HeadLight(), sensor, rng);
  const RgbdImage ideal = r->RenderIdeal(cam, kCameraAtOrigin, HeadLight());
  auto at_edge = [&](int u, int v) {
    const float z = ideal.depth[v * 640 + u];
    for (const auto& [du, dv] : {std::pair{-1, 0}, {1, 0}, {0, -1}, {0, 1}}) {
      const int uu = u + du, vv = v + dv;
      if (uu < 0 || uu >= 640 || vv < 0 || vv >= 480) continue;
      if (std::abs(ideal.depth[vv * 640 + uu] - z) > 0.02f) return true;
    }
    return false;
  };
  int flying = 0, edge_pixels = 0;
  for (int v = 0; v < 480; ++v) {
    for (int u = 0; u < 640; ++u) {
      const int i = v * 640 + u;
      if (std::isnan(im.depth[i]) || std::isnan(ideal.depth[i])) continue;
      const bool edge = at_edge(u, v);
      edge_pixels += edge ? 1 : 0;
      const double z = ideal.depth[i];
      if (std::abs(im.depth[i] - z) > 6.0 * sensor.noise_at_1m * z * z) {
        EXPECT_TRUE(edge) << "flying pixel away from an edge at " << u << ", " << v;
        ++flying;
      }
    }
  }
  ASSERT_GT(edge_pixels, 1000);
  // About half the edge pixels fly; a few land within 6 σ of their own depth.
  EXPECT_GT(flying, 0.35 * edge_pixels);
  EXPECT_LT(flying, 0.55 * edge_pixels);
}

TEST(RendererTest, SameSeedSameImageOtherSeedOtherNoise) {
  auto scene = [](Renderer& r) {
    const int box = *r.AddObject(BoxMesh({0.3, 0.3, 0.1}), Matte(0.1, 0.5));
    r.SetPose(box,
              At({0.05, 0.0, 0.7},
                 Eigen::AngleAxisd(0.6, Eigen::Vector3d(1, 1, 0).normalized()).toRotationMatrix()));
    AddWall(r, 1.1, Matte(0.4));
  };
  const CameraModel cam = TestCamera();
  const SensorModel sensor;
  auto render = [&](int threads, uint64_t seed) {
    auto r = MakeRenderer(threads);
    scene(*r);
    std::mt19937_64 rng(seed);
    return r->Render(cam, kCameraAtOrigin, HeadLight(), sensor, rng);
  };
  auto same = [](const RgbdImage& a, const RgbdImage& b) {
    if (a.rgb != b.rgb || a.object_id != b.object_id) return false;
    for (size_t i = 0; i < a.depth.size(); ++i) {
      if (std::isnan(a.depth[i]) != std::isnan(b.depth[i])) return false;
      if (!std::isnan(a.depth[i]) && a.depth[i] != b.depth[i]) return false;
    }
    return true;
  };
  const RgbdImage a = render(2, 42);
  EXPECT_TRUE(same(a, render(2, 42)));
  EXPECT_TRUE(same(a, render(1, 42))) << "the thread count changed the image";
  EXPECT_TRUE(same(a, render(3, 42))) << "the thread count changed the image";
  const RgbdImage b = render(2, 43);
  int differ = 0;
  for (size_t i = 0; i < a.depth.size(); ++i) {
    differ += a.depth[i] != b.depth[i] ? 1 : 0;  // NaN != NaN counts too; few holes here
  }
  EXPECT_GT(differ, 0.5 * a.depth.size());
  EXPECT_NE(a.rgb, b.rgb);
  EXPECT_EQ(a.object_id, b.object_id);

  // The caller's rng advances, so consecutive frames differ.
  auto r = MakeRenderer();
  scene(*r);
  std::mt19937_64 rng(42);
  const RgbdImage first = r->Render(cam, kCameraAtOrigin, HeadLight(), sensor, rng);
  const RgbdImage second = r->Render(cam, kCameraAtOrigin, HeadLight(), sensor, rng);
  EXPECT_TRUE(same(first, a));
  EXPECT_FALSE(same(first, second));
}

TEST(RendererTest, DepthOutsideTheSensorRangeIsMissing) {
  auto r = MakeRenderer();
  AddWall(*r, 3.5, Matte(0.6));
  CameraModel cam = TestCamera();
  std::mt19937_64 rng(2);
  const SensorModel sensor;
  RgbdImage im = r->Render(cam, kCameraAtOrigin, HeadLight(12.0), sensor, rng);
  EXPECT_EQ(HoleFraction(im, Centre(50)), 1.0);
  EXPECT_EQ(im.object_id[240 * 640 + 320], 0);  // still hit, just no depth
  cam.max_depth = 4.0;
  im = r->Render(cam, kCameraAtOrigin, HeadLight(12.0), sensor, rng);
  EXPECT_EQ(HoleFraction(im, Centre(50)), 0.0);
  // The ideal render reports the true depth regardless of the range.
  cam.max_depth = 3.0;
  im = r->RenderIdeal(cam, kCameraAtOrigin, HeadLight(12.0));
  EXPECT_NEAR(im.depth[240 * 640 + 320], 3.5, 1e-4);
}

}  // namespace
}  // namespace cell::sim
