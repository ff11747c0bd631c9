// Recognize: estimator hypotheses → one-pass screen → ICP of the best few (recognize.h).
#include "services/perception/core/recognize.h"

#include <algorithm>
#include <numeric>

namespace cell::perception {
namespace {

// Fraction of the camera-facing model points with a scene point within `reach`.
double Screen(const Cloud& model_P, const PreparedScene& scene, const Eigen::Isometry3d& X_SP,
              float reach) {
  const Eigen::Matrix3f R = X_SP.linear().cast<float>();
  const Eigen::Vector3f t = X_SP.translation().cast<float>();
  int facing = 0, near = 0;
  for (size_t i = 0; i < model_P.size(); ++i) {
    const Eigen::Vector3f p = R * model_P.points[i] + t;
    if (model_P.has_normals() && (R * model_P.normals[i]).dot(scene.viewpoint_S - p) <= 0.0f) {
      continue;
    }
    ++facing;
    near += scene.grid.Nearest(p, reach) >= 0 ? 1 : 0;
  }
  return facing > 0 ? static_cast<double>(near) / facing : 0.0;
}

}  // namespace

std::optional<Recognition> Recognize(const PoseEstimator& estimator, const Cloud& model_P,
                                     const PreparedScene& scene, const RecognizeParams& params) {
  EstimateRequest request;
  request.reference_step = params.reference_step;
  request.pair_step = params.pair_step;
  request.max_hypotheses = params.hypotheses;
  request.threads = params.threads;
  request.stop = params.stop;
  const std::vector<PoseHypothesis> hypotheses = estimator.Estimate(scene, request);
  if (hypotheses.empty()) return std::nullopt;

  const Cloud screen_model = EvenSubsample(model_P, params.screened_points);
  const float reach = 1.5f * scene.voxel;
  std::vector<double> screen(hypotheses.size());
  for (size_t i = 0; i < hypotheses.size(); ++i) {
    screen[i] = Screen(screen_model, scene, hypotheses[i].X_SP, reach);
  }
  std::vector<int> order(hypotheses.size());
  std::iota(order.begin(), order.end(), 0);
  std::stable_sort(order.begin(), order.end(), [&](int a, int b) { return screen[a] > screen[b]; });

  const Cloud icp_model = EvenSubsample(model_P, params.icp_points);
  IcpParams icp;
  icp.max_correspondence = 2.5f * scene.voxel;
  icp.final_correspondence = std::max(0.003f, scene.voxel);
  std::optional<Recognition> best;
  const int n = std::min<int>(params.refined, order.size());
  for (int k = 0; k < n; ++k) {
    const int i = order[k];
    IcpResult r = RefineIcp(icp_model, scene, hypotheses[i].X_SP, icp);
    const bool better = !best.has_value() || r.inliers > best->icp.inliers ||
                        (r.inliers == best->icp.inliers && r.rmse < best->icp.rmse);
    if (better) {
      best = Recognition{r.X_SP, r, screen[i], static_cast<int>(hypotheses.size())};
    }
  }
  return best;
}

}  // namespace cell::perception
