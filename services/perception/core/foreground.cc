// BinForeground and BoxForeground: the valid pixels inside the bin's inner volume or a box,
// without flying pixels.
#include <algorithm>
#include <cmath>
#include <limits>

#include "services/perception/core/scene.h"
#include "services/perception/core/scene_internal.h"

namespace cell::perception {
namespace internal {
namespace {

// Separable sliding minimum and maximum over a (2r+1)² window; NaN (holes) ignored.
void WindowMinMax(const std::vector<float>& x, int w, int h, int r, std::vector<float>* lo,
                  std::vector<float>* hi) {
  const float inf = std::numeric_limits<float>::infinity();
  const size_t n = x.size();
  std::vector<float> rlo(n), rhi(n);
  for (int v = 0; v < h; ++v) {
    const float* row = x.data() + static_cast<size_t>(v) * w;
    for (int u = 0; u < w; ++u) {
      float a = inf, b = -inf;
      for (int k = std::max(0, u - r); k <= std::min(w - 1, u + r); ++k) {
        const float value = row[k];
        if (value < a) a = value;  // NaN compares false: ignored
        if (value > b) b = value;
      }
      rlo[static_cast<size_t>(v) * w + u] = a;
      rhi[static_cast<size_t>(v) * w + u] = b;
    }
  }
  lo->assign(n, inf);
  hi->assign(n, -inf);
  for (int v = 0; v < h; ++v) {
    for (int k = std::max(0, v - r); k <= std::min(h - 1, v + r); ++k) {
      const float* a = rlo.data() + static_cast<size_t>(k) * w;
      const float* b = rhi.data() + static_cast<size_t>(k) * w;
      float* out_lo = lo->data() + static_cast<size_t>(v) * w;
      float* out_hi = hi->data() + static_cast<size_t>(v) * w;
      for (int u = 0; u < w; ++u) {
        out_lo[u] = std::min(out_lo[u], a[u]);
        out_hi[u] = std::max(out_hi[u], b[u]);
      }
    }
  }
}

}  // namespace

std::vector<uint8_t> FlyingPixels(const OrganizedCloud& cloud) {
  const int w = cloud.width, h = cloud.height;
  const size_t n = static_cast<size_t>(w) * h;
  std::vector<uint8_t> flying(n, 0);
  if (w < 1 || h < 1 || cloud.points.size() != n || cloud.valid.size() != n) return flying;
  std::vector<float> range(n, std::numeric_limits<float>::quiet_NaN());
  for (size_t i = 0; i < n; ++i) {
    if (cloud.valid[i]) range[i] = (cloud.points[i] - cloud.camera_B).norm();
  }
  std::vector<float> lo, hi;
  WindowMinMax(range, w, h, kFlyingWindow, &lo, &hi);
  for (size_t i = 0; i < n; ++i) {
    const float r = range[i];
    if (!(r == r)) continue;
    const float step = std::max(kFlyingStepMin, kFlyingStepPerMetre * r);
    flying[i] = lo[i] < r - step && hi[i] > r + step;
  }
  return flying;
}

}  // namespace internal

std::vector<uint8_t> BinForeground(const OrganizedCloud& cloud, const BinRegion& bin,
                                   float floor_margin, float wall_margin, float above_rim) {
  const size_t n = cloud.points.size();
  std::vector<uint8_t> mask(n, 0);
  const Eigen::Isometry3f X_bin_B = bin.X_B_bin.inverse().cast<float>();
  const float hx = static_cast<float>(bin.inner_size.x()) * 0.5f - wall_margin;
  const float hy = static_cast<float>(bin.inner_size.y()) * 0.5f - wall_margin;
  const float top = static_cast<float>(bin.inner_size.z()) + above_rim;
  if (!(hx > 0) || !(hy > 0) || cloud.valid.size() != n) return mask;
  const std::vector<uint8_t> flying = internal::FlyingPixels(cloud);
  const bool normals = cloud.normals.size() == n;
  const float band_x = hx - internal::kWallBand, band_y = hy - internal::kWallBand;
  for (size_t i = 0; i < n; ++i) {
    if (!cloud.valid[i] || flying[i]) continue;
    const Eigen::Vector3f p = X_bin_B * cloud.points[i];
    if (!(p.z() > floor_margin && p.z() < top && std::abs(p.x()) < hx && std::abs(p.y()) < hy)) {
      continue;
    }
    // Dented or leaning walls: near a wall and facing away from it, like the wall's face.
    if (normals && (std::abs(p.x()) > band_x || std::abs(p.y()) > band_y)) {
      const Eigen::Vector3f nrm = X_bin_B.linear() * cloud.normals[i];
      if ((std::abs(p.x()) > band_x &&
           -std::copysign(1.0f, p.x()) * nrm.x() > internal::kWallCos) ||
          (std::abs(p.y()) > band_y &&
           -std::copysign(1.0f, p.y()) * nrm.y() > internal::kWallCos)) {
        continue;
      }
    }
    mask[i] = 1;
  }
  return mask;
}

std::vector<uint8_t> BoxForeground(const OrganizedCloud& cloud, const Eigen::Isometry3d& X_B_box,
                                   const Eigen::Vector3d& size) {
  const size_t n = cloud.points.size();
  std::vector<uint8_t> mask(n, 0);
  if (cloud.valid.size() != n) return mask;
  const Eigen::Isometry3f X_box_B = X_B_box.inverse().cast<float>();
  const Eigen::Vector3f half = (0.5 * size).cast<float>();
  const std::vector<uint8_t> flying = internal::FlyingPixels(cloud);
  for (size_t i = 0; i < n; ++i) {
    if (!cloud.valid[i] || flying[i]) continue;
    const Eigen::Vector3f p = (X_box_B * cloud.points[i]).cwiseAbs();
    if (p.x() < half.x() && p.y() < half.y() && p.z() < half.z()) mask[i] = 1;
  }
  return mask;
}

}  // namespace cell::perception
