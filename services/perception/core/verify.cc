#include "services/perception/core/verify.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <optional>

namespace cell::perception::internal {

DepthView MakeDepthView(const RgbdImage& image, const Intrinsics& K, const Eigen::Isometry3d& X_BC,
                        float depth_min, float depth_max) {
  DepthView view;
  view.intrinsics = &K;
  view.X_CB = X_BC.inverse();
  view.width = image.width;
  view.height = image.height;
  view.z.resize(image.depth.size());
  const float nan = std::numeric_limits<float>::quiet_NaN();
  for (size_t i = 0; i < image.depth.size(); ++i) {
    const float d = image.depth[i];
    view.z[i] = (std::isfinite(d) && d > 0.0f && d >= depth_min && d <= depth_max) ? d : nan;
  }
  return view;
}

Verification Verify(const DepthView& view, const Cloud& model_P, const Eigen::Isometry3d& X_BP,
                    float tolerance, float spacing, bool collect_pixels) {
  Verification out;
  const Eigen::Isometry3d X_CP = view.X_CB * X_BP;
  const Eigen::Matrix3d R = X_CP.linear();
  const Eigen::Vector3d t = X_CP.translation();
  // Project the camera-facing model points.
  struct Projected {
    int u, v;
    float z;
  };
  std::vector<Projected> points;
  points.reserve(model_P.size());
  int u0 = view.width, v0 = view.height, u1 = -1, v1 = -1;
  for (size_t i = 0; i < model_P.points.size(); ++i) {
    const Eigen::Vector3d p = R * model_P.points[i].cast<double>() + t;
    const Eigen::Vector3d n = R * model_P.normals[i].cast<double>();
    if (n.dot(p) >= 0.0) continue;  // faces away from the camera (camera at the origin of C)
    const std::optional<Eigen::Vector2d> uv = ProjectToPixel(*view.intrinsics, p);
    if (!uv.has_value()) continue;
    const int cu = static_cast<int>(std::lround(uv->x())),
              cv = static_cast<int>(std::lround(uv->y()));
    if (cu < 0 || cv < 0 || cu >= view.width || cv >= view.height) continue;
    points.push_back({cu, cv, static_cast<float>(p.z())});
    u0 = std::min(u0, cu), u1 = std::max(u1, cu), v0 = std::min(v0, cv), v1 = std::max(v1, cv);
  }
  if (points.empty()) return out;
  // The part hides parts of itself (the plate under the boss, the inside of a bore): a z-buffer
  // of the model's own points, each splatted as a disc of half the sampling distance.
  const int bw = u1 - u0 + 1, bh = v1 - v0 + 1;
  std::vector<float> self(static_cast<size_t>(bw) * bh, std::numeric_limits<float>::infinity());
  const double f = 0.5 * (view.intrinsics->fx + view.intrinsics->fy);
  for (const Projected& p : points) {
    const int r = std::max(1, static_cast<int>(0.5 * spacing * f / p.z));
    for (int y = std::max(v0, p.v - r); y <= std::min(v1, p.v + r); ++y) {
      for (int x = std::max(u0, p.u - r); x <= std::min(u1, p.u + r); ++x) {
        float& z = self[static_cast<size_t>(y - v0) * bw + (x - u0)];
        z = std::min(z, p.z);
      }
    }
  }
  int not_occluded = 0;
  for (const Projected& p : points) {
    const float zm = p.z;
    // Noise grows with range squared (the sensor model); the tolerance follows it.
    const float tol = tolerance + 0.004f * zm * zm;
    if (self[static_cast<size_t>(p.v - v0) * bw + (p.u - u0)] < zm - tol) continue;
    ++out.facing;
    bool any_valid = false, explained = false, all_behind = true;
    int best = -1;
    for (int dv = -1; dv <= 1; ++dv) {
      const int y = p.v + dv;
      if (y < 0 || y >= view.height) continue;
      for (int du = -1; du <= 1; ++du) {
        const int x = p.u + du;
        if (x < 0 || x >= view.width) continue;
        const float zo = view.z[static_cast<size_t>(y) * view.width + x];
        if (!std::isfinite(zo)) continue;
        any_valid = true;
        if (std::fabs(zo - zm) <= tol) {
          explained = true;
          best = y * view.width + x;
        }
        if (zo <= zm + tol) all_behind = false;
      }
    }
    if (!any_valid) {
      ++out.unknown;
      ++not_occluded;
    } else if (explained) {
      ++out.explained;
      ++not_occluded;
      if (collect_pixels) out.explained_pixels.push_back(best);
    } else if (all_behind) {
      ++out.violated;
      ++not_occluded;
    } else {
      ++out.occluded;  // something measured in front of the model point
    }
  }
  const int seen = out.explained + out.violated;
  out.score = seen > 0 ? static_cast<double>(out.explained) / seen : 0.0;
  out.visibility = out.facing > 0 ? static_cast<double>(not_occluded) / out.facing : 0.0;
  const int measured = out.facing - out.unknown;
  out.free_space_violation = measured > 0 ? static_cast<double>(out.violated) / measured : 0.0;
  return out;
}

}  // namespace cell::perception::internal
