// Rotational symmetries of a part mesh: candidate rotations about axes through the centroid
// are tested by moving probe points of the surface and measuring their exact distance to the
// mesh (a triangle grid bounds the search to the acceptance radius).
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <unordered_map>
#include <vector>

#include "Eigen/Eigenvalues"
#include "services/perception/core/model_internal.h"

namespace cell::perception::internal {
namespace {

// Closest point on triangle abc to p (Ericson, Real-Time Collision Detection, 5.1.5).
Eigen::Vector3d ClosestOnTriangle(const Eigen::Vector3d& p, const Eigen::Vector3d& a,
                                  const Eigen::Vector3d& b, const Eigen::Vector3d& c) {
  const Eigen::Vector3d ab = b - a, ac = c - a, ap = p - a;
  const double d1 = ab.dot(ap), d2 = ac.dot(ap);
  if (d1 <= 0 && d2 <= 0) return a;
  const Eigen::Vector3d bp = p - b;
  const double d3 = ab.dot(bp), d4 = ac.dot(bp);
  if (d3 >= 0 && d4 <= d3) return b;
  const double vc = d1 * d4 - d3 * d2;
  if (vc <= 0 && d1 >= 0 && d3 <= 0) return a + d1 / (d1 - d3) * ab;
  const Eigen::Vector3d cp = p - c;
  const double d5 = ab.dot(cp), d6 = ac.dot(cp);
  if (d6 >= 0 && d5 <= d6) return c;
  const double vb = d5 * d2 - d1 * d6;
  if (vb <= 0 && d2 >= 0 && d6 <= 0) return a + d2 / (d2 - d6) * ac;
  const double va = d3 * d6 - d5 * d4;
  if (va <= 0 && (d4 - d3) >= 0 && (d5 - d6) >= 0) {
    return b + (d4 - d3) / ((d4 - d3) + (d5 - d6)) * (c - b);
  }
  const double denom = 1.0 / (va + vb + vc);
  return a + ab * (vb * denom) + ac * (vc * denom);
}

/// Triangles bucketed by the grid cells their bounding boxes overlap.
class TriangleGrid {
 public:
  TriangleGrid(const model::TriangleMesh& mesh, double cell) : mesh_(mesh), cell_(cell) {
    for (size_t i = 0; i < mesh.triangles.size(); ++i) {
      Eigen::Vector3d lo = Vertex(i, 0), hi = lo;
      for (int k = 1; k < 3; ++k) {
        lo = lo.cwiseMin(Vertex(i, k));
        hi = hi.cwiseMax(Vertex(i, k));
      }
      const Eigen::Vector3i c0 = CellOf(lo), c1 = CellOf(hi);
      for (int z = c0.z(); z <= c1.z(); ++z) {
        for (int y = c0.y(); y <= c1.y(); ++y) {
          for (int x = c0.x(); x <= c1.x(); ++x) cells_[Key({x, y, z})].push_back(i);
        }
      }
    }
  }

  /// Distance from p to the mesh, or `cap` when no triangle is within `cap` (<= cell).
  double Distance(const Eigen::Vector3d& p, double cap) const {
    double best2 = cap * cap;
    const Eigen::Vector3i c = CellOf(p);
    for (int dz = -1; dz <= 1; ++dz) {
      for (int dy = -1; dy <= 1; ++dy) {
        for (int dx = -1; dx <= 1; ++dx) {
          auto it = cells_.find(Key(c + Eigen::Vector3i(dx, dy, dz)));
          if (it == cells_.end()) continue;
          for (size_t t : it->second) {
            const Eigen::Vector3d q =
                ClosestOnTriangle(p, Vertex(t, 0), Vertex(t, 1), Vertex(t, 2));
            best2 = std::min(best2, (q - p).squaredNorm());
          }
        }
      }
    }
    return std::sqrt(best2);
  }

 private:
  Eigen::Vector3d Vertex(size_t t, int k) const {
    return mesh_.vertices[mesh_.triangles[t][k]].cast<double>();
  }
  Eigen::Vector3i CellOf(const Eigen::Vector3d& p) const {
    return Eigen::Vector3i(static_cast<int>(std::floor(p.x() / cell_)),
                           static_cast<int>(std::floor(p.y() / cell_)),
                           static_cast<int>(std::floor(p.z() / cell_)));
  }
  static uint64_t Key(const Eigen::Vector3i& c) {
    auto u = [](int v) { return static_cast<uint64_t>(static_cast<uint32_t>(v) & 0x1fffffu); };
    return (u(c.x()) << 42) | (u(c.y()) << 21) | u(c.z());
  }

