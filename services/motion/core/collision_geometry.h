#pragma once
// Internal to the collision module: the geometry of one rigid body (a robot link, an attached
// body) as the checkers use it: FCL geometry per shape for the exact narrow phase, the shape's
// triangles for sphere covering, and the conservative sphere cover with its bounding sphere.
//
// Frames: shapes are placed in the body's frame (X_body_shape). Units: metres.
// Thread safety: immutable after construction; FCL geometry is shared read-only.

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "Eigen/Core"
#include "Eigen/Geometry"
#include "absl/status/statusor.h"
#include "fcl/geometry/collision_geometry.h"
#include "services/common/model/shapes.h"
#include "services/motion/core/sphere_cover.h"

namespace cell::motion::internal {

/// One collision shape of a body, ready for FCL.
struct ShapeGeometry {
  model::Shape shape;
  Eigen::Isometry3d X_body_shape = Eigen::Isometry3d::Identity();
  /// fcl::Box/Cylinder/Sphere for primitives, fcl::BVHModel<OBBRSSd> for meshes. Shared
  /// because FCL's own objects hold geometry by shared_ptr.
  std::shared_ptr<const fcl::CollisionGeometryd> fcl;
  /// Mesh triangles in the shape frame (scaled); empty for primitives.
  model::TriangleMesh mesh;
  /// Local box bounding the shape (centre, half extents) in the shape frame.
  Eigen::Vector3d box_centre = Eigen::Vector3d::Zero();
  Eigen::Vector3d box_half = Eigen::Vector3d::Zero();
};

/// A rigid body's geometry: shapes, sphere cover, bounding sphere (all in the body frame).
struct BodyGeometry {
  std::vector<ShapeGeometry> shapes;
  SphereCover cover;
  Eigen::Vector3d bound_centre = Eigen::Vector3d::Zero();
  double bound_radius = 0.0;  ///< contains every cover sphere; 0 for a body without shapes
  /// max over cover spheres of |centre| + radius: how far the body reaches from its origin.
  double reach = 0.0;
  bool empty() const { return shapes.empty(); }
};

/// FCL geometry for a shape, `inflate` >= 0 added on every side of a primitive (box sides
/// + 2·inflate, cylinder radius + inflate and length + 2·inflate, sphere radius + inflate: each
/// contains the shape's inflate-neighbourhood). Meshes are never inflated (`mesh` gives the
/// triangles). INVALID_ARGUMENT naming `what` for non-positive sizes or unreadable meshes.
absl::StatusOr<std::shared_ptr<const fcl::CollisionGeometryd>> MakeFclGeometry(
    const model::Shape& shape, const model::TriangleMesh& mesh, double inflate,
    const std::string& what);

/// Loads the triangles of a mesh shape (scaled) and the FCL geometry; computes the local box.
absl::StatusOr<ShapeGeometry> MakeShapeGeometry(const model::PlacedShape& placed,
                                                const std::string& what);

/// Builds a body: its shapes and their sphere cover.
absl::StatusOr<BodyGeometry> MakeBodyGeometry(const std::vector<model::PlacedShape>& shapes,
                                              const SphereCoverOptions& options,
                                              const std::string& what);

/// fcl::collide of two placed geometries: true when in contact.
bool Collide(const fcl::CollisionGeometryd* a, const Eigen::Isometry3d& X_base_a,
             const fcl::CollisionGeometryd* b, const Eigen::Isometry3d& X_base_b);
/// The deepest penetration FCL reports for a colliding pair (0 when it reports none).
double Penetration(const fcl::CollisionGeometryd* a, const Eigen::Isometry3d& X_base_a,
                   const fcl::CollisionGeometryd* b, const Eigen::Isometry3d& X_base_b);
/// fcl::distance when apart, minus FCL's penetration depth in contact.
double SignedDistance(const fcl::CollisionGeometryd* a, const Eigen::Isometry3d& X_base_a,
                      const fcl::CollisionGeometryd* b, const Eigen::Isometry3d& X_base_b);

/// True when `p_shape` (shape frame) is inside a solid primitive (box, cylinder, sphere).
/// Always false for meshes (FCL treats them as surfaces).
bool InsidePrimitive(const model::Shape& shape, const Eigen::Vector3d& p_shape);

}  // namespace cell::motion::internal
