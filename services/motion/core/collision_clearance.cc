// CollisionChecker::MinClearance (FCL distances, for reports) and DisplacementBound.
#include <algorithm>
#include <cmath>
#include <limits>
#include <tuple>

#include "services/common/core/status_macros.h"
#include "services/motion/core/collision_checker.h"

namespace cell::motion {

using internal::CheckBody;
using internal::CheckPrim;

double CollisionChecker::MinClearance(const std::vector<Eigen::Isometry3d>& X,
                                      Contact* closest) const {
  CELL_DEMAND(static_cast<int>(X.size()) == model_->num_links());
  // Lower bounds from the spheres (the surface is inside them), then FCL in that order.
  std::vector<std::tuple<double, int, int>> candidates;
  std::vector<Eigen::Isometry3d> X_body(bodies_.size());
  for (size_t b = 0; b < bodies_.size(); ++b) {
    const CheckBody& body = bodies_[b];
    X_body[b] = body.offset ? X[body.link] * body.X_link_body : X[body.link];
    for (size_t pi = 0; pi < prims_.size(); ++pi) {
      const CheckPrim& p = prims_[pi];
      if (Allowed(static_cast<int>(b), p.obstacle)) continue;
      double lower = std::numeric_limits<double>::infinity();
      // An obstacle inside a solid primitive of the body is in contact wherever the patches are.
      for (size_t i = 0; i < body.geometry->shapes.size(); ++i) {
        const internal::ShapeGeometry& g = body.geometry->shapes[i];
        if (g.shape.type != model::ShapeType::kMesh &&
            internal::InsidePrimitive(g.shape,
                                      (X_body[b] * g.X_body_shape).inverse() * p.ref_point)) {
          lower = -std::numeric_limits<double>::infinity();
        }
      }
      for (int k = body.sphere_begin; k < body.sphere_end; ++k) {
        for (int q = first_patch_[k]; q < end_patch_[k]; ++q) {
          const Eigen::Vector3d w = X_body[b] * Eigen::Vector3d(px_[q], py_[q], pz_[q]);
          lower = std::min(lower, std::sqrt(internal::Distance2(p, w.x(), w.y(), w.z())) - pr_[q]);
        }
      }
      candidates.emplace_back(lower, static_cast<int>(b), static_cast<int>(pi));
    }
  }
  std::sort(candidates.begin(), candidates.end());
  double best = std::numeric_limits<double>::infinity();
  for (const auto& [lower, b, pi] : candidates) {
    if (lower >= best) break;
    const CheckPrim& p = prims_[pi];
    const auto& shapes = bodies_[b].geometry->shapes;
    for (const internal::ShapeGeometry& g : shapes) {
      const double d =
          internal::SignedDistance(g.fcl.get(), X_body[b] * g.X_body_shape, p.fcl, p.X_base_shape);
      if (d < best) {
        best = d;
        if (closest != nullptr) {
          closest->link = bodies_[b].name;
          closest->obstacle = obstacle_names_[p.obstacle];
          closest->penetration = std::max(0.0, -d);
        }
      }
    }
  }
  return best;
}

double CollisionChecker::DisplacementBound(const Eigen::VectorXd& dq) const {
  CELL_DEMAND(dq.size() == lever_.size());
  return dq.cwiseAbs().dot(lever_);
}

}  // namespace cell::motion
