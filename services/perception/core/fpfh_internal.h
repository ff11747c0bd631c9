#pragma once
// Internals of the FPFH + RANSAC estimator: the PCL calls (FPFH descriptors, the prerejective
// RANSAC of Buch et al. 2013 and a least-squares refit on its consensus set), kept in one
// translation unit (fpfh_pcl.cc) because PCL's templates compile slowly.
//
// Units metres. Thread safety: ComputeFpfh is reentrant; AlignPrerejective serializes its
// callers on a process-wide mutex (PCL's RANSAC draws from std::rand, seeded per call).

#include <array>
#include <cstdint>
#include <vector>

#include "Eigen/Geometry"
#include "absl/status/statusor.h"
#include "services/perception/core/cloud.h"
#include "services/perception/core/pose_estimator.h"

namespace cell::perception::internal {

/// One FPFH signature (Rusu 2009: 3 x 11 bins). NaN when the point had too few neighbours.
using FpfhDescriptor = std::array<float, 33>;

/// Settings of the estimator (all lengths m), serialized with the model.
struct FpfhSettings {
  float sampling = 0.0f;            ///< model and scene sampling distance
  float feature_radius = 0.0f;      ///< FPFH support radius (tutorial: 5 x sampling)
  float max_correspondence = 0.0f;  ///< inlier distance (tutorial: 2.5 x sampling)
  float inlier_fraction = 0.25f;    ///< of the model points, for a hypothesis to count
  float similarity = 0.9f;          ///< edge-length similarity of the prerejection
  int randomness = 5;               ///< nearest features drawn from per sample
  int samples = 3;                  ///< correspondences per hypothesis
  int iterations = 40000;           ///< RANSAC iterations in all (split into `rounds`)
  int rounds = 16;                  ///< independent RANSAC runs, one hypothesis each
  uint32_t seed = 1;
};

/// FPFH descriptors of `cloud.points[i]` for i in `indices` (every point when empty), with
/// the whole cloud as search surface. `cloud` must have normals. INTERNAL on a PCL error.
absl::StatusOr<std::vector<FpfhDescriptor>> ComputeFpfh(const Cloud& cloud,
                                                        const std::vector<int>& indices,
                                                        float radius, int threads);

struct RansacHypothesis {
  Eigen::Isometry3d X_target_source = Eigen::Isometry3d::Identity();
  double inlier_fraction = 0.0;  ///< of the source points (see AlignPrerejective)
  double rmse = 0.0;             ///< m, over those inliers
};

/// SampleConsensusPrerejective of `source` (with descriptors) against `target`, run
/// `settings.rounds` times with seeds derived from `settings.seed`. Each round's result is
/// refitted by least squares on normal-compatible nearest neighbours within a shrinking
/// distance (2.5 s down to 0.75 s) and scored: an inlier is a source point facing
/// `viewpoint` with a target point within s whose normal is within 30° of its own. Returns
/// the results best first (by inlier fraction), duplicates removed. Both clouds need normals;
/// points whose descriptor has a NaN are left out of the RANSAC. `stop` is checked between
/// rounds.
absl::StatusOr<std::vector<RansacHypothesis>> AlignPrerejective(
    const Cloud& source, const std::vector<FpfhDescriptor>& source_desc, const Cloud& target,
    const std::vector<FpfhDescriptor>& target_desc, const Eigen::Vector3f& viewpoint,
    const FpfhSettings& settings, const StopPredicate& stop);

}  // namespace cell::perception::internal
