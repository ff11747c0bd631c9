#pragma once
// The part model library: a part type's CAD mesh (STL, PLY or OBJ) sampled into a surface
// cloud with outward normals, its diameter and rotational symmetries, and its pose estimator,
// built once and cached on disk under the SHA-256 of the mesh content and the model
// parameters (a second load of the same content is a cache hit).
//
// Building a model (part_model.cc, model_sampling.cc, symmetry.cc, model_cache.cc):
//  - the surface is sampled area-uniformly (fixed seed, ~40 samples per sampling distance²),
//    then thinned normal-aware to the sampling distance d = sampling_rel · diameter (Vidal et
//    al. 2018: in each voxel of edge d one point per cluster of normals within 30°); normals
//    are the triangles', pointing out of the part (an inside-out mesh is flipped);
//  - the diameter is exact over the vertices (a double sweep bounds it from below, and only
//    vertices at least half of that from the bounding-box centre are checked against all);
//  - symmetries are searched about the surface's principal axes and P's x, y, z through the
//    area centroid, orders 2, 3, 4, 6, 8 and continuous (reported as 36 steps): a rotation is
//    kept when probe points of the surface, moved by it, lie on the mesh (exact point-triangle
//    distance; mean < 0.05 d and at most 0.5 % farther than 0.25 d);
//  - the cache file is <cache_dir>/<part_type>-<digest>.model, written atomically; a file that
//    does not parse, fails its checksum or holds a foreign estimator is rebuilt.
//
// Units metres (a mesh in other units is scaled on load); the model frame P is the mesh's.
// Thread safety: ModelLibrary is thread-safe; a PartModel is immutable and shared by the
// detections in flight (shared_ptr: a model replaced by a new load stays alive until they end).

#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <vector>

#include "Eigen/Geometry"
#include "absl/base/thread_annotations.h"
#include "absl/status/statusor.h"
#include "services/common/model/shapes.h"
#include "services/perception/core/cloud.h"
#include "services/perception/core/pose_estimator.h"

namespace cell::perception {

enum class MeshFormat { kFromPath, kStl, kPly, kObj };

struct PartModelSpec {
  std::string part_type;  ///< [a-z0-9_]{1,64}
  std::string mesh_path;  ///< a file, or
  std::string mesh_data;  ///< its content (format below)
  MeshFormat format = MeshFormat::kFromPath;
  double scale = 1.0;  ///< metres per mesh unit, > 0
  EstimatorKind estimator = EstimatorKind::kPpf;
  bool rebuild = false;  ///< ignore the cache
  /// Approach directions of the part's grasps in P (unit, pointing into the part), from the
  /// part description; empty when unknown (every side counts as graspable).
  std::vector<Eigen::Vector3d> grasp_approaches_P;
};

struct PartModel {
  std::string part_type;
  std::string digest;  ///< SHA-256 hex of mesh content + parameters (the cache key)
  EstimatorKind estimator_kind = EstimatorKind::kPpf;
  model::TriangleMesh mesh;  ///< in P, metres (for drawing and visibility)
  Cloud points;              ///< sampled surface in P with outward normals
  double diameter = 0.0;     ///< m, largest distance between two vertices
  Eigen::Vector3d centroid_P = Eigen::Vector3d::Zero();
  /// X_PP' mapping the model onto itself (identity excluded).
  std::vector<Eigen::Isometry3d> symmetries;
  std::vector<Eigen::Vector3d> grasp_approaches_P;
  std::unique_ptr<PoseEstimator> estimator;
};

struct LoadedModel {
  std::shared_ptr<const PartModel> model;
  bool cache_hit = false;
  double build_time_s = 0.0;  ///< wall time of Load (s), with or without a cache hit
  /// Why the cache file could not be written (e.g. a read-only cache_dir); empty when it was
  /// written, was a hit, or no cache_dir is set. Not an error: the model is built and usable.
  std::string cache_warning;
  std::string cache_path;  ///< the cache file read or written; empty without a cache_dir
};

struct ModelLibraryOptions {
  std::string cache_dir;       ///< empty = no disk cache
  double sampling_rel = 0.04;  ///< sampling distance / diameter
  int angle_bins = 30;
};

class ModelLibrary {
 public:
  explicit ModelLibrary(ModelLibraryOptions options);

  /// Loads (or replaces) a part type. NOT_FOUND naming mesh_path when the file is missing;
  /// INVALID_ARGUMENT naming the field ("part_type: ...", "mesh_path / mesh_data: ...",
  /// "scale: ...", "format: ...", "mesh: ...") for a malformed part_type, not exactly one of
  /// mesh_path / mesh_data, a scale that is not finite and > 0, mesh_data without a format or a
  /// path that is not .stl/.ply/.obj (or disagrees with `format`), an unreadable or empty mesh.
  /// A cache that cannot be written is not an error: the caller logs `cache_warning`. The
  /// model is built outside the lock and replaces the old one atomically.
  absl::StatusOr<LoadedModel> Load(const PartModelSpec& spec);

  /// The model of a part type, or null.
  std::shared_ptr<const PartModel> Find(const std::string& part_type) const;
  /// Every model, sorted by part type.
  std::vector<std::shared_ptr<const PartModel>> List() const;

 private:
  ModelLibraryOptions options_;
  mutable std::mutex mu_;
  std::map<std::string, std::shared_ptr<const PartModel>> models_ ABSL_GUARDED_BY(mu_);
};

/// Pose error of X_BP_estimate against X_BP_truth modulo the model's symmetries: the smallest
/// (translation m, rotation rad) pair over truth · S for S in {I} ∪ symmetries, chosen by
/// rotation angle.
struct PoseError {
  double translation = 0.0;
  double rotation = 0.0;
};
PoseError SymmetricPoseError(const PartModel& model, const Eigen::Isometry3d& X_BP_estimate,
                             const Eigen::Isometry3d& X_BP_truth);

/// ADD-S (Hinterstoisser 2012): the mean over model points of the distance to the closest
/// model point under the other pose, m.
double AddS(const Cloud& model_P, const Eigen::Isometry3d& X_a, const Eigen::Isometry3d& X_b);

}  // namespace cell::perception
