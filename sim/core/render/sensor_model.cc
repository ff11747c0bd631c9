#include "sim/core/render/sensor_model.h"

#include <cmath>
#include <limits>

namespace cell::sim::internal {

double StandardNormal(uint64_t bits) {
  // P. J. Acklam, "An algorithm for computing the inverse normal cumulative distribution
  // function" (2003).
  static constexpr double a[] = {-3.969683028665376e+01, 2.209460984245205e+02,
                                 -2.759285104469687e+02, 1.383577518672690e+02,
                                 -3.066479806614716e+01, 2.506628277459239e+00};
  static constexpr double b[] = {-5.447609879822406e+01, 1.615858368580409e+02,
                                 -1.556989798598866e+02, 6.680131188771972e+01,
                                 -1.328068155288572e+01};
  static constexpr double c[] = {-7.784894002430293e-03, -3.223964580411365e-01,
                                 -2.400758277161838e+00, -2.549732539343734e+00,
                                 4.374664141464968e+00,  2.938163982698783e+00};
  static constexpr double d[] = {7.784695709041462e-03, 3.224671290700398e-01,
                                 2.445134137142996e+00, 3.754408661907416e+00};
  constexpr double kLow = 0.02425, kHigh = 1.0 - kLow;
  const double p = (static_cast<double>(bits >> 11) + 0.5) * 0x1p-53;  // in (0, 1)
  if (p < kLow || p > kHigh) {
    const double q = std::sqrt(-2.0 * std::log(p < kLow ? p : 1.0 - p));
    const double x = (((((c[0] * q + c[1]) * q + c[2]) * q + c[3]) * q + c[4]) * q + c[5]) /
                     ((((d[0] * q + d[1]) * q + d[2]) * q + d[3]) * q + 1.0);
    return p < kLow ? x : -x;
  }
  const double q = p - 0.5, r = q * q;
  return (((((a[0] * r + a[1]) * r + a[2]) * r + a[3]) * r + a[4]) * r + a[5]) * q /
         (((((b[0] * r + b[1]) * r + b[2]) * r + b[3]) * r + b[4]) * r + 1.0);
}

void SensorDepthRows(const SensorModel& sensor, const CameraModel& camera, const float* ideal_z,
                     const uint8_t* hole, uint64_t frame_seed, int row_begin, int row_end,
                     float* depth) {
  const int w = camera.width, h = camera.height;
  const float nan = std::numeric_limits<float>::quiet_NaN();
  const double min_depth = camera.min_depth, max_depth = camera.max_depth;
  for (int y = row_begin; y < row_end; ++y) {
    for (int x = 0; x < w; ++x) {
      const int i = y * w + x;
      const float z = ideal_z[i];
      if (std::isnan(z) || hole[i]) {
        depth[i] = nan;
        continue;
      }
      // The 4-neighbour with the largest depth jump (misses have no depth to mix with).
      float jump = 0.0f, other = z;
      auto consider = [&](int j) {
        const float zn = ideal_z[j];
        if (std::isnan(zn)) return;
        const float dz = std::abs(zn - z);
        if (dz > jump) {
          jump = dz;
          other = zn;
        }
      };
      if (x > 0) consider(i - 1);
      if (x + 1 < w) consider(i + 1);
      if (y > 0) consider(i - w);
      if (y + 1 < h) consider(i + w);
      uint64_t state = PixelState(frame_seed, Stream::kDepth, static_cast<uint64_t>(i));
      double value = z;
      if (jump > kFlyingPixelJump &&
          Uniform01(SplitMix64(state)) < sensor.flying_pixel_probability) {
        value = z + Uniform01(SplitMix64(state)) * (other - z);
      }
      value += sensor.noise_at_1m * value * value * StandardNormal(SplitMix64(state));
      depth[i] = value >= min_depth && value <= max_depth ? static_cast<float>(value) : nan;
    }
  }
}

}  // namespace cell::sim::internal
