#pragma once
// The depth sensor model applied after ray casting: which pixels drop out (holes), flying
// pixels at depth edges, range-squared depth noise, colour noise, and the counter-based random
// streams that make a frame depend only on one draw of the caller's rng, not on threading.
// Internal to sim/core/render.
//
// Thread safety: pure functions.

#include <cstdint>

#include "sim/core/render/camera_model.h"
#include "sim/core/render/perlin.h"
#include "sim/core/render/renderer.h"

namespace cell::sim::internal {

/// Depth jump between 4-neighbours (m) above which a pixel may become a flying pixel.
constexpr float kFlyingPixelJump = 0.02f;

/// Independent random streams of a frame, one per purpose.
enum class Stream : uint64_t { kHoles = 1, kColour = 2, kDepth = 3 };

/// A well-mixed 64-bit state for pixel `index` of `stream` in the frame seeded by `frame_seed`.
inline uint64_t PixelState(uint64_t frame_seed, Stream stream, uint64_t index) {
  uint64_t s = frame_seed ^ (static_cast<uint64_t>(stream) * 0xD1B54A32D192ED03ull);
  s += index * 0x9E3779B97F4A7C15ull;
  return SplitMix64(s);
}

/// Uniform in [0, 1) from 64 random bits (53 used).
inline double Uniform01(uint64_t bits) { return static_cast<double>(bits >> 11) * 0x1p-53; }

/// Standard normal from 64 random bits: inverse normal CDF (Acklam's rational approximation,
/// relative error < 1.2e-9) of a uniform in (0, 1).
double StandardNormal(uint64_t bits);

/// Fast approximate standard normal for colour noise from the low 20 bits: Irwin-Hall sum of
/// four 5-bit uniforms, rescaled to zero mean and unit variance (tails end at ±3.4 σ).
inline float ApproxNormal20(uint64_t bits) {
  const uint32_t sum = static_cast<uint32_t>((bits & 31) + ((bits >> 5) & 31) +
                                             ((bits >> 10) & 31) + ((bits >> 15) & 31));
  // Each term is uniform on {0..31}: mean 15.5, variance (32² - 1) / 12.
  constexpr float kMean = 62.0f, kInvSigma = 0.054153f;  // 1 / sqrt(4 · 1023 / 12)
  return (static_cast<float>(sum) - kMean) * kInvSigma;
}

/// Whether a pixel meets a hole condition of the sensor model (before its probability):
/// too dark, a specular highlight toward the camera, or a grazing view.
inline bool HoleCondition(const SensorModel& sensor, float diffuse_luminance,
                          float specular_luminance, float abs_cos_incidence) {
  return diffuse_luminance < sensor.dark_albedo_hole || specular_luminance > sensor.specular_hole ||
         abs_cos_incidence < sensor.grazing_cos;
}

/// Turns ideal depths into sensor depths for rows [row_begin, row_end): holes (`hole` != 0)
/// and misses (NaN ideal depth) become NaN; pixels next to a 4-neighbour more than
/// kFlyingPixelJump away become, with flying_pixel_probability, a uniform mix of the two
/// depths; then Gaussian noise of σ = noise_at_1m · z²; depths outside [min_depth, max_depth]
/// become NaN. `ideal_z` and `hole` cover the whole image.
void SensorDepthRows(const SensorModel& sensor, const CameraModel& camera, const float* ideal_z,
                     const uint8_t* hole, uint64_t frame_seed, int row_begin, int row_end,
                     float* depth);

}  // namespace cell::sim::internal
