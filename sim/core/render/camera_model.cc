#include "sim/core/render/camera_model.h"

#include <cmath>
#include <limits>

#include "absl/strings/str_cat.h"

namespace cell::sim {
namespace {

struct Distorted {
  Eigen::Vector2d xy;   // distorted normalized coordinates
  Eigen::Matrix2d jac;  // d(xy) / d(undistorted normalized coordinates)
};

// OpenCV's Brown-Conrady map from undistorted to distorted normalized coordinates.
Distorted Distort(const CameraModel& c, const Eigen::Vector2d& n) {
  const double x = n.x(), y = n.y();
  const double r2 = x * x + y * y;
  const double radial = 1.0 + r2 * (c.k1 + r2 * (c.k2 + r2 * c.k3));
  const double dradial_dr2 = c.k1 + r2 * (2.0 * c.k2 + 3.0 * r2 * c.k3);
  Distorted d;
  d.xy.x() = x * radial + 2.0 * c.p1 * x * y + c.p2 * (r2 + 2.0 * x * x);
  d.xy.y() = y * radial + c.p1 * (r2 + 2.0 * y * y) + 2.0 * c.p2 * x * y;
  // d(r2)/dx = 2x, d(r2)/dy = 2y.
  d.jac(0, 0) = radial + x * dradial_dr2 * 2.0 * x + 2.0 * c.p1 * y + 6.0 * c.p2 * x;
  d.jac(0, 1) = x * dradial_dr2 * 2.0 * y + 2.0 * c.p1 * x + 2.0 * c.p2 * y;
  d.jac(1, 0) = y * dradial_dr2 * 2.0 * x + 2.0 * c.p1 * x + 2.0 * c.p2 * y;
  d.jac(1, 1) = radial + y * dradial_dr2 * 2.0 * y + 6.0 * c.p1 * y + 2.0 * c.p2 * x;
  return d;
}

absl::Status Invalid(const char* field, double value, const char* requirement) {
  return absl::InvalidArgumentError(
      absl::StrCat("camera ", field, " = ", value, " invalid: must be ", requirement));
}

}  // namespace

absl::Status CameraModel::Validate() const {
  if (width < 1 || width > 8192) return Invalid("width", width, "in [1, 8192]");
  if (height < 1 || height > 8192) return Invalid("height", height, "in [1, 8192]");
  if (!(fx > 0.0) || !std::isfinite(fx)) return Invalid("fx", fx, "positive and finite");
  if (!(fy > 0.0) || !std::isfinite(fy)) return Invalid("fy", fy, "positive and finite");
  const std::pair<const char*, double> finite[] = {{"cx", cx}, {"cy", cy}, {"k1", k1}, {"k2", k2},
                                                   {"p1", p1}, {"p2", p2}, {"k3", k3}};
  for (const auto& [name, value] : finite) {
    if (!std::isfinite(value)) return Invalid(name, value, "finite");
  }
  if (!(min_depth >= 0.0) || !std::isfinite(min_depth)) {
    return Invalid("min_depth", min_depth, "finite and >= 0");
  }
  if (!(max_depth > min_depth) || !std::isfinite(max_depth)) {
    return Invalid("max_depth", max_depth,
                   absl::StrCat("finite and > min_depth ", min_depth).c_str());
  }
  return absl::OkStatus();
}

Eigen::Vector2d CameraModel::Project(const Eigen::Vector3d& p_C) const {
  if (!(p_C.z() > 0.0)) return Eigen::Vector2d::Constant(std::numeric_limits<double>::quiet_NaN());
  const Distorted d = Distort(*this, p_C.head<2>() / p_C.z());
  return {fx * d.xy.x() + cx, fy * d.xy.y() + cy};
}

Eigen::Vector3d CameraModel::Ray(double u, double v) const {
  const Eigen::Vector2d target((u - cx) / fx, (v - cy) / fy);
  // Fixed-point start (OpenCV's undistortPoints iteration), then Newton on Distort(n) = target,
  // which converges quadratically where the map is invertible.
  Eigen::Vector2d n = target;
  for (int i = 0; i < 5; ++i) {
    const double x = n.x(), y = n.y();
    const double r2 = x * x + y * y;
    const double radial = 1.0 + r2 * (k1 + r2 * (k2 + r2 * k3));
    const double dx = 2.0 * p1 * x * y + p2 * (r2 + 2.0 * x * x);
    const double dy = p1 * (r2 + 2.0 * y * y) + 2.0 * p2 * x * y;
    if (!(std::abs(radial) > 1e-9)) break;
    n = Eigen::Vector2d((target.x() - dx) / radial, (target.y() - dy) / radial);
  }
  Eigen::Vector2d best = n;
  double best_err = std::numeric_limits<double>::infinity();
  for (int i = 0; i < 20; ++i) {
    const Distorted d = Distort(*this, n);
    const Eigen::Vector2d residual = d.xy - target;
    const double err = residual.norm();
    if (err < best_err) {
      best_err = err;
      best = n;
    }
    if (!(err > 1e-12)) break;
    const Eigen::Matrix2d& J = d.jac;
    const double det = J(0, 0) * J(1, 1) - J(0, 1) * J(1, 0);
    if (!(std::abs(det) > 1e-12)) break;
    n -= Eigen::Vector2d(J(1, 1) * residual.x() - J(0, 1) * residual.y(),
                         J(0, 0) * residual.y() - J(1, 0) * residual.x()) /
         det;
  }
  return Eigen::Vector3d(best.x(), best.y(), 1.0).normalized();
}

}  // namespace cell::sim
