// DepthToCloud: back-projection of a depth image through Brown-Conrady intrinsics, and normals
// from the pixel grid.
#include <algorithm>
#include <cmath>
#include <limits>

#include "absl/status/status.h"
#include "absl/strings/str_cat.h"
#include "services/perception/core/scene.h"
#include "services/perception/core/scene_internal.h"

namespace cell::perception {
namespace internal {
namespace {

constexpr float kNaN = std::numeric_limits<float>::quiet_NaN();

struct Coefficients {
  double k1 = 0, k2 = 0, p1 = 0, p2 = 0, k3 = 0;
};

// OpenCV's map from undistorted to distorted normalized coordinates, with its Jacobian.
void Distort(const Coefficients& c, double x, double y, double* dx, double* dy, double j[4]) {
  const double r2 = x * x + y * y;
  const double radial = 1.0 + r2 * (c.k1 + r2 * (c.k2 + r2 * c.k3));
  const double dradial = c.k1 + r2 * (2.0 * c.k2 + 3.0 * r2 * c.k3);  // d radial / d r2
  *dx = x * radial + 2.0 * c.p1 * x * y + c.p2 * (r2 + 2.0 * x * x);
  *dy = y * radial + c.p1 * (r2 + 2.0 * y * y) + 2.0 * c.p2 * x * y;
  j[0] = radial + 2.0 * x * x * dradial + 2.0 * c.p1 * y + 6.0 * c.p2 * x;
  j[1] = 2.0 * x * y * dradial + 2.0 * c.p1 * x + 2.0 * c.p2 * y;
  j[2] = j[1];
  j[3] = radial + 2.0 * y * y * dradial + 6.0 * c.p1 * y + 2.0 * c.p2 * x;
}

// Undistorted normalized coordinates of the distorted normalized point (tx, ty): fixed-point
// start (OpenCV's undistortPoints), then Newton steps on the distortion map.
Eigen::Vector2d Undistort(const Coefficients& c, double tx, double ty) {
  double x = tx, y = ty;
  for (int i = 0; i < 4; ++i) {
    const double r2 = x * x + y * y;
    const double radial = 1.0 + r2 * (c.k1 + r2 * (c.k2 + r2 * c.k3));
    if (!(std::abs(radial) > 1e-9)) break;
    const double ddx = 2.0 * c.p1 * x * y + c.p2 * (r2 + 2.0 * x * x);
    const double ddy = c.p1 * (r2 + 2.0 * y * y) + 2.0 * c.p2 * x * y;
    x = (tx - ddx) / radial;
    y = (ty - ddy) / radial;
  }
  for (int i = 0; i < 8; ++i) {
    double dx, dy, j[4];
    Distort(c, x, y, &dx, &dy, j);
    const double rx = dx - tx, ry = dy - ty;
    if (!(std::abs(rx) + std::abs(ry) > 1e-13)) break;
    const double det = j[0] * j[3] - j[1] * j[2];
    if (!(std::abs(det) > 1e-12)) break;
    x -= (j[3] * rx - j[1] * ry) / det;
    y -= (j[0] * ry - j[2] * rx) / det;
  }
  return {x, y};
}

}  // namespace

RayGrid::RayGrid(const Intrinsics& k) : k_(k) {
  if (k.distortion.size() == 5) {
    for (double d : k.distortion) distorted_ = distorted_ || d != 0.0;
  }
  if (!distorted_) return;
  const Coefficients c{k.distortion[0], k.distortion[1], k.distortion[2], k.distortion[3],
                       k.distortion[4]};
  gw_ = (k.width - 1 + kStep - 1) / kStep + 1;
  gh_ = (k.height - 1 + kStep - 1) / kStep + 1;
  grid_x_.resize(static_cast<size_t>(gw_) * gh_);
  grid_y_.resize(grid_x_.size());
  for (int gv = 0; gv < gh_; ++gv) {
    for (int gu = 0; gu < gw_; ++gu) {
      const Eigen::Vector2d n = Undistort(c, (NodeU(gu) - k.cx) / k.fx, (NodeV(gv) - k.cy) / k.fy);
      grid_x_[static_cast<size_t>(gv) * gw_ + gu] = n.x();
      grid_y_[static_cast<size_t>(gv) * gw_ + gu] = n.y();
    }
  }
}

void RayGrid::Row(int v, float* xn, float* yn) const {
  const int w = k_.width;
  if (!distorted_) {
    const float y = static_cast<float>((v - k_.cy) / k_.fy);
    const float ifx = static_cast<float>(1.0 / k_.fx), cx = static_cast<float>(k_.cx);
    for (int u = 0; u < w; ++u) {
      xn[u] = (static_cast<float>(u) - cx) * ifx;
      yn[u] = y;
    }
    return;
  }
  // The node rows above and below interpolated vertically, then linear steps along u.
  const int gv = std::min(v / kStep, std::max(gh_ - 2, 0));
  const int gv1 = std::min(gv + 1, gh_ - 1);
  const int v0 = NodeV(gv), v1 = NodeV(gv1);
  const double b = v1 > v0 ? static_cast<double>(v - v0) / (v1 - v0) : 0.0;
  const double* x0 = grid_x_.data() + static_cast<size_t>(gv) * gw_;
  const double* x1 = grid_x_.data() + static_cast<size_t>(gv1) * gw_;
  const double* y0 = grid_y_.data() + static_cast<size_t>(gv) * gw_;
  const double* y1 = grid_y_.data() + static_cast<size_t>(gv1) * gw_;
  if (gw_ == 1) {
    xn[0] = static_cast<float>((1 - b) * x0[0] + b * x1[0]);
    yn[0] = static_cast<float>((1 - b) * y0[0] + b * y1[0]);
    return;
  }
  for (int g = 0; g + 1 < gw_; ++g) {
    const int u0 = NodeU(g), u1 = NodeU(g + 1);
    const double ax = (1 - b) * x0[g] + b * x1[g], bx = (1 - b) * x0[g + 1] + b * x1[g + 1];
    const double ay = (1 - b) * y0[g] + b * y1[g], by = (1 - b) * y0[g + 1] + b * y1[g + 1];
    const double span = 1.0 / (u1 - u0);
    const float sx = static_cast<float>((bx - ax) * span),
                sy = static_cast<float>((by - ay) * span);
    const int end = g + 2 == gw_ ? u1 : u1 - 1;  // the last segment ends inclusive
    for (int u = u0; u <= end; ++u) {
      const float a = static_cast<float>(u - u0);
      xn[u] = static_cast<float>(ax) + a * sx;
      yn[u] = static_cast<float>(ay) + a * sy;
    }
  }
}

}  // namespace internal

namespace {

constexpr float kNaN = std::numeric_limits<float>::quiet_NaN();

absl::Status CheckInputs(const RgbdImage& image, const Intrinsics& k, float depth_min,
                         float depth_max, int normal_window, float max_depth_jump) {
  if (k.width < 1 || k.height < 1) {
    return absl::InvalidArgumentError(
        absl::StrCat("intrinsics size ", k.width, "x", k.height, " must be positive"));
  }
  if (!(k.fx > 0) || !(k.fy > 0) || !std::isfinite(k.fx) || !std::isfinite(k.fy) ||
      !std::isfinite(k.cx) || !std::isfinite(k.cy)) {
    return absl::InvalidArgumentError(absl::StrCat("intrinsics fx, fy, cx, cy = ", k.fx, ", ", k.fy,
                                                   ", ", k.cx, ", ", k.cy,
                                                   ": focal lengths must be positive, all finite"));
  }
  if (!k.distortion.empty() && k.distortion.size() != 5) {
    return absl::InvalidArgumentError(absl::StrCat(
        "intrinsics distortion has ", k.distortion.size(), " coefficients; expected 0 or 5"));
  }
  for (double d : k.distortion) {
    if (!std::isfinite(d)) return absl::InvalidArgumentError("intrinsics distortion not finite");
  }
  if (image.width != k.width || image.height != k.height) {
    return absl::InvalidArgumentError(absl::StrCat("intrinsics size ", k.width, "x", k.height,
                                                   " differs from the image size ", image.width,
                                                   "x", image.height));
  }
  const size_t n = static_cast<size_t>(k.width) * k.height;
  if (image.depth.size() != n) {
    return absl::InvalidArgumentError(
        absl::StrCat("depth has ", image.depth.size(), " values; expected width x height = ", n));
  }
  if (!image.rgb.empty() && image.rgb.size() != 3 * n) {
    return absl::InvalidArgumentError(
        absl::StrCat("rgb has ", image.rgb.size(), " bytes; expected 0 or 3 x ", n));
  }
  if (!(depth_min >= 0) || !(depth_max > depth_min) || !std::isfinite(depth_max)) {
    return absl::InvalidArgumentError(absl::StrCat("depth range [", depth_min, ", ", depth_max,
                                                   "] must satisfy 0 <= min < max, finite"));
  }
  if (normal_window < 1 || normal_window > 32) {
    return absl::InvalidArgumentError(
        absl::StrCat("normal_window ", normal_window, " must be in [1, 32]"));
  }
  if (!(max_depth_jump > 0) || !std::isfinite(max_depth_jump)) {
    return absl::InvalidArgumentError(
        absl::StrCat("max_depth_jump ", max_depth_jump, " must be positive"));
  }
  return absl::OkStatus();
}

}  // namespace

absl::StatusOr<OrganizedCloud> DepthToCloud(const RgbdImage& image, const Intrinsics& intrinsics,
                                            const Eigen::Isometry3d& X_BC, float depth_min,
                                            float depth_max, int normal_window,
                                            float max_depth_jump) {
  if (absl::Status s =
          CheckInputs(image, intrinsics, depth_min, depth_max, normal_window, max_depth_jump);
      !s.ok()) {
    return s;
  }
  if (!X_BC.matrix().allFinite()) return absl::InvalidArgumentError("X_BC is not finite");
  const int w = image.width, h = image.height;
  const size_t n = static_cast<size_t>(w) * h;
  const internal::RayGrid rays(intrinsics);

  OrganizedCloud out;
  out.width = w;
  out.height = h;
  out.points.resize(n);  // every element written below (Eigen leaves them uninitialized)
  out.normals.resize(n);
  out.valid.assign(n, 0);
  out.camera_B = X_BC.translation().cast<float>();
  out.focal_px = static_cast<float>(0.5 * (intrinsics.fx + intrinsics.fy));
  const Eigen::Matrix3f R = X_BC.linear().cast<float>();
  const Eigen::Vector3f t = X_BC.translation().cast<float>();
  // Depth along z per pixel (NaN for holes), kept for the jump tests of the normals.
  std::vector<float> z(n);
  int count = 0;
  const Eigen::Vector3f nan3 = Eigen::Vector3f::Constant(kNaN);
  std::vector<float> xn(w), yn(w);
  for (int v = 0; v < h; ++v) {
    rays.Row(v, xn.data(), yn.data());
    const size_t row = static_cast<size_t>(v) * w;
    for (int u = 0; u < w; ++u) {
      const size_t i = row + u;
      const float d = image.depth[i];
      if (!(d >= depth_min && d <= depth_max) || d == 0.0f) {
        z[i] = kNaN;
        out.points[i] = nan3;
        continue;
      }
      z[i] = d;
      out.points[i] = R * Eigen::Vector3f(xn[u] * d, yn[u] * d, d) + t;
      out.valid[i] = 1;
      ++count;
    }
  }
  out.valid_count = count;

  // Normals: central differences at `normal_window` pixels along u and v (one-sided, then
  // smaller windows where a neighbour is missing or across a depth jump), crossed.
  const float jump_per_px = max_depth_jump / static_cast<float>(normal_window);
  const float* zs = z.data();
  const Eigen::Vector3f* ps = out.points.data();
  // Difference vector along one image axis (stride 1 or w) at pixel i, or false.
  auto axis = [&](size_t i, int coord, int extent, size_t stride, float zi,
                  Eigen::Vector3f* d) -> bool {
    const float limit = jump_per_px * std::max(zi, 0.25f);
    for (int win = normal_window; win >= 1; --win) {
      const float tol = limit * static_cast<float>(win);
      const bool has_p = coord + win < extent && std::abs(zs[i + win * stride] - zi) <= tol;
      const bool has_m = coord - win >= 0 && std::abs(zs[i - win * stride] - zi) <= tol;
      if (has_p && has_m) {
        *d = ps[i + win * stride] - ps[i - win * stride];
      } else if (has_p) {
        *d = ps[i + win * stride] - ps[i];
      } else if (has_m) {
        *d = ps[i] - ps[i - win * stride];
      } else {
        continue;
      }
      return true;
    }
    return false;
  };
  const Eigen::Vector3f cam = out.camera_B;
  for (int v = 0; v < h; ++v) {
    for (int u = 0; u < w; ++u) {
      const size_t i = static_cast<size_t>(v) * w + u;
      out.normals[i] = nan3;
      const float zi = zs[i];
      if (!(zi == zi)) continue;
      Eigen::Vector3f du, dv;
      const float tol = jump_per_px * normal_window * std::max(zi, 0.25f);
      const size_t W = static_cast<size_t>(normal_window), Wv = W * static_cast<size_t>(w);
      if (u >= normal_window && u + normal_window < w && v >= normal_window &&
          v + normal_window < h && std::abs(zs[i + W] - zi) <= tol &&
          std::abs(zs[i - W] - zi) <= tol && std::abs(zs[i + Wv] - zi) <= tol &&
          std::abs(zs[i - Wv] - zi) <= tol) {
        du = ps[i + W] - ps[i - W];  // the common case: full central differences
        dv = ps[i + Wv] - ps[i - Wv];
      } else if (!axis(i, u, w, 1, zi, &du) || !axis(i, v, h, static_cast<size_t>(w), zi, &dv)) {
        continue;
      }
      Eigen::Vector3f nrm = du.cross(dv);
      const float len2 = nrm.squaredNorm();
      if (!(len2 > 1e-24f)) continue;
      nrm *= 1.0f / std::sqrt(len2);
      if (nrm.dot(cam - ps[i]) < 0) nrm = -nrm;
      out.normals[i] = nrm;
    }
  }
  return out;
}

std::optional<Eigen::Vector2d> ProjectToPixel(const Intrinsics& K, const Eigen::Vector3d& p_C,
                                              double min_z) {
  if (!(p_C.z() > min_z) || !p_C.allFinite()) return std::nullopt;
  double x = p_C.x() / p_C.z(), y = p_C.y() / p_C.z();
  if (K.distortion.size() == 5) {
    const internal::Coefficients c{K.distortion[0], K.distortion[1], K.distortion[2],
                                   K.distortion[3], K.distortion[4]};
    double xd, yd, j[4];
    internal::Distort(c, x, y, &xd, &yd, j);
    x = xd;
    y = yd;
  }
  return Eigen::Vector2d(K.fx * x + K.cx, K.fy * y + K.cy);
}

}  // namespace cell::perception
