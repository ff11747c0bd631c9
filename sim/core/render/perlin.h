#pragma once
// Stain noise for the renderer: Perlin's improved 3D gradient noise (Perlin, "Improving Noise",
// SIGGRAPH 2002) summed over octaves (fBm), seeded by a permutation table, and the threshold
// that stains a given fraction of a surface. Internal to sim/core/render.
//
// Thread safety: a StainNoise is immutable after construction; share it freely.

#include <array>
#include <cstdint>

#include "Eigen/Core"

namespace cell::sim::internal {

class StainNoise {
 public:
  static constexpr int kOctaves = 2;

  explicit StainNoise(uint32_t seed);

  /// Perlin noise at p (lattice units), in about [-1, 1].
  float Noise(float x, float y, float z) const;
  /// fBm of kOctaves octaves (lacunarity 2, gain 0.5), normalized to about [-1, 1].
  float Fbm(const Eigen::Vector3f& p) const;

  const uint8_t* perm() const { return perm_.data(); }

 private:
  std::array<uint8_t, 512> perm_;
};

constexpr int kNoiseLanes = 16;

/// Fbm at kNoiseLanes points at once (lane k with noise[k]; a null noise gives 0), the same
/// values as StainNoise::Fbm in a form the compiler vectorizes.
void FbmLanes(const StainNoise* const noise[kNoiseLanes], const float* x, const float* y,
              const float* z, float* out);

/// Threshold t such that Fbm(p) > t on about `coverage` of the points (coverage in [0, 1]);
/// +inf for coverage <= 0 and -inf for coverage >= 1. From quantiles of Fbm sampled once.
float StainThreshold(double coverage);

/// SplitMix64 (Steele, Lea, Flood 2014): fast, seedable, the same on every platform.
inline uint64_t SplitMix64(uint64_t& state) {
  uint64_t z = (state += 0x9E3779B97F4A7C15ull);
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  return z ^ (z >> 31);
}

}  // namespace cell::sim::internal