  const model::TriangleMesh& mesh_;
  double cell_;
  std::unordered_map<uint64_t, std::vector<size_t>> cells_;
};

Eigen::Isometry3d RotationAbout(const Eigen::Vector3d& axis, double angle,
                                const Eigen::Vector3d& centroid) {
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.linear() = Eigen::AngleAxisd(angle, axis.normalized()).toRotationMatrix();
  X.translation() = centroid - X.linear() * centroid;  // rotation about the centroid's axis
  return X;
}

bool SameTransform(const Eigen::Isometry3d& a, const Eigen::Isometry3d& b, double length) {
  return (a.linear() - b.linear()).norm() < 1e-6 &&
         (a.translation() - b.translation()).norm() < 1e-6 * std::max(1.0, length);
}

}  // namespace

std::vector<Eigen::Isometry3d> FindSymmetries(const model::TriangleMesh& mesh, const Cloud& probe,
                                              const Eigen::Vector3d& centroid,
                                              double sampling_distance) {
  const double d = sampling_distance;
  const double outlier = 0.25 * d;
  const double max_mean = 0.05 * d;
  const size_t max_outliers = probe.size() / 200;  // 0.5 %
  const TriangleGrid grid(mesh, outlier);

  auto accepted = [&](const Eigen::Isometry3d& X) {
    double sum = 0.0;
    size_t outliers = 0;
    for (const Eigen::Vector3f& p : probe.points) {
      const double dist = grid.Distance(X * p.cast<double>(), outlier);
      sum += dist;
      if (dist >= outlier && ++outliers > max_outliers) return false;
    }
    return sum / static_cast<double>(probe.size()) < max_mean;
  };

  // Candidate axes: principal axes of the surface, then P's axes; near-duplicates dropped.
  const MeshStats stats = ComputeMeshStats(mesh);
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eigen(stats.covariance);
  std::vector<Eigen::Vector3d> axes;
  for (int k = 0; k < 3; ++k) axes.push_back(eigen.eigenvectors().col(k).normalized());
  for (int k = 0; k < 3; ++k) axes.push_back(Eigen::Vector3d::Unit(k));
  std::vector<Eigen::Vector3d> unique_axes;
  for (const Eigen::Vector3d& a : axes) {
    bool seen = false;
    for (const Eigen::Vector3d& u : unique_axes) seen = seen || std::abs(a.dot(u)) > std::cos(0.02);
    if (!seen) unique_axes.push_back(a);
  }

  std::vector<Eigen::Isometry3d> generators;
  constexpr int kContinuousSteps = 36;
  for (const Eigen::Vector3d& axis : unique_axes) {
    // Continuous: a small step and a step coprime with 36 both map the part onto itself.
    if (accepted(RotationAbout(axis, 2 * M_PI / kContinuousSteps, centroid)) &&
        accepted(RotationAbout(axis, 2 * M_PI * 7 / kContinuousSteps, centroid))) {
      generators.push_back(RotationAbout(axis, 2 * M_PI / kContinuousSteps, centroid));
      continue;
    }
    for (int order : {8, 6, 4, 3, 2}) {
      if (accepted(RotationAbout(axis, 2 * M_PI / order, centroid))) {
        generators.push_back(RotationAbout(axis, 2 * M_PI / order, centroid));
        if (order == 8 || order == 4) break;  // 4 and 2 follow from 8 or 4
      }
    }
  }

  // Close the group under composition (a box's three 2-fold axes give 3 elements; a cylinder's
  // 36 steps and its flip give 71). Capped: a sphere would not end.
  const double length = centroid.norm() + d;
  std::vector<Eigen::Isometry3d> group = {Eigen::Isometry3d::Identity()};
  for (size_t i = 0; i < group.size() && group.size() < 4 * kContinuousSteps; ++i) {
    for (const Eigen::Isometry3d& g : generators) {
      Eigen::Isometry3d next = group[i] * g;
      next.linear() = Eigen::Quaterniond(next.linear()).normalized().toRotationMatrix();
      bool seen = false;
      for (const Eigen::Isometry3d& e : group) seen = seen || SameTransform(e, next, length);
      if (!seen) group.push_back(next);
    }
  }
  group.erase(group.begin());
  return group;
}

}  // namespace cell::perception::internal
