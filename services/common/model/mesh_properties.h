#pragma once
// Properties of closed triangle meshes and primitive shapes: volume, centre of mass and inertia
// (uniform density), bounding box, topology checks (watertight, consistently oriented), and a
// ray cast used for antipodal grasp checks. Units SI.
//
// Thread safety: free functions on values.

#include <optional>

#include "Eigen/Core"
#include "Eigen/Geometry"
#include "services/common/model/shapes.h"

namespace cell::model {

struct MassProperties {
  double volume = 0.0;  ///< m³ (signed: negative for an inward-oriented mesh)
  double mass = 0.0;    ///< kg = volume · density
  Eigen::Vector3d com = Eigen::Vector3d::Zero();
  Eigen::Matrix3d inertia_com = Eigen::Matrix3d::Zero();  ///< kg·m² about the COM, mesh axes
};

/// Mass properties of the solid a closed, outward-oriented mesh encloses (divergence theorem
/// over signed tetrahedra; Eberly, "Polyhedral Mass Properties", 2002). Only positions and
/// triangles are used, so meshes with vertices split along creases work too.
MassProperties ComputeMassProperties(const TriangleMesh& mesh, double density);

/// Exact (analytic) mass properties of a box, cylinder or sphere in its own frame. Meshes are
/// not handled (the result is zero); use ComputeMassProperties on the tessellation.
MassProperties PrimitiveMassProperties(const Shape& shape, double density);

/// Combines placed shapes (X_parent_shape) of one density into the parent frame's properties.
/// Shapes are assumed not to overlap.
MassProperties CombinedMassProperties(const std::vector<PlacedShape>& shapes, double density);

/// Inertia about the COM of a body with properties `p` re-expressed for a total `mass`
/// (density scaled so the mass matches).
MassProperties ScaledToMass(const MassProperties& p, double mass);

struct BoundingBox {
  Eigen::Vector3d min = Eigen::Vector3d::Zero();
  Eigen::Vector3d max = Eigen::Vector3d::Zero();
};
BoundingBox ComputeBoundingBox(const TriangleMesh& mesh);

/// Merges vertices closer than `tolerance` (positions only, normals dropped) and removes
/// degenerate triangles; the result is the mesh's topology.
TriangleMesh WeldVertices(const TriangleMesh& mesh, double tolerance = 1e-7);

struct TopologyReport {
  bool watertight = false;  ///< every edge is shared by exactly two triangles
  bool oriented = false;    ///< and the two traverse it in opposite directions
  int boundary_edges = 0;
  int non_manifold_edges = 0;
  int components = 0;
  int euler_characteristic = 0;  ///< V - E + F, = 2 - 2·genus per closed component
};
/// Topology of the welded mesh (call WeldVertices first for split meshes).
TopologyReport CheckTopology(const TriangleMesh& mesh);

struct RayHit {
  double t = 0.0;  ///< distance along the (unit) ray direction
  int triangle = -1;
  Eigen::Vector3d point = Eigen::Vector3d::Zero();
  Eigen::Vector3d normal = Eigen::Vector3d::Zero();  ///< geometric, unit, from the winding
};
/// Nearest hit of the ray origin + t·direction (t in (0, max_t]) with the mesh (both faces),
/// brute force (Möller-Trumbore). `direction` must be unit length.
std::optional<RayHit> CastRay(const TriangleMesh& mesh, const Eigen::Vector3d& origin,
                              const Eigen::Vector3d& direction, double max_t);

}  // namespace cell::model
