// Point-cloud primitives: transform, voxel downsampling, PCA normals, the neighbour grid.
#include "services/perception/core/cloud.h"

#include <algorithm>
#include <cmath>
#include <numeric>
#include <thread>

#include "Eigen/Eigenvalues"

namespace cell::perception {

Cloud Transformed(const Cloud& cloud_B, const Eigen::Isometry3d& X_AB) {
  const Eigen::Matrix3f R = X_AB.rotation().cast<float>();
  const Eigen::Vector3f t = X_AB.translation().cast<float>();
  Cloud out;
  out.points.resize(cloud_B.points.size());
  for (size_t i = 0; i < cloud_B.points.size(); ++i) out.points[i] = R * cloud_B.points[i] + t;
  out.normals.resize(cloud_B.normals.size());
  for (size_t i = 0; i < cloud_B.normals.size(); ++i) out.normals[i] = R * cloud_B.normals[i];
  return out;
}

namespace {

// Open-addressing accumulator of voxel sums keyed by the packed voxel key.
struct VoxelSum {
  uint64_t key = ~uint64_t{0};
  Eigen::Vector3f p = Eigen::Vector3f::Zero();
  Eigen::Vector3f n = Eigen::Vector3f::Zero();
  int count = 0;
};

}  // namespace

Cloud EvenSubsample(const Cloud& c, int n) {
  if (n <= 0 || static_cast<int>(c.size()) <= n) return c;
  Cloud out;
  const double step = static_cast<double>(c.size()) / n;
  for (int i = 0; i < n; ++i) {
    const size_t k = static_cast<size_t>(i * step);
    out.points.push_back(c.points[k]);
    if (c.has_normals()) out.normals.push_back(c.normals[k]);
  }
  return out;
}

Cloud VoxelDownsample(const Cloud& cloud, float voxel) {
  Cloud out;
  if (cloud.empty() || !(voxel > 0.0f)) return out;
  const bool normals = cloud.has_normals();
  const float inv = 1.0f / voxel;
  size_t capacity = 1024;
  while (capacity < cloud.size() / 2 + 16) capacity <<= 1;
  std::vector<VoxelSum> table(capacity);
  size_t used = 0;
  uint64_t last_key = ~uint64_t{0};
  VoxelSum* last = nullptr;
  for (size_t i = 0; i < cloud.size(); ++i) {
    const Eigen::Vector3f& p = cloud.points[i];
    if (!p.allFinite()) continue;
    const uint64_t key =
        internal::GridKey(internal::GridCoord(p.x(), inv), internal::GridCoord(p.y(), inv),
                          internal::GridCoord(p.z(), inv));
    if (key != last_key) {
      if (2 * (used + 1) > capacity) {  // grow and rehash
        std::vector<VoxelSum> bigger(capacity * 2);
        for (const VoxelSum& v : table) {
          if (v.count == 0) continue;
          size_t h = (v.key * 0x9E3779B97F4A7C15ull) >> 20;
          while (bigger[h & (2 * capacity - 1)].count != 0) ++h;
          bigger[h & (2 * capacity - 1)] = v;
        }
        table.swap(bigger);
        capacity *= 2;
      }
      size_t h = (key * 0x9E3779B97F4A7C15ull) >> 20;
      while (true) {
        VoxelSum& slot = table[h & (capacity - 1)];
        if (slot.count == 0) {
          slot.key = key;
          ++used;
          last = &slot;
          break;
        }
        if (slot.key == key) {
          last = &slot;
          break;
        }
        ++h;
      }
      last_key = key;
    }
    last->p += p;
    if (normals) last->n += cloud.normals[i];
    ++last->count;
  }
  std::vector<const VoxelSum*> cells;
  cells.reserve(used);
  for (const VoxelSum& v : table) {
    if (v.count > 0) cells.push_back(&v);
  }
  std::sort(cells.begin(), cells.end(),
            [](const VoxelSum* a, const VoxelSum* b) { return a->key < b->key; });
  out.points.reserve(cells.size());
  if (normals) out.normals.reserve(cells.size());
  for (const VoxelSum* v : cells) {
    if (normals) {
      const float norm = v->n.norm();
      if (!(norm > 1e-3f * v->count)) continue;  // opposite normals cancelled
      out.normals.push_back(v->n / norm);
    }
    out.points.push_back(v->p / static_cast<float>(v->count));
  }
  return out;
}

void EstimateNormals(Cloud& cloud, float radius, const Eigen::Vector3f& viewpoint, int threads) {
  Cloud out;
  if (cloud.empty() || !(radius > 0.0f)) {
    cloud = out;
    return;
  }
  const NeighbourGrid grid(cloud.points, radius);
  const std::vector<Eigen::Vector3f>& sorted = grid.sorted_points();
  const float r2 = radius * radius;
  const int n = static_cast<int>(cloud.size());
  std::vector<Eigen::Vector3f> normals(cloud.size());
  std::vector<uint8_t> ok(cloud.size(), 0);
  auto work = [&](int begin, int end) {
    for (int i = begin; i < end; ++i) {
      const Eigen::Vector3f& q = cloud.points[i];
      if (!q.allFinite()) continue;
      // Moments about q (shift-invariant covariance, numerically safe in float).
      Eigen::Vector3f sum = Eigen::Vector3f::Zero();
      Eigen::Matrix3f outer = Eigen::Matrix3f::Zero();
      int count = 0;
      grid.ForEachRange(q, radius, [&](int rb, int re) {
        for (int k = rb; k < re; ++k) {
          const Eigen::Vector3f d = sorted[k] - q;
          if (d.squaredNorm() > r2) continue;
          sum += d;
          outer.noalias() += d * d.transpose();
          ++count;
        }
      });
      if (count < 5) continue;
      const Eigen::Vector3f mean = sum / static_cast<float>(count);
      const Eigen::Matrix3f cov = outer / static_cast<float>(count) - mean * mean.transpose();
      Eigen::SelfAdjointEigenSolver<Eigen::Matrix3f> eig;
      eig.computeDirect(cov);
      Eigen::Vector3f nv = eig.eigenvectors().col(0);
      if (!nv.allFinite() || nv.squaredNorm() < 0.5f) continue;
      nv.normalize();
      if (nv.dot(viewpoint - q) < 0.0f) nv = -nv;
      normals[i] = nv;
      ok[i] = 1;
    }
  };
  threads = std::clamp(threads, 1, 8);
  if (threads == 1 || n < 2000) {
    work(0, n);
  } else {
    std::vector<std::thread> pool;
    const int chunk = (n + threads - 1) / threads;
    for (int t = 1; t < threads; ++t) {
      pool.emplace_back(work, std::min(n, t * chunk), std::min(n, (t + 1) * chunk));
    }
    work(0, std::min(n, chunk));
    for (std::thread& t : pool) t.join();
  }
  out.points.reserve(cloud.size());
  out.normals.reserve(cloud.size());
  for (int i = 0; i < n; ++i) {
    if (!ok[i]) continue;
    out.points.push_back(cloud.points[i]);
    out.normals.push_back(normals[i]);
  }
  cloud = std::move(out);
}

NeighbourGrid::NeighbourGrid(const std::vector<Eigen::Vector3f>& points, float cell)
    : points_(points), cell_(cell > 0.0f ? cell : 1.0f) {
  const int n = static_cast<int>(points.size());
  // Sub-cells for crowded cells: about 8 points per sub-cell on a surface (S² sub-cells per
  // cell), from a first count of the occupied cells.
  {
    std::vector<uint64_t> cells;
    cells.reserve(n);
    const float inv = 1.0f / cell_;
    for (const Eigen::Vector3f& p : points) {
      if (!p.allFinite()) continue;
      cells.push_back(internal::GridKey(internal::GridCoord(p.x(), inv),
                                        internal::GridCoord(p.y(), inv),
                                        internal::GridCoord(p.z(), inv)));
    }
    std::sort(cells.begin(), cells.end());
    const size_t occupied = std::unique(cells.begin(), cells.end()) - cells.begin();
    const double per_cell = occupied > 0 ? static_cast<double>(cells.size()) / occupied : 0.0;
    sub_ = std::clamp(static_cast<int>(std::lround(std::sqrt(per_cell / 8.0))), 1, 8);
  }
  const int S = sub_;
  const float sub_inv = static_cast<float>(S) / cell_;
  auto floordiv = [S](int g) { return g >= 0 ? g / S : -((-g + S - 1) / S); };
  // Key of the cell and index of the sub-cell, both from the sub-cell coordinates (so that
  // queries, which use the same coordinates, agree with the construction bit for bit).
  std::vector<uint64_t> key(n, ~uint64_t{0});
  std::vector<int> sub_of(n, 0);
  for (int i = 0; i < n; ++i) {
    const Eigen::Vector3f& p = points[i];
    if (!p.allFinite()) continue;
    int c[3], s = 0;
    for (int a = 0; a < 3; ++a) {
      const int g = internal::GridCoord(p[a], sub_inv);
      c[a] = floordiv(g);
      s = s * S + (g - c[a] * S);
    }
    key[i] = internal::GridKey(c[0], c[1], c[2]);
    sub_of[i] = s;
  }
  std::vector<int> idx(n);
  std::iota(idx.begin(), idx.end(), 0);
  std::sort(idx.begin(), idx.end(), [&](int a, int b) {
    if (key[a] != key[b]) return key[a] < key[b];
    if (sub_of[a] != sub_of[b]) return sub_of[a] < sub_of[b];
    return a < b;
  });
  while (!idx.empty() && key[idx.back()] == ~uint64_t{0}) idx.pop_back();  // non-finite
  const int s3 = S * S * S;
  for (size_t k = 0; k < idx.size(); ++k) {
    if (k == 0 || key[idx[k]] != key[idx[k - 1]]) keys_.push_back(key[idx[k]]);
  }
  sub_start_.assign(keys_.size() * s3 + 1, static_cast<int>(idx.size()));
  // sub_start_[c * s3 + s] = first grid position of sub-cell s of cell c (or of the next
  // non-empty one).
  int c = -1;
  for (size_t k = 0; k < idx.size(); ++k) {
    if (k == 0 || key[idx[k]] != key[idx[k - 1]]) ++c;
    const size_t slot = static_cast<size_t>(c) * s3 + sub_of[idx[k]];
    if (sub_start_[slot] == static_cast<int>(idx.size())) sub_start_[slot] = static_cast<int>(k);
  }
  for (size_t slot = sub_start_.size() - 1; slot-- > 0;) {
    sub_start_[slot] = std::min(sub_start_[slot], sub_start_[slot + 1]);
  }
  int bits = 1;
  while ((size_t{1} << bits) < 2 * keys_.size() + 2) ++bits;
  hash_.assign(size_t{1} << bits, -1);
  hash_shift_ = 64 - bits;
  for (size_t k = 0; k < keys_.size(); ++k) {
    size_t h = static_cast<size_t>((keys_[k] * 0x9E3779B97F4A7C15ull) >> hash_shift_);
    while (hash_[h] >= 0) h = (h + 1) & (hash_.size() - 1);
    hash_[h] = static_cast<int>(k);
  }
  order_ = std::move(idx);
  sorted_.resize(order_.size());
  for (size_t k = 0; k < order_.size(); ++k) sorted_[k] = points[order_[k]];
}

void NeighbourGrid::Radius(const Eigen::Vector3f& q, float radius, std::vector<int>* out) const {
  const float r2 = radius * radius;
  ForEachRange(q, radius, [&](int begin, int end) {
    for (int k = begin; k < end; ++k) {
      if ((sorted_[k] - q).squaredNorm() <= r2) out->push_back(order_[k]);
    }
  });
}

int NeighbourGrid::Nearest(const Eigen::Vector3f& q, float max_distance, float* distance2) const {
  float best2 = max_distance * max_distance;
  int best = -1;
  ForEachRange(q, max_distance, [&](int begin, int end) {
    for (int k = begin; k < end; ++k) {
      const float d2 = (sorted_[k] - q).squaredNorm();
      if (d2 <= best2 && (best < 0 || d2 < best2 || order_[k] < best)) {
        best2 = d2;
        best = order_[k];
      }
    }
  });
  if (best >= 0 && distance2 != nullptr) *distance2 = best2;
  return best;
}

}  // namespace cell::perception
