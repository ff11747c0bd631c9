#pragma once
// Private pieces of the part model library (part_model.cc): surface sampling, diameter,
// symmetry search and the on-disk cache. Not part of the perception core's API.
//
// Units metres, frame P (the mesh's). Thread safety: pure functions.

#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "Eigen/Geometry"
#include "absl/status/statusor.h"
#include "services/common/model/shapes.h"
#include "services/perception/core/cloud.h"
#include "services/perception/core/part_model.h"

namespace cell::perception::internal {

/// Bumped whenever sampling, symmetry search or the cache layout change: it enters the digest,
/// so caches written by an older build are rebuilt rather than misread.
inline constexpr int kModelFormatVersion = 1;

struct MeshStats {
  double area = 0.0;                                     ///< m²
  Eigen::Vector3d centroid = Eigen::Vector3d::Zero();    ///< area-weighted, P
  double signed_volume = 0.0;                            ///< m³, > 0 for outward winding
  Eigen::Matrix3d covariance = Eigen::Matrix3d::Zero();  ///< of the surface about centroid
};
MeshStats ComputeMeshStats(const model::TriangleMesh& mesh);

/// `count` points area-uniformly on the triangles (fixed `seed`), each with its triangle's
/// normal, flipped when `flip` (an inside-out mesh).
Cloud SampleSurface(const model::TriangleMesh& mesh, int count, uint32_t seed, bool flip);

/// Normal-aware thinning (Vidal et al. 2018): in each voxel of edge `voxel` the points are
/// clustered by normal (a point joins a cluster whose first normal is within
/// `max_normal_angle` rad); each cluster keeps the sample nearest to its mean. Deterministic.
Cloud ThinNormalAware(const Cloud& dense, float voxel, float max_normal_angle);

/// Largest distance between two vertices, exact: a double sweep gives a lower bound L, and
/// only vertices at least L/2 from the bounding-box centre can end a longer pair.
double MeshDiameter(const model::TriangleMesh& mesh);

/// Rotations X_PP' (about axes through `centroid`) that map the mesh onto itself, identity
/// excluded, closed under composition. Candidate axes: the surface's principal axes and P's
/// x, y, z; orders 2, 3, 4, 6, 8, and continuous symmetry (reported as 36 steps). A rotation
/// is accepted when `probe` points moved by it lie on the mesh: mean distance below
/// 0.05 · `sampling_distance` and at most 0.5 % farther than 0.25 · `sampling_distance`.
std::vector<Eigen::Isometry3d> FindSymmetries(const model::TriangleMesh& mesh, const Cloud& probe,
                                              const Eigen::Vector3d& centroid,
                                              double sampling_distance);

/// SHA-256 hex of the mesh bytes and every parameter that changes the built model.
std::string ModelDigest(std::string_view mesh_bytes, MeshFormat format, double scale,
                        EstimatorKind estimator, double sampling_rel, int angle_bins);

/// What the cache file holds (the mesh itself is re-read: it is cheap and is the key).
struct CachedModel {
  std::string digest;
  Cloud points;
  double diameter = 0.0;
  Eigen::Vector3d centroid_P = Eigen::Vector3d::Zero();
  std::vector<Eigen::Isometry3d> symmetries;
  std::string estimator_blob;
};
/// "CELLMDL1", version, fields, and a SHA-256 of everything before it.
std::string SerializeCachedModel(const CachedModel& model);
/// DATA_LOSS for a truncated, foreign or corrupted file.
absl::StatusOr<CachedModel> ParseCachedModel(std::string_view bytes);

absl::StatusOr<std::string> ReadWholeFile(const std::string& path);
/// Writes `path` through a temporary file in the same directory and a rename.
absl::Status WriteFileAtomically(const std::string& path, std::string_view bytes);

}  // namespace cell::perception::internal
