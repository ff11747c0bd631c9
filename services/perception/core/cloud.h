#pragma once
// Point clouds of the perception core: positions with optional unit normals, a voxel-grid
// downsampler, normal estimation and a hashed neighbour grid for radius and nearest queries.
// PCL has all of these, but its kd-tree and VoxelGrid are the bottleneck of a 30 ms frame
// budget on two cores (cell-bench pose keeps PCL as the baseline); these are the small,
// cache-friendly versions the estimators and verification share.
//
// Units metres; the frame of a cloud is the caller's (model frame P or robot base frame).
// Thread safety: plain values; NeighbourGrid is immutable after construction (const methods
// may run concurrently).

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <vector>

#include "Eigen/Core"
#include "Eigen/Geometry"

namespace cell::perception {

/// Points with optional unit normals (empty, or one per point).
struct Cloud {
  std::vector<Eigen::Vector3f> points;
  std::vector<Eigen::Vector3f> normals;

  size_t size() const { return points.size(); }
  bool empty() const { return points.empty(); }
  bool has_normals() const { return !points.empty() && normals.size() == points.size(); }
};

/// Applies X_AB to points and normals (cloud given in B, returned in A).
Cloud Transformed(const Cloud& cloud_B, const Eigen::Isometry3d& X_AB);

/// Every k-th point (k fractional) so that about `n` remain, normals kept; all when there are
/// `n` or fewer (or n <= 0).
Cloud EvenSubsample(const Cloud& cloud, int n);

/// One point per occupied voxel of edge `voxel` (> 0): the centroid; the normal is the mean of
/// the voxel's normals, renormalized (dropped with the point when they cancel). Deterministic
/// (output ordered by voxel key).
Cloud VoxelDownsample(const Cloud& cloud, float voxel);

/// Normals by principal component analysis of the neighbours within `radius` (at least 5;
/// points with fewer are removed), oriented toward `viewpoint` (same frame as the cloud), on
/// `threads` threads (the result does not depend on it).
void EstimateNormals(Cloud& cloud, float radius, const Eigen::Vector3f& viewpoint, int threads = 2);

/// A grid of cubic cells for fixed-radius queries, stored as sorted cell keys with CSR
/// arrays (no hashing, no pointers): the points are reordered by (cell, sub-cell) so that a
/// query scans contiguous memory. Cells holding many points (a cell sized for the PPF pairing
/// radius holds hundreds) are split into S³ sub-cells, so small-radius queries (ICP,
/// verification) scan a few sub-cells only. Indices refer to the points given.
class NeighbourGrid {
 public:
  NeighbourGrid() = default;
  /// `cell` > 0, typically the largest query radius. The grid keeps its own copy of the
  /// points (it may be copied and moved freely).
  NeighbourGrid(const std::vector<Eigen::Vector3f>& points, float cell);

  /// Appends to `out` the indices of points within `radius` of `q` (any order).
  void Radius(const Eigen::Vector3f& q, float radius, std::vector<int>* out) const;
  /// Index of the point nearest to `q` within `max_distance`, or -1; its squared distance in
  /// `distance2` when not null.
  int Nearest(const Eigen::Vector3f& q, float max_distance, float* distance2 = nullptr) const;

  /// Calls `f(begin, end)` for ranges [begin, end) into order() / sorted_points() that cover
  /// every point within `radius` of `q` (and others nearby: callers check the distance).
  template <class F>
  void ForEachRange(const Eigen::Vector3f& q, float radius, F&& f) const;

  const std::vector<Eigen::Vector3f>& points() const { return points_; }
  float cell() const { return cell_; }
  /// Original index of the k-th point in grid order.
  const std::vector<int>& order() const { return order_; }
  /// points()[order()[k]] for every k: the points in grid order.
  const std::vector<Eigen::Vector3f>& sorted_points() const { return sorted_; }

