#pragma once
// Conservative two-level sphere covers of rigid bodies' surfaces, for fast culling before the
// exact FCL narrow phase (the sphere route of VAMP, Thomason et al. 2024, made conservative).
//
// Guarantee: every point of every shape's surface lies inside at least one patch whose
// shape_mask has that shape's bit, inside both the patch's sphere and its oriented box, and
// every patch lies inside its parent sphere.
//
// Construction: the surface is cut into small elements (mesh triangles halved along their
// longest edge; box faces into rectangles; cylinder walls and caps into pieces whose convex
// hulls are known: an arc lies in the triangle of its chord and the tangents at its ends), so
// each element lies in the convex hull of a few points, and a ball or box holding those points
// holds the element (both are convex). Patches: k-means of the element centroids into pieces
// of about patch_size; each gets the minimum ball (Welzl 1991) of its points, enlarged to the
// exact largest distance, and the box of its points along their principal axes. Spheres:
// k-means of the patches by points inside the body behind them (the middle of the inward ray
// through each element, an approximation of the medial axis, so a tube splits into rings
// centred on its axis), or slabs along the principal axis, whichever is smaller; each gets
// the minimum ball of its patches' points. A sphere shape is its own sphere and patch.
//
// Frames: the body frame the shapes are placed in. Units: metres.
// Thread safety: pure functions.

#include <cstdint>
#include <vector>

#include "Eigen/Core"
#include "absl/status/statusor.h"
#include "services/common/model/shapes.h"

namespace cell::motion {

struct CoverSphere {
  Eigen::Vector3d centre = Eigen::Vector3d::Zero();  ///< body frame
  double radius = 0.0;
  /// Bit i set: covers part of shape i (bit 63 stands for shapes 63 and above).
  uint64_t shape_mask = 0;
  /// radius − distance from the centre to the surface (≥ how far the sphere sticks out).
  double excess = 0.0;
  /// Patches: an oriented box holding the patch's surface (columns of box_axes are its axes).
  Eigen::Matrix3d box_axes = Eigen::Matrix3d::Identity();
  Eigen::Vector3d box_centre = Eigen::Vector3d::Zero();
  Eigen::Vector3d box_half = Eigen::Vector3d::Zero();
  /// Spheres: their patches are patches[first_patch, end_patch).
  int first_patch = 0, end_patch = 0;
};

struct SphereCover {
  std::vector<CoverSphere> spheres;  ///< the culling level
  std::vector<CoverSphere> patches;  ///< the fine level, grouped by sphere
  double mean_excess = 0.0;          ///< m, over the spheres
  double max_excess = 0.0;           ///< m, over the spheres
  double patch_mean_excess = 0.0;    ///< m, over the patches
};

struct SphereCoverOptions {
  /// Edge length of the surface elements, m. Smaller: tighter balls, slower to build.
  double element_size = 0.004;
  /// At most this many elements per body (element_size grows for large surfaces).
  int max_elements = 30000;
  /// Patch diameter, m, and the most patches per body.
  double patch_size = 0.03;
  int max_patches = 256;
  /// Sphere count per body: the smallest count in [1, max_spheres] whose mean excess is at
  /// most target_excess, else the count with the smallest mean excess.
  int max_spheres = 24;
  double target_excess = 0.006;  ///< m
  uint64_t seed = 1;             ///< for the minimum-ball shuffles
};

/// Covers `shapes` (placed in the body frame). `meshes[i]` holds the triangles of shape i in
/// its shape frame, scaled (ignored for primitives; may be null for them). INVALID_ARGUMENT
/// when a size is not positive or a mesh has no triangles. An empty shape list gives an empty
/// cover.
absl::StatusOr<SphereCover> ComputeSphereCover(
    const std::vector<model::PlacedShape>& shapes,
    const std::vector<const model::TriangleMesh*>& meshes, const SphereCoverOptions& options = {});

/// Same, loading the meshes itself (model::Tessellate).
absl::StatusOr<SphereCover> ComputeSphereCover(const std::vector<model::PlacedShape>& shapes,
                                               const SphereCoverOptions& options = {});

}  // namespace cell::motion
