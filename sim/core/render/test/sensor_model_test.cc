// Tests of the renderer's internals: stain noise, random streams, the depth sensor pass.
#include "sim/core/render/sensor_model.h"

#include <atomic>
#include <cmath>
#include <limits>
#include <random>
#include <vector>

#include "gtest/gtest.h"
#include "sim/core/render/perlin.h"
#include "sim/core/render/shading.h"
#include "sim/core/render/worker_pool.h"

namespace cell::sim::internal {
namespace {

TEST(StainNoiseTest, LanesMatchTheScalarFbm) {
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<float> coord(-40.0f, 40.0f);
  const StainNoise a(1), b(2), c(3);
  for (int round = 0; round < 200; ++round) {
    const StainNoise* noise[kNoiseLanes];
    alignas(64) float x[kNoiseLanes], y[kNoiseLanes], z[kNoiseLanes], out[kNoiseLanes];
    for (int k = 0; k < kNoiseLanes; ++k) {
      noise[k] = k % 4 == 0 ? &a : k % 4 == 1 ? &b : k % 4 == 2 ? &c : nullptr;
      x[k] = coord(rng);
      y[k] = coord(rng);
      z[k] = coord(rng);
    }
    FbmLanes(noise, x, y, z, out);
    for (int k = 0; k < kNoiseLanes; ++k) {
      const float expected = noise[k] ? noise[k]->Fbm({x[k], y[k], z[k]}) : 0.0f;
      EXPECT_NEAR(out[k], expected, 1e-6f) << x[k] << " " << y[k] << " " << z[k];
    }
  }
}

TEST(StainNoiseTest, IsSmoothBoundedSeededAndZeroOnTheLattice) {
  const StainNoise a(10), b(11);
  EXPECT_EQ(a.Noise(3.0f, -7.0f, 12.0f), 0.0f);
  std::mt19937_64 rng(6);
  std::uniform_real_distribution<float> coord(-50.0f, 50.0f);
  int differ = 0;
  for (int i = 0; i < 5000; ++i) {
    const Eigen::Vector3f p(coord(rng), coord(rng), coord(rng));
    const float f = a.Fbm(p);
    EXPECT_LE(std::abs(f), 1.0f);
    // Continuity: a 1e-3 step changes the value by less than the gradient bound allows.
    EXPECT_LT(std::abs(a.Fbm(p + Eigen::Vector3f(1e-3f, 0, 0)) - f), 0.02f);
    differ += std::abs(b.Fbm(p) - f) > 1e-3f ? 1 : 0;
    EXPECT_EQ(StainNoise(10).Fbm(p), f);
  }
  EXPECT_GT(differ, 4500);
}

TEST(StainNoiseTest, ThresholdGivesTheCoverage) {
  EXPECT_EQ(StainThreshold(0.0), std::numeric_limits<float>::infinity());
  EXPECT_EQ(StainThreshold(1.0), -std::numeric_limits<float>::infinity());
  const StainNoise noise(123);  // not one of the seeds the quantiles were taken from
  std::mt19937_64 rng(8);
  std::uniform_real_distribution<float> coord(0.0f, 200.0f);
  std::vector<Eigen::Vector3f> points(40000);
  for (auto& p : points) p = {coord(rng), coord(rng), coord(rng)};
  double last = 2.0;
  for (double coverage : {0.05, 0.2, 0.5, 0.8, 0.95}) {
    const float t = StainThreshold(coverage);
    EXPECT_LT(t, last);
    last = t;
    int above = 0;
    for (const auto& p : points) above += noise.Fbm(p) > t ? 1 : 0;
    EXPECT_NEAR(static_cast<double>(above) / points.size(), coverage, 0.02) << coverage;
  }
}

TEST(RandomStreamTest, NormalsHaveUnitVariance) {
  uint64_t state = 99;
  double sum = 0.0, sum2 = 0.0, approx_sum = 0.0, approx_sum2 = 0.0;
  int beyond_3 = 0;
  constexpr int kN = 400000;
  for (int i = 0; i < kN; ++i) {
    const double x = StandardNormal(SplitMix64(state));
    sum += x;
    sum2 += x * x;
    beyond_3 += std::abs(x) > 3.0 ? 1 : 0;
    const double y = ApproxNormal20(SplitMix64(state));
    approx_sum += y;
    approx_sum2 += y * y;
  }
  EXPECT_NEAR(sum / kN, 0.0, 0.005);
  EXPECT_NEAR(sum2 / kN, 1.0, 0.01);
  EXPECT_NEAR(static_cast<double>(beyond_3) / kN, 0.0027, 0.0005);
  EXPECT_NEAR(approx_sum / kN, 0.0, 0.005);
  EXPECT_NEAR(approx_sum2 / kN, 1.0, 0.01);
  // Pixel streams differ between pixels, streams and frames.
  EXPECT_NE(PixelState(1, Stream::kDepth, 0), PixelState(1, Stream::kDepth, 1));
  EXPECT_NE(PixelState(1, Stream::kDepth, 0), PixelState(1, Stream::kHoles, 0));
  EXPECT_NE(PixelState(1, Stream::kDepth, 0), PixelState(2, Stream::kDepth, 0));
}

TEST(ShadingMathTest, PowLanesMatchesStdPow) {
  std::mt19937_64 rng(21);
  std::uniform_real_distribution<float> base(0.0f, 1.0f), exponent(0.0f, 200.0f);
  for (int round = 0; round < 500; ++round) {
    Eigen::Array<float, 16, 1> x, e;
    for (int k = 0; k < 16; ++k) {
      x[k] = round == 0 && k < 4 ? static_cast<float>(k) / 3.0f : base(rng);  // 0 and 1 too
      e[k] = k == 15 ? 0.0f : exponent(rng);
    }
    const Eigen::Array<float, 16, 1> p = PowLanes(x, e);
    for (int k = 0; k < 16; ++k) {
      const double expected = std::pow(static_cast<double>(x[k]), static_cast<double>(e[k]));
      EXPECT_NEAR(p[k], expected, 2e-4 * expected + 1e-30) << x[k] << "^" << e[k];
    }
  }
  // Out of range bases are clamped to [0, 1].
  Eigen::Array<float, 16, 1> x = Eigen::Array<float, 16, 1>::Constant(1.5f);
  x[0] = -0.5f;
  const Eigen::Array<float, 16, 1> p = PowLanes(x, Eigen::Array<float, 16, 1>::Constant(3.0f));
  EXPECT_NEAR(p[1], 1.0f, 1e-6f);
  EXPECT_LT(p[0], 1e-30f);
}

TEST(WorkerPoolTest, RunsEveryIndexOnceCallAfterCall) {
  for (int threads : {1, 2, 3}) {
    WorkerPool pool(threads);
    EXPECT_EQ(pool.threads(), threads);
    for (int n : {0, 1, 7, 200}) {
      std::vector<std::atomic<int>> runs(n);
      pool.ParallelFor(n, [&](int i) { runs[i].fetch_add(1); });
      for (int i = 0; i < n; ++i) EXPECT_EQ(runs[i].load(), 1) << i << " of " << n;
    }
  }
}

TEST(SensorDepthTest, HolesMissesRangeAndFlyingPixels) {
  CameraModel cam;
  cam.width = 8;
  cam.height = 4;
  cam.fx = cam.fy = 10.0;
  cam.min_depth = 0.2;
  cam.max_depth = 2.0;
  const float nan = std::numeric_limits<float>::quiet_NaN();
  // Left half at 0.5 m, right half at 1.5 m; a miss, a hole and two pixels out of range.
  std::vector<float> ideal(32);
  std::vector<uint8_t> hole(32, 0);
  for (int v = 0; v < 4; ++v) {
    for (int u = 0; u < 8; ++u) ideal[v * 8 + u] = u < 4 ? 0.5f : 1.5f;
  }
  ideal[0] = nan;
  hole[9] = 1;
  ideal[31] = 2.5f;
  ideal[30] = 2.5f;
  SensorModel sensor;
  sensor.noise_at_1m = 0.0;
  sensor.flying_pixel_probability = 0.0;
  std::vector<float> depth(32);
  SensorDepthRows(sensor, cam, ideal.data(), hole.data(), 17, 0, 4, depth.data());
  for (int i = 0; i < 32; ++i) {
    if (i == 0 || i == 9 || i >= 30) {
      EXPECT_TRUE(std::isnan(depth[i])) << i;  // miss, hole, beyond max_depth
    } else {
      EXPECT_EQ(depth[i], ideal[i]) << i;
    }
  }
  // Every pixel at the 1 m step flies to somewhere between its side and the other.
  sensor.flying_pixel_probability = 1.0;
  SensorDepthRows(sensor, cam, ideal.data(), hole.data(), 17, 0, 4, depth.data());
  for (int v = 0; v < 4; ++v) {
    for (int u = 0; u < 8; ++u) {
      const int i = v * 8 + u;
      if (i == 0 || i == 9 || i >= 29 || i == 22 || i == 23) continue;  // next to the far pair
      if (u == 3 || u == 4) {
        EXPECT_GT(depth[i], 0.5f) << u << ", " << v;
        EXPECT_LT(depth[i], 1.5f) << u << ", " << v;
      } else {
        EXPECT_EQ(depth[i], ideal[i]) << u << ", " << v;
      }
    }
  }
  // Only rows [1, 3) written when asked.
  std::vector<float> part(32, -1.0f);
  SensorDepthRows(sensor, cam, ideal.data(), hole.data(), 17, 1, 3, part.data());
  EXPECT_EQ(part[0], -1.0f);
  EXPECT_EQ(part[31], -1.0f);
  EXPECT_EQ(part[10], depth[10]);
}

}  // namespace
}  // namespace cell::sim::internal
