#pragma once
// Whole-cloud recognition of one model: pose hypotheses from an estimator, a one-pass screen of
// each (fraction of the model's camera-facing points with a scene point within a voxel, a few
// hundred model points), ICP of the best few against the scene, the best refined pose by
// inliers. For scenes that are point clouds only (cell-bench pose, files); the cell's
// DetectParts pipeline verifies against the depth image instead (detector.h).
//
// Units metres; model in P, scene in S, poses X_SP. Thread safety: pure function.

#include <optional>

#include "services/perception/core/pose_estimator.h"
#include "services/perception/core/refine.h"

namespace cell::perception {

struct RecognizeParams {
  int reference_step = 20;    ///< PPF reference points: every k-th scene point
  int pair_step = 2;          ///< PPF paired points: every k-th scene point
  int hypotheses = 12;        ///< from the estimator
  int screened_points = 300;  ///< model points used to screen hypotheses
  int refined = 2;            ///< best screened hypotheses refined by ICP
  int icp_points = 800;       ///< model points for ICP (subsampled evenly)
  int threads = 2;
  StopPredicate stop;
};

struct Recognition {
  Eigen::Isometry3d X_SP = Eigen::Isometry3d::Identity();
  IcpResult icp;
  double screen_fraction = 0.0;  ///< the winner's screen score
  int hypotheses = 0;
};

/// The best refined pose of the model (points with outward normals, in P) in the scene, or
/// nullopt when the estimator proposes nothing.
std::optional<Recognition> Recognize(const PoseEstimator& estimator, const Cloud& model_P,
                                     const PreparedScene& scene, const RecognizeParams& params);

}  // namespace cell::perception
