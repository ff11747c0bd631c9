#pragma once
// The pose-estimation seam: a part model's estimator proposes poses of the model in a scene
// cloud; ICP refinement and verification are separate (refine.h, verify.h). Two estimators:
//  - PPF: point-pair-feature voting (Drost et al. 2010, "Model globally, match locally"), with
//    the improvements of Vidal et al. 2018 (normal-aware model sampling, voting into
//    neighbouring bins, pose clustering). Patented by MVTec (EP 2385483, US 8830229).
//  - FPFH + RANSAC: FPFH features (Rusu 2009) matched and verified by PCL's
//    SampleConsensusPrerejective (Buch 2013). Free of the PPF patent.
// An estimator is built once per part model (LoadPartModel) and serialized into the model
// cache; Estimate is called per frame.
//
// Units metres; the model cloud is in the part frame P, the scene in any frame S (the robot
// base frame in the service); hypotheses are X_SP.
// Thread safety: an estimator is immutable after construction; Estimate may run concurrently.

#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include "Eigen/Geometry"
#include "absl/status/statusor.h"
#include "services/perception/core/cloud.h"

namespace cell::perception {

enum class EstimatorKind { kPpf, kFpfhRansac };

/// True when the caller wants the search to end now (deadline, cancellation).
using StopPredicate = std::function<bool()>;

/// A scene prepared once per frame for every estimator and part type: points downsampled to
/// `voxel` with normals oriented toward the camera, and a neighbour grid over them.
struct PreparedScene {
  Cloud cloud;                                            ///< in S, with normals
  float voxel = 0.0f;                                     ///< m
  NeighbourGrid grid;                                     ///< over cloud.points, cell = grid_cell
  Eigen::Vector3f viewpoint_S = Eigen::Vector3f::Zero();  ///< camera centre in S
};

/// Builds a PreparedScene from a dense cloud with or without normals (estimated when absent,
/// radius 2.5 · voxel). `grid_cell` > 0 (typically the largest model diameter).
PreparedScene PrepareScene(const Cloud& dense_S, float voxel, float grid_cell,
                           const Eigen::Vector3f& viewpoint_S);

struct PoseHypothesis {
  Eigen::Isometry3d X_SP = Eigen::Isometry3d::Identity();
  double votes = 0.0;  ///< estimator's support (PPF: clustered votes; RANSAC: inlier fraction)
};

struct EstimateRequest {
  /// Scene points (indices into PreparedScene::cloud) to use as reference points, e.g. one
  /// segment; empty means the whole scene. Paired points come from the whole scene.
  std::vector<int> reference_indices;
  /// PPF, when reference_indices is empty: every k-th scene point (in the grid's spatial
  /// order, so the reference points spread evenly) is a reference point (Drost: 5).
  int reference_step = 5;
  /// PPF: each reference point is paired with every k-th scene point within the model
  /// diameter (the same evenly spread subset for every reference point). Fewer pairs give
  /// coarser votes; ICP and verification then pick among more hypotheses.
  int pair_step = 1;
  /// Most hypotheses returned, best first.
  int max_hypotheses = 8;
  /// Worker threads for the voting (the cell's industrial PC has two cores).
  int threads = 2;
  /// Checked between reference points; when true, Estimate returns what it has.
  StopPredicate stop;
};

class PoseEstimator {
 public:
  virtual ~PoseEstimator() = default;
  virtual EstimatorKind kind() const = 0;
  /// Pose hypotheses X_SP of the model in the scene, best first (possibly none).
  virtual std::vector<PoseHypothesis> Estimate(const PreparedScene& scene,
                                               const EstimateRequest& request) const = 0;
  /// The built model as bytes for the on-disk cache (LoadPoseEstimator reads it back).
  virtual std::string Serialize() const = 0;
};

/// Parameters shared by the estimators' model building, relative to the model diameter.
struct EstimatorParams {
  EstimatorKind kind = EstimatorKind::kPpf;
  double sampling_rel = 0.04;  ///< model (and scene) sampling distance / diameter
  int angle_bins = 30;         ///< PPF: quantization of the feature angles (12°)
  uint32_t seed = 1;           ///< RANSAC seeds
};

/// Builds the estimator of a model cloud (part frame, with outward normals, at least 10
/// points); `diameter` is the model's (m). INVALID_ARGUMENT for a cloud without normals, too
/// few points or a non-positive diameter.
absl::StatusOr<std::unique_ptr<PoseEstimator>> BuildPoseEstimator(const Cloud& model_P,
                                                                  double diameter,
                                                                  const EstimatorParams& params);
/// Reads back what Serialize wrote; DATA_LOSS for a truncated or foreign blob.
absl::StatusOr<std::unique_ptr<PoseEstimator>> LoadPoseEstimator(std::string_view blob);

}  // namespace cell::perception
