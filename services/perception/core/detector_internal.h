#pragma once
// Stages of Detector::Detect (detector.cc orchestrates): request checks, regions of interest,
// hypotheses per segment, ranking and the labelled scene cloud. Internal to the perception core.

#include <string>
#include <vector>

#include "Eigen/Geometry"
#include "absl/status/status.h"
#include "services/perception/core/detector.h"
#include "services/perception/core/refine.h"
#include "services/perception/core/verify.h"

namespace cell::perception::internal {

/// INVALID_ARGUMENT naming the field for sizes, ranges and an all-hole depth image.
absl::Status CheckRequest(const DetectRequest& request);

/// A refined, verified pose of one part type found in one segment.
struct Candidate {
  const PartModel* model = nullptr;
  int segment = 0;
  double votes = 0.0;
  IcpResult icp;
  Verification verification;
  Eigen::Vector3d centroid_B = Eigen::Vector3d::Zero();
};

/// Keeps the best candidate of each place (same part type, centroids closer than a third of
/// the diameter), best = most explained points; returns them best first.
std::vector<Candidate> Deduplicate(std::vector<Candidate> candidates);

/// Turns candidates into instances: rejection reasons, pickability, ranks; pickable first by
/// rank (at most max_instances), then every rejected one. `X_B_bin` null without a bin ROI.
std::vector<Instance> Rank(const std::vector<Candidate>& candidates, const DetectRequest& request,
                           const DetectorConfig& config, const Eigen::Isometry3d* X_B_bin);

/// Fraction of valid depth pixels inside the image rectangle covered by the projection of the
/// bin's inner volume (the whole frame without a bin).
double ValidDepthFraction(const OrganizedCloud& cloud, const Intrinsics& K,
                          const Eigen::Isometry3d& X_BC, const BinRegion* bin);

/// The scene (the foreground at the refinement voxel) downsampled to `voxel` (0: as it is)
/// with normals and, per point, the label (instance index + 1, 0 = none) of the instance whose
/// surface it lies on.
void LabelledSceneCloud(const Cloud& scene, const std::vector<Instance>& instances,
                        const std::vector<const PartModel*>& models, float voxel, float tolerance,
                        Cloud* out, std::vector<uint32_t>* labels);

}  // namespace cell::perception::internal
