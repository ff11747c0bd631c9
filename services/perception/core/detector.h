#pragma once
// DetectParts, the perception pipeline: RGB-D frame → organized cloud in the base frame B →
// region of interest (bin refined and removed, or a box) → instances (segmenter) → pose
// hypotheses per segment (each part type's estimator) → ICP → verification (fit score, visible
// fraction, free-space violations) → de-duplication → pickability ranking with a reason for
// every rejected instance.
//
// Units SI, every pose in B (X_BP for a part P, X_BC for the camera's optical frame C).
// Thread safety: Detect may run concurrently (estimators a request forces for a part type
// loaded with the other one are built once under a mutex).

#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <vector>

#include "Eigen/Geometry"
#include "absl/base/thread_annotations.h"
#include "absl/status/statusor.h"
#include "services/perception/core/part_model.h"
#include "services/perception/core/pose_estimator.h"
#include "services/perception/core/scene.h"
#include "services/perception/core/segmenter.h"

namespace cell::perception {

enum class Rejection {
  kNone,
  kLowScore,
  kOccluded,
  kCovered,
  kFreeSpaceViolation,
  kOutsideRoi,
  kGraspSideHidden,
  kUncertainPose,
  kOutOfView,
};
const char* RejectionName(Rejection r);

enum class Outcome { kOk, kNoPartFound, kNonePickable };

struct DetectRequest {
  RgbdImage image;
  Intrinsics intrinsics;
  Eigen::Isometry3d X_BC = Eigen::Isometry3d::Identity();
  float depth_min = 0.15f, depth_max = 3.0f;  ///< m, the sensor's range
  std::vector<std::string> part_types;        ///< loaded models, at least one
  std::optional<BinRegion> bin;               ///< region of interest: the bin, or
  bool refine_bin = false;
  std::optional<Eigen::Isometry3d> X_B_box;  ///< a box (with box_size)
  Eigen::Vector3d box_size = Eigen::Vector3d::Zero();
  int max_instances = 0;                   ///< 0 = configured
  double min_score = 0.0;                  ///< 0 = configured
  std::optional<EstimatorKind> estimator;  ///< force one method for every type
  float scene_voxel = 0.0f;                ///< returned cloud's voxel, 0 = configured
  bool want_scene_cloud = true;
  bool include_rejected = false;
  StopPredicate stop;  ///< deadline: Detect returns DEADLINE_EXCEEDED
};

struct Instance {
  std::string part_type;
  uint32_t label = 0;  ///< in DetectResult::scene_labels
  Eigen::Isometry3d X_BP = Eigen::Isometry3d::Identity();
  double score = 0.0;       ///< fraction of expected-visible model points explained
  double visibility = 0.0;  ///< fraction of the model surface seen
  double pickability = 0.0;
  int rank = 0;  ///< 1 = best, 0 = rejected
  Rejection rejection = Rejection::kNone;
  std::string rejection_detail;
  double fit_rmse = 0.0;
  int inlier_points = 0;
  double free_space_violation = 0.0;
  double height_above_bin_floor = 0.0;
  double position_stddev = 0.0, rotation_stddev = 0.0;
  EstimatorKind estimator = EstimatorKind::kPpf;
};

struct StageSeconds {
  double preprocess = 0, segmentation = 0, pose = 0, refine = 0, verify = 0, total = 0;
};

struct DetectResult {
  Outcome outcome = Outcome::kNoPartFound;
  std::string message;
  std::vector<Instance> instances;     ///< pickable by rank, then rejected (when asked)
  Cloud scene_cloud;                   ///< B, downsampled, with normals
  std::vector<uint32_t> scene_labels;  ///< per scene_cloud point, 0 = background
  Eigen::Isometry3d X_B_bin = Eigen::Isometry3d::Identity();
  bool bin_refined = false;  ///< X_B_bin differs from the request's (bin_fit says in what)
  std::string bin_fit;       ///< how the bin was refined, or why not
  double valid_depth_fraction = 0.0;
  StageSeconds timings;
  std::vector<std::string> rejected_counts;  ///< "COVERED 3", for metrics
};

struct DetectorConfig {
  int max_instances = 20;
  double min_score = 0.5;                 ///< fit score below: LOW_SCORE
  double min_visibility = 0.6;            ///< visible fraction below: OCCLUDED
  double max_covered = 0.12;              ///< fraction of the part hidden by others above: COVERED
  double max_free_space_violation = 0.1;  ///< above: FREE_SPACE_VIOLATION
  double max_position_stddev = 0.002;     ///< m, above: UNCERTAIN_POSE
  double max_rotation_stddev = 0.02;      ///< rad, above: UNCERTAIN_POSE
  /// Fraction of the model's points (all of them, seen or not) that may project outside the
  /// image shrunk by view_margin_px before the instance is OUT_OF_VIEW.
  double max_out_of_view = 1.0;
  double view_margin_px = 8.0;
  float voxel = 0.0f;                ///< scene sampling for voting, m; 0 = the models' sampling
  float refine_voxel = 0.003f;       ///< scene sampling for ICP and the returned cloud, m
  float scene_cloud_voxel = 0.003f;  ///< returned cloud, m (never finer than refine_voxel)
  float fit_tolerance = 0.003f;      ///< m, a model point explained by a measured depth
  int hypotheses_per_segment = 6;    ///< from the estimator, per segment and part type
  int reference_step = 10;           ///< PPF reference points: every k-th point of a segment
  int max_refined = 8;               ///< places (after a coarse check) refined by ICP
  double min_coarse_score = 0.35;    ///< coarse fit score a place needs to be refined
  int icp_points = 400;              ///< model points used by ICP (evenly subsampled)
  int polished = 4;                  ///< best places refined again with every model point
  int min_segment_points = 40;       ///< voting-voxel points; smaller segments are skipped
  int max_segments = 40;             ///< largest segments searched
  int threads = 2;
  /// Pickability = sum of weight · term, each term in [0, 1]: on top (height in the pile),
  /// visibility, fit score, an annotated grasp side facing the camera.
  double weight_on_top = 0.35, weight_visibility = 0.25, weight_score = 0.3,
         weight_grasp_side = 0.1;
};

class Detector {
 public:
  /// `library` and `segmenter` must outlive the detector.
  Detector(const ModelLibrary& library, const Segmenter& segmenter, DetectorConfig config);

  /// INVALID_ARGUMENT naming the field for inconsistent input (sizes, empty or all-hole depth,
  /// unknown part type); DEADLINE_EXCEEDED when `stop` fired. "No part found" is an OK result.
  absl::StatusOr<DetectResult> Detect(const DetectRequest& request) const;

  const DetectorConfig& config() const { return config_; }

 private:
  /// The estimator of `kind` for a model loaded with the other one, built on first use.
  absl::StatusOr<const PoseEstimator*> AlternateEstimator(const PartModel& model,
                                                          EstimatorKind kind) const;

  const ModelLibrary& library_;
  const Segmenter& segmenter_;
  DetectorConfig config_;
  mutable std::mutex mu_;
  mutable std::map<std::string, std::unique_ptr<PoseEstimator>> alternates_ ABSL_GUARDED_BY(mu_);
};

}  // namespace cell::perception
