#pragma once
// Internal to the collision checker: the bodies it moves (robot links and attached bodies),
// the obstacle primitives it culls against (obstacle shapes and occupancy voxels), exact
// point-to-primitive distances, and a static AABB tree over the primitives.
//
// Frames: primitives in the base frame; body spheres in the body frame. Units: metres.
// Thread safety: immutable after the checker is built.

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <string>
#include <vector>

#include "Eigen/Core"
#include "Eigen/Geometry"
#include "fcl/geometry/collision_geometry.h"
#include "services/motion/core/collision_geometry.h"

namespace cell::motion::internal {

/// A body the robot carries through the check: a robot link or an attached body.
struct CheckBody {
  std::string name;
  int link = -1;  ///< index of the link pose that moves it
  bool is_link = true;
  bool offset = false;  ///< X_link_body is not the identity
  Eigen::Isometry3d X_link_body = Eigen::Isometry3d::Identity();
  const BodyGeometry* geometry = nullptr;
  int sphere_begin = 0, sphere_end = 0;  ///< range in the checker's sphere arrays (the
                                         ///< spheres' patch ranges follow)
  /// Shape reference points in the body frame (a point of each shape) for containment tests.
  std::vector<Eigen::Vector3d> ref_points;
  bool has_solid = false;       ///< some shape is a solid primitive
  bool primitive_only = false;  ///< every shape is a primitive (cheap for FCL)
  /// Per shape, a bounding sphere in the body frame.
  std::vector<Eigen::Vector3d> shape_centre;
  std::vector<double> shape_radius;
};

enum class PrimKind : uint8_t { kBox, kCylinder, kSphere };

/// An obstacle shape (or occupancy voxel) as a culling primitive plus its FCL geometry.
struct CheckPrim {
  PrimKind kind = PrimKind::kBox;
  bool mesh = false;            ///< culled by its box; exact geometry is a BVH
  Eigen::Matrix3d R_base_cull;  ///< culling frame (for a mesh: its bounding box's centre)
  Eigen::Vector3d p_base_cull;
  Eigen::Vector3d half;  ///< box half extents; cylinder (r, r, half length); sphere (r, r, r)
  Eigen::Isometry3d X_base_shape = Eigen::Isometry3d::Identity();  ///< FCL pose
  const fcl::CollisionGeometryd* fcl = nullptr;
  const fcl::CollisionGeometryd* fcl_padded = nullptr;  ///< null for meshes (distance instead)
  Eigen::Vector3d ref_point = Eigen::Vector3d::Zero();  ///< a point of the shape, base frame
  int obstacle = 0;                                     ///< name index; occupancy is last
  Eigen::AlignedBox3d box;                              ///< base-frame AABB
};

/// Squared distance from a point (base frame) to the culling primitive, 0 inside.
inline double Distance2(const CheckPrim& p, double x, double y, double z) {
  const double dx = x - p.p_base_cull[0], dy = y - p.p_base_cull[1], dz = z - p.p_base_cull[2];
  if (p.kind == PrimKind::kSphere) {
    const double d = std::sqrt(dx * dx + dy * dy + dz * dz) - p.half[0];
    return d > 0 ? d * d : 0.0;
  }
  const Eigen::Matrix3d& R = p.R_base_cull;
  const double lx = R(0, 0) * dx + R(1, 0) * dy + R(2, 0) * dz;
  const double ly = R(0, 1) * dx + R(1, 1) * dy + R(2, 1) * dz;
  const double lz = R(0, 2) * dx + R(1, 2) * dy + R(2, 2) * dz;
  if (p.kind == PrimKind::kBox) {
    const double qx = std::max(std::abs(lx) - p.half[0], 0.0);
    const double qy = std::max(std::abs(ly) - p.half[1], 0.0);
    const double qz = std::max(std::abs(lz) - p.half[2], 0.0);
    return qx * qx + qy * qy + qz * qz;
  }
  const double qr = std::max(std::sqrt(lx * lx + ly * ly) - p.half[0], 0.0);
  const double qz = std::max(std::abs(lz) - p.half[2], 0.0);
  return qr * qr + qz * qz;
}

/// Whether two oriented boxes (axes as matrix columns, centres, half extents; same frame)
/// overlap, by the separating-axis test of Gottschalk et al. (OBBTree, 1996) as written in
/// Ericson, Real-Time Collision Detection 4.4.1. Conservative: reports overlap unless an axis
/// separates them by more than 1e-9 m; near-parallel edges cannot fake a separation.
inline bool BoxesOverlap(const Eigen::Matrix3d& Ra, const Eigen::Vector3d& ca,
                         const Eigen::Vector3d& a, const Eigen::Matrix3d& Rb,
                         const Eigen::Vector3d& cb, const Eigen::Vector3d& b) {
  constexpr double kEps = 1e-9;
  const Eigen::Matrix3d R = Ra.transpose() * Rb;  // b's axes in a's frame
  const Eigen::Vector3d t = Ra.transpose() * (cb - ca);
  Eigen::Matrix3d A;
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) A(i, j) = std::abs(R(i, j)) + 1e-12;
  }
  for (int i = 0; i < 3; ++i) {
    if (std::abs(t[i]) > a[i] + b.dot(A.row(i)) + kEps) return false;
  }
  for (int j = 0; j < 3; ++j) {
    if (std::abs(t.dot(R.col(j))) > a.dot(A.col(j)) + b[j] + kEps) return false;
  }
  for (int i = 0; i < 3; ++i) {
    const int i1 = (i + 1) % 3, i2 = (i + 2) % 3;
    for (int j = 0; j < 3; ++j) {
      const int j1 = (j + 1) % 3, j2 = (j + 2) % 3;
      const double ra = a[i1] * A(i2, j) + a[i2] * A(i1, j);
      const double rb = b[j1] * A(i, j2) + b[j2] * A(i, j1);
      if (std::abs(t[i2] * R(i1, j) - t[i1] * R(i2, j)) > ra + rb + kEps) return false;
    }
  }
  return true;
}

