#pragma once
// Lights for the renderer (colour temperature, inverse-square falloff, ambient) and the
// linear-to-sRGB output curve; the shading itself is in frame.cc. Internal to sim/core/render.
//
// Thread safety: pure functions and immutable tables.

#include <algorithm>
#include <array>
#include <bit>
#include <cstdint>
#include <vector>

#include "Eigen/Core"
#include "sim/core/render/renderer.h"

namespace cell::sim::internal {

/// A light's irradiance at distance d is `radiance / d²`: intensity 1 gives irradiance 1 (full
/// white on a white surface facing it) at kLightReferenceDistance.
constexpr float kLightReferenceDistance = 2.0f;
constexpr int kMaxLights = 16;

struct PreparedLight {
  Eigen::Vector3f p_W;
  Eigen::Vector3f radiance;  ///< intensity · KelvinToRgb · kLightReferenceDistance²
  bool cast_shadows = true;
};

/// At most kMaxLights lights (the rest are ignored); lights with non-finite fields or
/// non-positive intensity are dropped.
std::vector<PreparedLight> PrepareLights(const std::vector<Light>& lights);
/// `ambient` times the intensity-weighted mean light colour (white when there is no light).
Eigen::Vector3f AmbientColour(const std::vector<Light>& lights, double ambient);

inline float Luminance(const Eigen::Vector3f& c) {
  return 0.2126f * c.x() + 0.7152f * c.y() + 0.0722f * c.z();
}

/// x^e per lane for x in [0, 1] (clamped) and e in [0, 1000]: exp2(e · log2 x) with series
/// for both, relative error below 2e-4. Plain loops the compiler vectorizes (it will not turn
/// float clamps inside them into min/max, so those stay in Eigen).
inline Eigen::Array<float, 16, 1> PowLanes(const Eigen::Array<float, 16, 1>& x,
                                           const Eigen::Array<float, 16, 1>& e) {
  alignas(64) float xc[16], y[16], out[16];
  Eigen::Map<Eigen::Array<float, 16, 1>> xm(xc);
  xm = x.max(1e-30f).min(1.0f);
  for (int k = 0; k < 16; ++k) {
    // log2 x = exponent + log2 m, m in [sqrt(1/2), sqrt(2)): 2 atanh(s) / ln 2, s = (m-1)/(m+1).
    const uint32_t bits = std::bit_cast<uint32_t>(xc[k]);
    const uint32_t big = ((bits & 0x007FFFFFu) + 0x004AFB0Du) >> 23;  // 1 when m would be > √2
    const int32_t exponent = static_cast<int32_t>(bits >> 23) - 127 + static_cast<int32_t>(big);
    const float m = std::bit_cast<float>((bits & 0x007FFFFFu) | ((127u - big) << 23));
    const float s = (m - 1.0f) / (m + 1.0f), s2 = s * s;
    const float log2m =
        s * (2.8853900818f + s2 * (0.9617966939f + s2 * (0.5770780164f + s2 * 0.4121985232f)));
    y[k] = e[k] * (static_cast<float>(exponent) + log2m);
  }
  Eigen::Map<Eigen::Array<float, 16, 1>> ym(y);
  ym = ym.max(-126.0f);
  for (int k = 0; k < 16; ++k) {
    // exp2 y = 2^i · 2^f, i = floor(y), f in [0, 1): degree-6 Taylor series of 2^f.
    const int32_t t = static_cast<int32_t>(y[k]);
    const int32_t i =
        t - static_cast<int32_t>(std::bit_cast<uint32_t>(y[k] - static_cast<float>(t)) >> 31);
    const float f = y[k] - static_cast<float>(i);
    const float p =
        1.0f + f * (0.6931471806f +
                    f * (0.2402265070f +
                         f * (0.0555041087f +
                              f * (0.0096181291f + f * (0.0013333558f + f * 0.0001540353f)))));
    out[k] = p * std::bit_cast<float>(static_cast<uint32_t>(i + 127) << 23);
  }
  return Eigen::Map<const Eigen::Array<float, 16, 1>>(out);
}

/// sRGB transfer curve as 0-255 float at kSrgbTableSize + 1 evenly spaced linear values.
constexpr int kSrgbTableSize = 4096;
extern const std::array<float, kSrgbTableSize + 1> kSrgbTable;

/// sRGB transfer curve of a linear value (clamped to [0, 1]) as 0-255 float, interpolated in
/// kSrgbTable (noise is added before rounding).
inline float LinearToSrgb255(float linear) {
  if (!(linear > 0.0f)) return 0.0f;
  if (linear >= 1.0f) return 255.0f;
  const float x = linear * kSrgbTableSize;
  const int i = static_cast<int>(x);
  return kSrgbTable[i] + (x - static_cast<float>(i)) * (kSrgbTable[i + 1] - kSrgbTable[i]);
}

}  // namespace cell::sim::internal
