#pragma once
// Helpers shared by the geometry module's sources (contact, sampling); not part of the API.
#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>

#include "Eigen/Core"

namespace cell::grasp::internal {

/// Patches smaller than this (a point or an edge touching a pad) still hold some torsion: a
/// compliant pad spreads a point contact over about a millimetre.
constexpr double kMinPatchRadius = 0.001;

/// The equivalent radius R of a uniformly pressed rectangular patch of half extents a × b:
/// the torsional friction of the patch about its centre is μ F · mean(r) = (2/3) μ F R, so R
/// is 1.5 × the mean distance of the rectangle's points from its centre (R is the radius of
/// the disc of the same torsional capacity). A line (a or b zero) gives 0.75 × its half length.
inline double EquivalentPatchRadius(double a, double b) {
  a = std::abs(a);
  b = std::abs(b);
  double mean_r = 0.0;
  if (a < 1e-9 || b < 1e-9) {
    mean_r = 0.5 * std::max(a, b);
  } else {
    // ∫₀ᵃ∫₀ᵇ √(x²+y²) dy dx = (2abd + a³ ln((b+d)/a) + b³ ln((a+d)/b)) / 6, d = √(a²+b²).
    const double d = std::hypot(a, b);
    const double integral =
        (2.0 * a * b * d + a * a * a * std::log((b + d) / a) + b * b * b * std::log((a + d) / b)) /
        6.0;
    mean_r = integral / (a * b);
  }
  return std::max(kMinPatchRadius, 1.5 * mean_r);
}

/// A unit vector perpendicular to unit `a`, chosen deterministically.
inline Eigen::Vector3d Perpendicular(const Eigen::Vector3d& a) {
  int k = 0;
  a.cwiseAbs().minCoeff(&k);
  return a.cross(Eigen::Vector3d::Unit(k)).normalized();
}

/// SplitMix64: a small generator whose sequence is the same on every platform (the standard
/// distributions are not), so a fixed seed gives the same samples everywhere.
class Rng {
 public:
  explicit Rng(uint64_t seed) : state_(seed) {}
  uint64_t Next() {
    uint64_t z = (state_ += 0x9E3779B97F4A7C15ull);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    return z ^ (z >> 31);
  }
  /// Uniform in [0, 1).
  double Uniform() { return static_cast<double>(Next() >> 11) * 0x1.0p-53; }
  /// Uniform in [0, n), n > 0.
  size_t Index(size_t n) { return static_cast<size_t>(Uniform() * static_cast<double>(n)) % n; }

 private:
  uint64_t state_;
};

}  // namespace cell::grasp::internal
