// Pose-error metrics: the symmetric pose error (rotation angle and translation modulo the
// model's symmetries) and ADD-S (Hinterstoisser et al. 2012).
//
// ADD-S needs a nearest-neighbour search over the model under the other pose. It works in the
// model frame (the query points are moved by X_b⁻¹ X_a), over a dense voxel-bucket grid of the
// model built per call: a cloud of a few thousand points gives a grid of a few thousand cells,
// and queries expand in Chebyshev shells of cells until the best distance is certain.
// cloud.h's NeighbourGrid answers only within a fixed radius; ADD-S must answer any distance.
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <vector>

#include "services/perception/core/part_model.h"

namespace cell::perception {
namespace {

/// Points bucketed in a dense grid over their bounding box, for exact nearest queries.
class BucketGrid {
 public:
  explicit BucketGrid(const std::vector<Eigen::Vector3f>& points) : points_(points) {
    lo_ = hi_ = points.front();
    for (const Eigen::Vector3f& p : points) {
      lo_ = lo_.cwiseMin(p);
      hi_ = hi_.cwiseMax(p);
    }
    const Eigen::Vector3f extent = (hi_ - lo_).cwiseMax(1e-6f);
    // About two points per occupied cell of a surface: cells ~ n / 2 over the bbox's area.
    const float area =
        2.0f * (extent.x() * extent.y() + extent.y() * extent.z() + extent.z() * extent.x());
    cell_ = std::sqrt(area / std::max<float>(1.0f, points.size() / 2.0f));
    cell_ = std::max(cell_, extent.maxCoeff() / 64.0f);
    for (int k = 0; k < 3; ++k) dims_[k] = std::max(1, static_cast<int>(extent[k] / cell_) + 1);
    const size_t cells = static_cast<size_t>(dims_[0]) * dims_[1] * dims_[2];
    start_.assign(cells + 1, 0);
    std::vector<int> cell_of(points.size());
    for (size_t i = 0; i < points.size(); ++i) {
      const Eigen::Vector3i c = CellOf(points[i]);
      cell_of[i] = Index(c);
      ++start_[cell_of[i] + 1];
    }
    for (size_t c = 0; c < cells; ++c) start_[c + 1] += start_[c];
    order_.resize(points.size());
    std::vector<int> fill(start_.begin(), start_.end() - 1);
    for (size_t i = 0; i < points.size(); ++i) order_[fill[cell_of[i]]++] = static_cast<int>(i);
  }

  /// Squared distance from q to the nearest point (exact).
  float Nearest2(const Eigen::Vector3f& q) const {
    const Eigen::Vector3f rel = (q - lo_) / cell_;
    const Eigen::Vector3i qc(static_cast<int>(std::floor(rel.x())),
                             static_cast<int>(std::floor(rel.y())),
                             static_cast<int>(std::floor(rel.z())));
    // First shell that can touch the grid.
    int r0 = 0;
    for (int k = 0; k < 3; ++k) r0 = std::max({r0, -qc[k], qc[k] - (dims_[k] - 1)});
    const int r_max = r0 + std::max({dims_[0], dims_[1], dims_[2]});
    float best = std::numeric_limits<float>::infinity();
    for (int r = r0; r <= r_max; ++r) {
      VisitShell(qc, r, q, &best);
      // Every point outside shells 0..r is farther than r cells from q's cell.
      const float bound = static_cast<float>(r) * cell_;
      if (best <= bound * bound) break;
    }
    return best;
  }

 private:
  Eigen::Vector3i CellOf(const Eigen::Vector3f& p) const {
    Eigen::Vector3i c;
    for (int k = 0; k < 3; ++k) {
      c[k] = std::clamp(static_cast<int>((p[k] - lo_[k]) / cell_), 0, dims_[k] - 1);
    }
    return c;
  }
  int Index(const Eigen::Vector3i& c) const {
    return (c.z() * dims_[1] + c.y()) * dims_[0] + c.x();
  }

  void VisitCell(const Eigen::Vector3i& c, const Eigen::Vector3f& q, float* best) const {
    const int idx = Index(c);
    for (int i = start_[idx]; i < start_[idx + 1]; ++i) {
      *best = std::min(*best, (points_[order_[i]] - q).squaredNorm());
    }
  }

  // Cells at Chebyshev distance exactly r from qc, clipped to the grid.
  void VisitShell(const Eigen::Vector3i& qc, int r, const Eigen::Vector3f& q, float* best) const {
    const int z0 = std::max(qc.z() - r, 0), z1 = std::min(qc.z() + r, dims_[2] - 1);
    const int y0 = std::max(qc.y() - r, 0), y1 = std::min(qc.y() + r, dims_[1] - 1);
    const int x0 = std::max(qc.x() - r, 0), x1 = std::min(qc.x() + r, dims_[0] - 1);
    for (int z = z0; z <= z1; ++z) {
      const bool z_face = std::abs(z - qc.z()) == r;
      for (int y = y0; y <= y1; ++y) {
        const bool y_face = std::abs(y - qc.y()) == r;
        if (z_face || y_face) {
          for (int x = x0; x <= x1; ++x) VisitCell({x, y, z}, q, best);
        } else {
          if (qc.x() - r >= 0 && qc.x() - r < dims_[0]) VisitCell({qc.x() - r, y, z}, q, best);
          if (r > 0 && qc.x() + r >= 0 && qc.x() + r < dims_[0]) {
            VisitCell({qc.x() + r, y, z}, q, best);
          }
        }
      }
    }
  }

  const std::vector<Eigen::Vector3f>& points_;
  Eigen::Vector3f lo_, hi_;
  float cell_ = 1.0f;
  int dims_[3] = {1, 1, 1};
  std::vector<int> start_;
  std::vector<int> order_;
};

double RotationAngle(const Eigen::Matrix3d& R) {
  const double c = std::clamp((R.trace() - 1.0) / 2.0, -1.0, 1.0);
  return std::acos(c);
}

}  // namespace

PoseError SymmetricPoseError(const PartModel& model, const Eigen::Isometry3d& X_BP_estimate,
                             const Eigen::Isometry3d& X_BP_truth) {
  PoseError best{0.0, std::numeric_limits<double>::infinity()};
  auto consider = [&](const Eigen::Isometry3d& X_BP) {
    const double angle = RotationAngle(X_BP.linear().transpose() * X_BP_estimate.linear());
    if (angle < best.rotation) {
      best.rotation = angle;
      best.translation = (X_BP_estimate.translation() - X_BP.translation()).norm();
    }
  };
  consider(X_BP_truth);
  for (const Eigen::Isometry3d& X_PPs : model.symmetries) consider(X_BP_truth * X_PPs);
  return best;
}

double AddS(const Cloud& model_P, const Eigen::Isometry3d& X_a, const Eigen::Isometry3d& X_b) {
  if (model_P.empty()) return 0.0;
  const BucketGrid grid(model_P.points);
  // A point p under X_a against the model under X_b: |X_a p - X_b q| = |X_b⁻¹ X_a p - q|.
  const Eigen::Isometry3f T = (X_b.inverse() * X_a).cast<float>();
  double sum = 0.0;
  for (const Eigen::Vector3f& p : model_P.points) sum += std::sqrt(grid.Nearest2(T * p));
  return sum / static_cast<double>(model_P.size());
}

}  // namespace cell::perception