 private:
  int FindCell(uint64_t key) const {
    // Open addressing over the cell indices (linear probing, -1 = empty).
    size_t h = static_cast<size_t>((key * 0x9E3779B97F4A7C15ull) >> hash_shift_);
    while (true) {
      const int c = hash_[h];
      if (c < 0) return -1;
      if (keys_[c] == key) return c;
      h = (h + 1) & (hash_.size() - 1);
    }
  }

  std::vector<Eigen::Vector3f> points_;
  float cell_ = 1.0f;
  int sub_ = 1;  // sub-cells per axis
  // Cells sorted by key; the sub-cell s of cell c holds grid-order points
  // sub_start_[c * sub_³ + s] .. sub_start_[c * sub_³ + s + 1].
  std::vector<uint64_t> keys_;
  std::vector<int> hash_ = std::vector<int>(2, -1);
  int hash_shift_ = 63;
  std::vector<int> sub_start_;
  std::vector<int> order_;
  std::vector<Eigen::Vector3f> sorted_;
};

namespace internal {
inline constexpr int kGridBias = 1 << 20;
inline uint64_t GridKey(int x, int y, int z) {
  return (static_cast<uint64_t>(x + kGridBias) << 42) |
         (static_cast<uint64_t>(y + kGridBias) << 21) | static_cast<uint64_t>(z + kGridBias);
}
inline int GridCoord(float v, float inv_cell) {
  const float c = std::floor(v * inv_cell);
  return static_cast<int>(std::clamp(c, -float(kGridBias - 2), float(kGridBias - 2)));
}
}  // namespace internal

template <class F>
void NeighbourGrid::ForEachRange(const Eigen::Vector3f& q, float radius, F&& f) const {
  if (keys_.empty() || !(radius >= 0.0f)) return;
  const int S = sub_;
  const float sub_inv = static_cast<float>(S) / cell_;
  const float sub_cell = cell_ / static_cast<float>(S);
  const float r2 = radius * radius;
  const int s3 = S * S * S;
  auto floordiv = [S](int g) { return g >= 0 ? g / S : -((-g + S - 1) / S); };
  // Squared distance from v to the sub-cell interval g.
  auto gap2 = [&](float v, int g) {
    const float lo = static_cast<float>(g) * sub_cell, hi = lo + sub_cell;
    const float d = v < lo ? lo - v : (v > hi ? v - hi : 0.0f);
    return d * d;
  };
  const int gx0 = internal::GridCoord(q.x() - radius, sub_inv);
  const int gx1 = internal::GridCoord(q.x() + radius, sub_inv);
  const int gy0 = internal::GridCoord(q.y() - radius, sub_inv);
  const int gy1 = internal::GridCoord(q.y() + radius, sub_inv);
  for (int gx = gx0; gx <= gx1; ++gx) {
    const float dx2 = gap2(q.x(), gx);
    const int cx = floordiv(gx), sx = gx - cx * S;
    for (int gy = gy0; gy <= gy1; ++gy) {
      const float dxy2 = dx2 + gap2(q.y(), gy);
      if (dxy2 > r2) continue;
      const int cy = floordiv(gy), sy = gy - cy * S;
      // The sphere's chord along z over this column of sub-cells.
      const float half = std::sqrt(r2 - dxy2);
      const int gz0 = internal::GridCoord(q.z() - half, sub_inv);
      const int gz1 = internal::GridCoord(q.z() + half, sub_inv);
      const int cz0 = floordiv(gz0), cz1 = floordiv(gz1);
      for (int cz = cz0; cz <= cz1; ++cz) {
        const int c = FindCell(internal::GridKey(cx, cy, cz));
        if (c < 0) continue;
        const int a = std::max(gz0 - cz * S, 0), b = std::min(gz1 - cz * S, S - 1);
        const int* row = sub_start_.data() + static_cast<size_t>(c) * s3 + (sx * S + sy) * S;
        if (row[a] < row[b + 1]) f(row[a], row[b + 1]);
      }
    }
  }
}

}  // namespace cell::perception
