// Point-to-plane ICP (Chen & Medioni 1992, Low 2004's small-angle linearization).
#include "services/perception/core/refine.h"

#include <algorithm>
#include <cmath>

#include "Eigen/Cholesky"

namespace cell::perception {
namespace {

using Matrix6d = Eigen::Matrix<double, 6, 6>;
using Vector6d = Eigen::Matrix<double, 6, 1>;

struct Accumulated {
  Matrix6d H = Matrix6d::Zero();
  Vector6d g = Vector6d::Zero();
  double sq = 0.0;
  int inliers = 0;
  int candidates = 0;
};

// Scene points near the model, with their own fine grid for the correspondence search.
struct LocalScene {
  std::vector<Eigen::Vector3f> points;
  std::vector<Eigen::Vector3f> normals;
  NeighbourGrid grid;
};

}  // namespace

IcpResult RefineIcp(const Cloud& model_P, const PreparedScene& scene,
                    const Eigen::Isometry3d& X_SP_initial, const IcpParams& params) {
  IcpResult result;
  result.X_SP = X_SP_initial;
  if (model_P.empty() || !scene.cloud.has_normals() || scene.grid.order().empty()) {
    return result;
  }
  const bool model_normals = model_P.has_normals();
  const bool visible_only = params.visible_side_only && model_normals;
  const float max_corr = std::max(params.max_correspondence, params.final_correspondence);
  const float final_corr = params.final_correspondence;
  // A voxelized scene has a point every `voxel`: a correct correspondence can be that far away
  // in the tangent plane while on the plane, so the search radius is at least the voxel and
  // the threshold applies to the point-to-plane distance.
  const float min_search = scene.voxel;

  Eigen::Vector3f centroid = Eigen::Vector3f::Zero();
  for (const Eigen::Vector3f& p : model_P.points) centroid += p;
  centroid /= static_cast<float>(model_P.size());
  float radius = 0.0f;
  for (const Eigen::Vector3f& p : model_P.points) radius = std::max(radius, (p - centroid).norm());
  LocalScene local;
  {
    std::vector<int> idx;
    const Eigen::Vector3f c_S = (X_SP_initial * centroid.cast<double>()).cast<float>();
    scene.grid.Radius(c_S, radius + 2.0f * std::max(max_corr, min_search), &idx);
    std::sort(idx.begin(), idx.end());
    local.points.reserve(idx.size());
    local.normals.reserve(idx.size());
    for (int i : idx) {
      local.points.push_back(scene.cloud.points[i]);
      local.normals.push_back(scene.cloud.normals[i]);
    }
    local.grid = NeighbourGrid(local.points, std::max(max_corr, min_search));
  }
  if (local.points.empty()) return result;

  auto accumulate = [&](const Eigen::Isometry3d& X, float threshold) {
    Accumulated a;
    const Eigen::Matrix3f R = X.linear().cast<float>();
    const Eigen::Vector3f t = X.translation().cast<float>();
    const float search = std::max(threshold, min_search);
    for (size_t i = 0; i < model_P.size(); ++i) {
      const Eigen::Vector3f p = R * model_P.points[i] + t;
      Eigen::Vector3f n = Eigen::Vector3f::Zero();
      if (model_normals) {
        n = R * model_P.normals[i];
        if (visible_only && n.dot(scene.viewpoint_S - p) <= 0.0f) continue;
      }
      ++a.candidates;
      const int j = local.grid.Nearest(p, search);
      if (j < 0) continue;
      const Eigen::Vector3f& ns = local.normals[j];
      if (model_normals && n.dot(ns) < 0.8f) continue;  // surfaces facing different ways
      const float r = ns.dot(p - local.points[j]);
      if (std::fabs(r) > threshold) continue;
      Vector6d J;
      J.head<3>() = p.cross(ns).cast<double>();
      J.tail<3>() = ns.cast<double>();
      a.H.noalias() += J * J.transpose();
      a.g.noalias() += J * static_cast<double>(r);
      a.sq += static_cast<double>(r) * r;
      ++a.inliers;
    }
    return a;
  };

  Eigen::Isometry3d X = X_SP_initial;
  const int iterations = std::max(1, params.max_iterations);
  const int shrink = std::max(1, iterations / 2);
  int small_steps = 0;
  for (int it = 0; it < iterations; ++it) {
    // Geometric shrink of the threshold over the first half of the iterations.
    const float f = std::min(1.0f, static_cast<float>(it) / static_cast<float>(shrink));
    const float threshold = max_corr * std::pow(final_corr / max_corr, f);
    const Accumulated a = accumulate(X, threshold);
    result.iterations = it + 1;
    if (a.inliers < 6) break;
    const double damping = 1e-9 * a.H.trace() + 1e-12;
    const Vector6d xi = -(a.H + damping * Matrix6d::Identity()).ldlt().solve(a.g);
    if (!xi.allFinite()) break;
    const Eigen::Vector3d w = xi.head<3>();
    Eigen::Isometry3d step = Eigen::Isometry3d::Identity();
    const double angle = w.norm();
    if (angle > 0.0) step.linear() = Eigen::AngleAxisd(angle, w / angle).toRotationMatrix();
    step.translation() = xi.tail<3>();
    X = step * X;
    // Re-orthonormalize against drift.
    X.linear() = Eigen::Quaterniond(X.linear()).normalized().toRotationMatrix();
    // Converged after two small steps in a row at the final threshold (one small step can be
    // a slow slide along a weakly constrained direction).
    const bool small = f >= 1.0f && xi.tail<3>().norm() < params.convergence_translation &&
                       angle < params.convergence_rotation;
    small_steps = small ? small_steps + 1 : 0;
    if (small_steps >= 2) {
      result.converged = true;
      break;
    }
  }
  const Accumulated a = accumulate(X, final_corr);
  result.X_SP = X;
  result.inliers = a.inliers;
  result.candidates = a.candidates;
  result.rmse = a.inliers > 0 ? std::sqrt(a.sq / a.inliers) : 0.0;
  result.information = a.H;
  return result;
}

}  // namespace cell::perception
