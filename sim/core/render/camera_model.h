#pragma once
// Pinhole camera with Brown-Conrady distortion (OpenCV's model: k1, k2, p1, p2, k3), in the
// optical frame convention: z forward, x right, y down. Pixel (u, v) = (column, row), centre
// of the top-left pixel at (0, 0).
//
// Thread safety: plain value.

#include "Eigen/Core"
#include "absl/status/status.h"

namespace cell::sim {

struct CameraModel {
  int width = 640;
  int height = 480;
  double fx = 0.0, fy = 0.0, cx = 0.0, cy = 0.0;  ///< px
  double k1 = 0.0, k2 = 0.0, p1 = 0.0, p2 = 0.0, k3 = 0.0;
  double min_depth = 0.15;  ///< m, nearer returns no depth
  double max_depth = 3.0;   ///< m, farther returns no depth

  /// OK when width and height are in [1, 8192], fx and fy positive, every field finite and
  /// 0 <= min_depth < max_depth; otherwise INVALID_ARGUMENT naming the field and its value.
  absl::Status Validate() const;

  /// Projects a point in the optical frame (z > 0) to distorted pixel coordinates; NaN when
  /// z <= 0.
  Eigen::Vector2d Project(const Eigen::Vector3d& p_C) const;
  /// Unit ray in the optical frame through distorted pixel (u, v) (iterative undistortion:
  /// fixed-point start, then Newton steps on the distortion map, to < 1e-12 normalized units).
  Eigen::Vector3d Ray(double u, double v) const;
};

}  // namespace cell::sim
