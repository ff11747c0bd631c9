#pragma once
// Internal: turning model shapes into Bullet collision shapes, and Eigen <-> Bullet conversions.
// Shapes are owned by a ShapeStore that lives as long as the world using them.
// Thread safety: not thread-safe.

#include <memory>
#include <string>
#include <vector>

#include "Eigen/Core"
#include "Eigen/Geometry"
#include "absl/status/statusor.h"
#include "btBulletCollisionCommon.h"
#include "services/common/model/shapes.h"

namespace cell::sim::internal {

/// Collision margin of every convex shape (Bullet's default 4 cm would round off a bracket).
inline constexpr double kShapeMargin = 0.001;  // m

inline btVector3 ToBt(const Eigen::Vector3d& v) { return btVector3(v.x(), v.y(), v.z()); }
inline Eigen::Vector3d ToEigen(const btVector3& v) { return Eigen::Vector3d(v.x(), v.y(), v.z()); }
inline btMatrix3x3 ToBt(const Eigen::Matrix3d& R) {
  return btMatrix3x3(R(0, 0), R(0, 1), R(0, 2), R(1, 0), R(1, 1), R(1, 2), R(2, 0), R(2, 1),
                     R(2, 2));
}
inline Eigen::Matrix3d ToEigen(const btMatrix3x3& R) {
  Eigen::Matrix3d out;
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) out(r, c) = R[r][c];
  }
  return out;
}
inline btTransform ToBt(const Eigen::Isometry3d& X) {
  return btTransform(ToBt(Eigen::Matrix3d(X.linear())), ToBt(Eigen::Vector3d(X.translation())));
}
inline Eigen::Isometry3d ToEigen(const btTransform& X) {
  Eigen::Isometry3d out = Eigen::Isometry3d::Identity();
  out.linear() = ToEigen(X.getBasis());
  out.translation() = ToEigen(X.getOrigin());
  return out;
}

/// Owns Bullet shapes and the mesh data behind them.
class ShapeStore {
 public:
  ShapeStore() = default;
  ShapeStore(const ShapeStore&) = delete;
  ShapeStore& operator=(const ShapeStore&) = delete;
  ~ShapeStore();

  /// A convex shape for a moving body: box, cylinder (axis z), sphere, or the convex hull of a
  /// mesh. INVALID_ARGUMENT (naming `what`) for non-positive sizes or an unreadable mesh.
  absl::StatusOr<btCollisionShape*> MakeConvex(const model::Shape& shape, const std::string& what);

  /// Like MakeConvex, but a mesh becomes a (static-only) BVH triangle mesh.
  absl::StatusOr<btCollisionShape*> MakeStatic(const model::Shape& shape, const std::string& what);

  /// A compound of `shapes`, each placed at X_frame_parent * X_parent_shape. Never empty-checked:
  /// an empty list gives an empty compound.
  absl::StatusOr<btCompoundShape*> MakeCompound(const std::vector<model::PlacedShape>& shapes,
                                                const Eigen::Isometry3d& X_frame_parent,
                                                bool is_static, const std::string& what);

  /// Takes ownership of a shape made elsewhere.
  btCollisionShape* Adopt(std::unique_ptr<btCollisionShape> shape);

 private:
  std::vector<std::unique_ptr<btCollisionShape>> shapes_;
  std::vector<std::unique_ptr<btTriangleMesh>> meshes_;
};

/// Radius of the largest sphere centred in the smallest primitive of `shapes`: the swept-sphere
/// radius for continuous collision detection. 0 when there is no shape.
double SmallestHalfExtent(const std::vector<model::PlacedShape>& shapes);

}  // namespace cell::sim::internal
