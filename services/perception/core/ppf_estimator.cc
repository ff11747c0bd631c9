// The PPF PoseEstimator: BuildPpfEstimator / LoadPpfEstimator over the internal model.
#include <memory>

#include "services/perception/core/ppf.h"
#include "services/perception/core/ppf_model.h"

namespace cell::perception {
namespace {

class PpfEstimator final : public PoseEstimator {
 public:
  explicit PpfEstimator(internal::PpfModel model) : model_(std::move(model)) {}

  EstimatorKind kind() const override { return EstimatorKind::kPpf; }

  std::vector<PoseHypothesis> Estimate(const PreparedScene& scene,
                                       const EstimateRequest& request) const override {
    internal::PpfMatchOptions options;
    return internal::MatchPpf(model_, scene, request, options);
  }

  std::string Serialize() const override { return internal::SerializePpfModel(model_); }

 private:
  internal::PpfModel model_;
};

}  // namespace

absl::StatusOr<std::unique_ptr<PoseEstimator>> BuildPpfEstimator(const Cloud& model_P,
                                                                 double diameter,
                                                                 const EstimatorParams& params) {
  absl::StatusOr<internal::PpfModel> model = internal::BuildPpfModel(model_P, diameter, params);
  if (!model.ok()) return model.status();
  return std::make_unique<PpfEstimator>(*std::move(model));
}

absl::StatusOr<std::unique_ptr<PoseEstimator>> LoadPpfEstimator(std::string_view blob) {
  absl::StatusOr<internal::PpfModel> model = internal::ParsePpfModel(blob);
  if (!model.ok()) return model.status();
  return std::make_unique<PpfEstimator>(*std::move(model));
}

}  // namespace cell::perception
