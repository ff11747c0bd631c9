#pragma once
// Internal to the sphere cover: small surface elements of shapes, each inside the convex hull
// of a few known points, in two levels (coarse elements for clustering, each cut into fine
// elements for tight balls); points inside the body behind each element (the middle of the
// inward ray through it, an approximation of the medial axis used for clustering); the
// minimum enclosing ball of a point set; and the distance from a point to a shape's surface.
//
// Frames: body frame (shapes placed by X_body_shape). Units: metres.
// Thread safety: pure functions.

#include <array>
#include <cstdint>
#include <vector>

#include "Eigen/Core"
#include "Eigen/Geometry"
#include "services/common/model/shapes.h"

namespace cell::motion::internal {

/// Elements of a surface: element e lies inside the convex hull of
/// hull[begin[e]] .. hull[begin[e + 1] - 1].
struct SurfaceElements {
  std::vector<Eigen::Vector3d> hull;
  std::vector<int> begin = {0};
  std::vector<Eigen::Vector3d> centroid;
  std::vector<Eigen::Vector3d> normal;  ///< outward unit normal (meshes: by winding)
  std::vector<double> area;
  std::vector<int> shape;   ///< index of the shape the element belongs to
  std::vector<int> parent;  ///< fine elements: index of their coarse element

  int size() const { return static_cast<int>(centroid.size()); }
  void Add(const Eigen::Vector3d* points, int n, const Eigen::Vector3d& outward,
           double element_area, int shape_index, int parent_index);
};

/// Appends the elements of one shape's surface: coarse elements with edges of about
/// `coarse_size`, each cut into fine elements of about `fine_size` (fine.parent indexes
/// `coarse`). Spheres are not cut (the cover uses the sphere itself). `mesh` is used for meshes.
void AppendElements(const model::PlacedShape& placed, const model::TriangleMesh& mesh,
                    int shape_index, double coarse_size, double fine_size, SurfaceElements* coarse,
                    SurfaceElements* fine);

using Triangle = std::array<Eigen::Vector3d, 3>;
/// Triangles of a shape in the body frame (primitives tessellated) for ray casting.
void AppendTriangles(const model::PlacedShape& placed, const model::TriangleMesh& mesh,
                     std::vector<Triangle>* out);
/// Per element: the midpoint of the segment from its centroid inward (against its normal) to
/// where that ray leaves the body; the centroid when the ray leaves nowhere (open meshes).
std::vector<Eigen::Vector3d> InnerPoints(const SurfaceElements& e,
                                         const std::vector<Triangle>& triangles);

/// Surface area of a shape (mesh: sum of its triangles).
double SurfaceArea(const model::Shape& shape, const model::TriangleMesh& mesh);

/// Unsigned distance from `p_body` to the shape's surface.
double DistanceToSurface(const model::PlacedShape& placed, const model::TriangleMesh& mesh,
                         const Eigen::Vector3d& p_body);

struct Ball {
  Eigen::Vector3d centre = Eigen::Vector3d::Zero();
  double radius = 0.0;
};

/// Smallest ball around `points` (Welzl's randomized algorithm, shuffled with `seed`). The
/// radius is the exact maximum distance from the centre to the points, so every point is
/// inside even where the construction rounds. Precondition: points not empty.
Ball MinimumBall(std::vector<Eigen::Vector3d> points, uint64_t seed);

/// Closest point of triangle abc to p (Ericson, Real-Time Collision Detection, 5.1.5).
Eigen::Vector3d ClosestPointOnTriangle(const Eigen::Vector3d& p, const Eigen::Vector3d& a,
                                       const Eigen::Vector3d& b, const Eigen::Vector3d& c);

}  // namespace cell::motion::internal
