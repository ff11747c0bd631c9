// The estimator factory: dispatches on EstimatorParams::kind and on the blob's magic.
#include "services/perception/core/fpfh_ransac.h"
#include "services/perception/core/pose_estimator.h"
#include "services/perception/core/ppf.h"

namespace cell::perception {

absl::StatusOr<std::unique_ptr<PoseEstimator>> BuildPoseEstimator(const Cloud& model_P,
                                                                  double diameter,
                                                                  const EstimatorParams& params) {
  switch (params.kind) {
    case EstimatorKind::kPpf:
      return BuildPpfEstimator(model_P, diameter, params);
    case EstimatorKind::kFpfhRansac:
      return BuildFpfhRansacEstimator(model_P, diameter, params);
  }
  return absl::InvalidArgumentError("estimator: unknown kind");
}

absl::StatusOr<std::unique_ptr<PoseEstimator>> LoadPoseEstimator(std::string_view blob) {
  if (blob.substr(0, kPpfMagic.size()) == kPpfMagic) return LoadPpfEstimator(blob);
  if (blob.substr(0, kFpfhMagic.size()) == kFpfhMagic) return LoadFpfhRansacEstimator(blob);
  return absl::DataLossError("estimator blob: unknown format (no CELLPPF1/CELLFPF1 header)");
}

}  // namespace cell::perception