/// Static AABB tree over boxes (median split on the longest axis, small leaves).
class AabbTree {
 public:
  void Build(const std::vector<Eigen::AlignedBox3d>& boxes);

  /// Calls visit(i) for every item whose box is within `radius` of `c`, until visit returns
  /// true (then returns true).
  template <typename Visit>
  bool Query(const Eigen::Vector3d& c, double radius, Visit&& visit) const {
    if (nodes_.empty()) return false;
    int stack[kMaxDepth + 2];
    int top = 0;
    stack[top++] = 0;
    const double r2 = radius * radius;
    while (top > 0) {
      const Node& n = nodes_[stack[--top]];
      const Eigen::Vector3d q = (n.box.min() - c).cwiseMax(c - n.box.max()).cwiseMax(0.0);
      if (q.squaredNorm() > r2) continue;
      if (n.count > 0) {
        for (int k = n.first; k < n.first + n.count; ++k) {
          if (visit(items_[k])) return true;
        }
      } else {
        stack[top++] = n.left;
        stack[top++] = n.right;
      }
    }
    return false;
  }

 private:
  struct Node {
    Eigen::AlignedBox3d box;
    int left = -1, right = -1;  ///< children of an inner node
    int first = 0, count = 0;   ///< items of a leaf (count 0 for inner nodes)
  };
  static constexpr int kLeafSize = 4;
  static constexpr int kMaxDepth = 48;  // the query stack holds kMaxDepth + 2 entries
  int BuildRange(const std::vector<Eigen::AlignedBox3d>& boxes, int begin, int end, int depth);

  std::vector<Node> nodes_;
  std::vector<int> items_;
};

}  // namespace cell::motion::internal
