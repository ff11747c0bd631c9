#pragma once
// Patent-free pose estimation: FPFH descriptors (Rusu et al. 2009) on model and scene, matched
// in feature space and verified by PCL's SampleConsensusPrerejective (Buch et al. 2013), the
// pipeline of PCL's "robust pose estimation of rigid objects" tutorial. Each RANSAC result is
// refitted by least squares on its consensus set. Slower than PPF; chosen per part type.
//
// Lengths are relative to the model's sampling distance s = EstimatorParams::sampling_rel ·
// diameter: FPFH radius 5 s, inlier distance 2.5 s (the tutorial's ratios). The scene given to
// Estimate should be prepared with voxel ≈ s. Hypotheses' votes are RANSAC inlier fractions
// (of the model's sampled points).
//
// Thread safety: see pose_estimator.h. Estimate may be called concurrently, but the RANSAC
// rounds of concurrent calls run one at a time (PCL draws from std::rand, which is seeded per
// round so that results are deterministic).

#include <memory>
#include <string_view>

#include "absl/status/statusor.h"
#include "services/perception/core/pose_estimator.h"

namespace cell::perception {

/// Serialized blobs of this estimator start with these 8 bytes.
inline constexpr std::string_view kFpfhMagic = "CELLFPF1";

/// Knobs beyond EstimatorParams (defaults: the tutorial's, with fewer iterations).
struct FpfhRansacOptions {
  double feature_radius_rel = 5.0;  ///< FPFH radius / sampling distance
  double correspondence_rel = 2.5;  ///< inlier distance / sampling distance
  double inlier_fraction = 0.25;    ///< of the model points, to accept a hypothesis
  double similarity = 0.9;          ///< prerejection edge-length similarity, [0, 1)
  int randomness = 5;               ///< nearest features drawn from per sample
  int iterations = 40000;           ///< RANSAC iterations in all, split into `rounds`
  int rounds = 16;                  ///< independent runs; each gives at most one hypothesis
};

/// INVALID_ARGUMENT for a cloud without normals, non-finite values, fewer than 10 points
/// (also after sampling), a non-positive diameter or options out of range.
absl::StatusOr<std::unique_ptr<PoseEstimator>> BuildFpfhRansacEstimator(
    const Cloud& model_P, double diameter, const EstimatorParams& params,
    const FpfhRansacOptions& options);
absl::StatusOr<std::unique_ptr<PoseEstimator>> BuildFpfhRansacEstimator(
    const Cloud& model_P, double diameter, const EstimatorParams& params);
/// DATA_LOSS for a truncated, corrupted or foreign blob.
absl::StatusOr<std::unique_ptr<PoseEstimator>> LoadFpfhRansacEstimator(std::string_view blob);

}  // namespace cell::perception
