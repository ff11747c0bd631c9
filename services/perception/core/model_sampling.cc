// Surface statistics, area-uniform sampling, normal-aware thinning and the exact diameter of a
// part mesh.
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <numeric>
#include <random>
#include <tuple>
#include <vector>

#include "services/perception/core/model_internal.h"

namespace cell::perception::internal {
namespace {

// Uniform in [0, 1) from the raw 32-bit output: std::uniform_real_distribution differs
// between standard libraries, and the samples must not (they are cached and compared).
double Uniform(std::mt19937& rng) { return static_cast<double>(rng()) * (1.0 / 4294967296.0); }

Eigen::Vector3d Corner(const model::TriangleMesh& mesh, const Eigen::Vector3i& t, int k) {
  return mesh.vertices[t[k]].cast<double>();
}

}  // namespace

MeshStats ComputeMeshStats(const model::TriangleMesh& mesh) {
  MeshStats stats;
  Eigen::Vector3d weighted = Eigen::Vector3d::Zero();
  for (const Eigen::Vector3i& t : mesh.triangles) {
    const Eigen::Vector3d a = Corner(mesh, t, 0), b = Corner(mesh, t, 1), c = Corner(mesh, t, 2);
    const double area = 0.5 * (b - a).cross(c - a).norm();
    stats.area += area;
    weighted += area * (a + b + c) / 3.0;
    stats.signed_volume += a.dot(b.cross(c)) / 6.0;
  }
  if (stats.area > 0) stats.centroid = weighted / stats.area;
  // Second moment of each triangle about the centroid (exact for a uniform density on it):
  // ∫ x xᵀ dA = A/12 · (Σ v vᵀ + (Σ v)(Σ v)ᵀ) with v the corners relative to the centroid.
  for (const Eigen::Vector3i& t : mesh.triangles) {
    const Eigen::Vector3d a = Corner(mesh, t, 0) - stats.centroid;
    const Eigen::Vector3d b = Corner(mesh, t, 1) - stats.centroid;
    const Eigen::Vector3d c = Corner(mesh, t, 2) - stats.centroid;
    const double area = 0.5 * (b - a).cross(c - a).norm();
    const Eigen::Vector3d s = a + b + c;
    stats.covariance +=
        area / 12.0 *
        (a * a.transpose() + b * b.transpose() + c * c.transpose() + s * s.transpose());
  }
  if (stats.area > 0) stats.covariance /= stats.area;
  return stats;
}

Cloud SampleSurface(const model::TriangleMesh& mesh, int count, uint32_t seed, bool flip) {
  std::vector<double> cumulative(mesh.triangles.size());
  std::vector<Eigen::Vector3f> face_normal(mesh.triangles.size(), Eigen::Vector3f::Zero());
  double total = 0.0;
  for (size_t i = 0; i < mesh.triangles.size(); ++i) {
    const Eigen::Vector3i& t = mesh.triangles[i];
    const Eigen::Vector3d n =
        (Corner(mesh, t, 1) - Corner(mesh, t, 0)).cross(Corner(mesh, t, 2) - Corner(mesh, t, 0));
    const double norm = n.norm();
    total += 0.5 * norm;
    cumulative[i] = total;
    if (norm > 0) face_normal[i] = (n / norm * (flip ? -1.0 : 1.0)).cast<float>();
  }
  Cloud out;
  if (total <= 0 || count <= 0) return out;
  out.points.reserve(count);
  out.normals.reserve(count);
  std::mt19937 rng(seed);
  for (int i = 0; i < count; ++i) {
    const double pick = Uniform(rng) * total;
    const size_t f = std::min<size_t>(
        std::upper_bound(cumulative.begin(), cumulative.end(), pick) - cumulative.begin(),
        cumulative.size() - 1);
    if (face_normal[f].squaredNorm() == 0) continue;  // degenerate (zero area): never picked
    double u = Uniform(rng), v = Uniform(rng);
    if (u + v > 1.0) {
      u = 1.0 - u;
      v = 1.0 - v;
    }
    const Eigen::Vector3i& t = mesh.triangles[f];
    const Eigen::Vector3d a = Corner(mesh, t, 0);
    const Eigen::Vector3d p = a + u * (Corner(mesh, t, 1) - a) + v * (Corner(mesh, t, 2) - a);
    out.points.push_back(p.cast<float>());
    out.normals.push_back(face_normal[f]);
  }
  return out;
}

Cloud ThinNormalAware(const Cloud& dense, float voxel, float max_normal_angle) {
  const float cos_max = std::cos(max_normal_angle);
  using Key = std::tuple<int, int, int>;
  std::vector<std::pair<Key, int>> keyed(dense.size());
  for (size_t i = 0; i < dense.size(); ++i) {
    const Eigen::Vector3f& p = dense.points[i];
    keyed[i] = {Key(static_cast<int>(std::floor(p.x() / voxel)),
                    static_cast<int>(std::floor(p.y() / voxel)),
                    static_cast<int>(std::floor(p.z() / voxel))),
                static_cast<int>(i)};
  }
  std::sort(keyed.begin(), keyed.end());
  struct Cluster {
    Eigen::Vector3f first_normal;
    Eigen::Vector3f sum = Eigen::Vector3f::Zero();
    std::vector<int> members;
  };
  Cloud out;
  std::vector<Cluster> clusters;
  for (size_t begin = 0; begin < keyed.size();) {
    size_t end = begin;
    while (end < keyed.size() && keyed[end].first == keyed[begin].first) ++end;
    clusters.clear();
    for (size_t k = begin; k < end; ++k) {
      const int i = keyed[k].second;
      const Eigen::Vector3f& n = dense.normals[i];
      Cluster* home = nullptr;
      for (Cluster& c : clusters) {
        if (c.first_normal.dot(n) >= cos_max) {
          home = &c;
          break;
        }
      }
      if (home == nullptr) {
        clusters.push_back({n, Eigen::Vector3f::Zero(), {}});
        home = &clusters.back();
      }
      home->sum += dense.points[i];
      home->members.push_back(i);
    }
    for (const Cluster& c : clusters) {
      const Eigen::Vector3f mean = c.sum / static_cast<float>(c.members.size());
      int best = c.members.front();
      for (int i : c.members) {
        if ((dense.points[i] - mean).squaredNorm() < (dense.points[best] - mean).squaredNorm()) {
          best = i;
        }
      }
      out.points.push_back(dense.points[best]);
      out.normals.push_back(dense.normals[best]);
    }
    begin = end;
  }
  return out;
}

double MeshDiameter(const model::TriangleMesh& mesh) {
  std::vector<Eigen::Vector3f> v = mesh.vertices;
  if (v.size() < 2) return 0.0;
  auto less = [](const Eigen::Vector3f& a, const Eigen::Vector3f& b) {
    return std::tie(a.x(), a.y(), a.z()) < std::tie(b.x(), b.y(), b.z());
  };
  std::sort(v.begin(), v.end(), less);
  v.erase(std::unique(v.begin(), v.end()), v.end());
  auto farthest = [&](const Eigen::Vector3f& from, double* d2) {
    size_t best = 0;
    *d2 = -1.0;
    for (size_t i = 0; i < v.size(); ++i) {
      const double d = (v[i] - from).cast<double>().squaredNorm();
      if (d > *d2) {
        *d2 = d;
        best = i;
      }
    }
    return best;
  };
  double d2 = 0.0;
  const size_t a = farthest(v[0], &d2);
  farthest(v[a], &d2);
  double best2 = d2;  // lower bound from the double sweep
  Eigen::Vector3f lo = v[0], hi = v[0];
  for (const Eigen::Vector3f& p : v) {
    lo = lo.cwiseMin(p);
    hi = hi.cwiseMax(p);
  }
  const Eigen::Vector3d centre = 0.5 * (lo + hi).cast<double>();
  // |p - q| > L implies max(|p - c|, |q - c|) > L / 2 for any c: the pair has an endpoint
  // among the far vertices, and each far vertex is checked against all others.
  const double half2 = best2 / 4.0;
  for (const Eigen::Vector3f& p : v) {
    if ((p.cast<double>() - centre).squaredNorm() < half2) continue;
    double far2 = 0.0;
    farthest(p, &far2);
    best2 = std::max(best2, far2);
  }
  return std::sqrt(best2);
}

}  // namespace cell::perception::internal
