#pragma once
// Private helpers of the scene module (cell::perception::internal), shared by its .cc files and
// tests.

#include <algorithm>
#include <cstdint>
#include <vector>

#include "Eigen/Core"
#include "services/perception/core/scene.h"

namespace cell::perception::internal {

/// Undistorted normalized coordinates (x/z, y/z in the optical frame) of the pixel centres,
/// row by row: exact iterative undistortion (fixed-point start, Newton steps) on a grid of
/// nodes every 8 px (and the last row and column), bilinear in between; the plain pinhole
/// inverse without distortion. The distortion map is smooth: the interpolation error is below
/// 1e-3 px for the lenses of the cell. `k` must be valid (positive focal lengths, 0 or 5
/// coefficients). Construction costs ~5,000 undistortions for 640x480.
class RayGrid {
 public:
  explicit RayGrid(const Intrinsics& k);
  /// Writes `width` values to each of xn and yn for pixel row v.
  void Row(int v, float* xn, float* yn) const;

 private:
  static constexpr int kStep = 8;
  int NodeU(int g) const { return std::min(g * kStep, k_.width - 1); }
  int NodeV(int g) const { return std::min(g * kStep, k_.height - 1); }
  Intrinsics k_;
  bool distorted_ = false;
  int gw_ = 0, gh_ = 0;
  std::vector<double> grid_x_, grid_y_;
};

/// Flying pixels (depth mixed between the two sides of a depth edge): valid pixels with, within
/// kFlyingWindow pixels, both a point nearer and a point farther than `step` = max(8 mm, 1.6 % of
/// the range) along the ray. A point on a surface, even a steep one, has no such pair unless
/// the surface is narrower than the window (an edge-on wall a few pixels wide).
constexpr int kFlyingWindow = 3;
constexpr float kFlyingStepMin = 0.008f;
constexpr float kFlyingStepPerMetre = 0.016f;
std::vector<uint8_t> FlyingPixels(const OrganizedCloud& cloud);

/// BinForeground treats a point within kWallBand of an inner wall whose normal faces away from
/// that wall (cosine above kWallCos) as wall: dents and inward-leaning wall segments.
constexpr float kWallBand = 0.03f;
constexpr float kWallCos = 0.8f;

}  // namespace cell::perception::internal
