#pragma once
// 2D polygons for the part generator: circles, convex hulls and ear-clipping triangulation of a
// polygon with holes (Eberly, "Triangulation by Ear Clipping", 2002: holes are bridged into the
// outer boundary, then ears are clipped, best-shaped first). Written here because Debian has no
// packaged C++ triangulator short of CGAL, and the generator only needs simple, well-separated
// loops (circles inside a convex outline).
//
// Thread safety: free functions on values.

#include <array>
#include <vector>

#include "Eigen/Core"
#include "absl/status/statusor.h"

namespace cell::partgen {

using Loop2 = std::vector<Eigen::Vector2d>;

/// `segments` points on a circle, counter-clockwise starting at angle `phase`.
Loop2 Circle(const Eigen::Vector2d& centre, double radius, int segments, double phase = 0.0);
/// Counter-clockwise convex hull (Andrew's monotone chain), collinear points dropped.
Loop2 ConvexHull(std::vector<Eigen::Vector2d> points);
/// Twice the signed area (> 0 for counter-clockwise).
double SignedArea2(const Loop2& loop);
Loop2 Reversed(const Loop2& loop);

/// Triangulates the region inside `outer` (counter-clockwise) and outside every hole
/// (clockwise, strictly inside `outer`, disjoint). Vertices are numbered outer first, then each
/// hole in order; the triangles are counter-clockwise. INVALID_ARGUMENT for wrong orientations
/// or when clipping gets stuck (self-intersecting input).
absl::StatusOr<std::vector<std::array<int, 3>>> TriangulateWithHoles(
    const Loop2& outer, const std::vector<Loop2>& holes);

}  // namespace cell::partgen
