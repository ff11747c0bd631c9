// PPF matching: Drost's voting in the local x-axis frame of each scene reference point, with
// Vidal's neighbour-bin lookups and duplicate-vote flags, then pose clustering.
#include <algorithm>
#include <atomic>
#include <cmath>
#include <mutex>
#include <thread>
#include <unordered_map>

#include "Eigen/Geometry"
#include "services/perception/core/ppf_model.h"

namespace cell::perception::internal {
namespace {

constexpr int kLutSize = 4096;

// A reference point's best (model point, alpha) cells.
struct Peak {
  int votes = 0;
  int model_index = 0;
  int alpha_bin = 0;
};

struct Scratch {
  std::vector<uint16_t> acc;  // model point × alpha bin
  std::vector<int> touched;   // acc cells with votes, touched[0 .. n_touched)
  int n_touched = 0;
  std::vector<uint32_t> flags;  // per feature key: bit per scene alpha bin (Vidal)
  std::vector<int> flagged;
};

// Feature bin and its optional neighbour (-1) from a value in bin units.
inline void Spread(float v, int n, float margin, int* a, int* b) {
  int bin = static_cast<int>(v);
  bin = std::clamp(bin, 0, n - 1);
  const float frac = v - static_cast<float>(bin);
  *a = bin;
  *b = -1;
  if (frac < margin && bin > 0) {
    *b = bin - 1;
  } else if (frac > 1.0f - margin && bin + 1 < n) {
    *b = bin + 1;
  }
}

class Matcher {
 public:
  Matcher(const PpfModel& model, const PreparedScene& scene, const PpfMatchOptions& options)
      : m_(model), scene_(scene), o_(options) {
    const NeighbourGrid& grid = scene.grid;
    points_ = &grid.sorted_points();
    normals_.resize(grid.order().size());
    for (size_t k = 0; k < normals_.size(); ++k) normals_[k] = scene.cloud.normals[grid.order()[k]];
    const float inv_step = 1.0f / m_.angle_step();
    for (int k = 0; k < kLutSize; ++k) {
      const double c = -1.0 + 2.0 * (k + 0.5) / kLutSize;
      lut_[k] = static_cast<float>(std::acos(c)) * inv_step;
    }
  }

  const std::vector<Eigen::Vector3f>& points() const { return *points_; }
  const std::vector<Eigen::Vector3f>& normals() const { return normals_; }

  void InitScratch(Scratch* s) const {
    s->acc.assign(m_.points.size() * m_.angle_bins, 0);
    s->flags.assign(m_.compact_offsets.size(), 0);
    s->touched.assign(s->acc.size(), 0);
    s->flagged.reserve(1 << 14);
  }

  float Angle(float c) const {
    const int k = static_cast<int>((c + 1.0f) * (0.5f * kLutSize));
    return lut_[std::clamp(k, 0, kLutSize - 1)];
  }

  // Votes of the reference point at grid position `a`; returns its best cell.
  Peak Vote(int a, int pair_step, Scratch* s) const {
    const std::vector<Eigen::Vector3f>& sp = *points_;
    const Eigen::Vector3f p1 = sp[a], n1 = normals_[a];
    const Eigen::Matrix3f R = RotationToX(n1);
    const Eigen::Vector3f ry = R.row(1).transpose(), rz = R.row(2).transpose();
    const float max_d2 = m_.diameter * m_.diameter * 1.1025f;
    const float min_d2 = 1e-12f;
    const float inv_dstep = 1.0f / m_.dist_step;
    const int na = m_.n_angle, nb = m_.angle_bins;
    const float margin = o_.spread_margin;
    const uint32_t* offsets = m_.compact_offsets.data();
    const uint32_t* rank = m_.rank.data();
    const uint32_t* entries = m_.entries.data();
    const uint64_t* occupied = m_.occupied.data();
    uint16_t* acc = s->acc.data();
    uint32_t* flags = s->flags.data();
    int best = 0, best_idx = -1;
    int* touched = s->touched.data();
    int n_touched = 0;
    scene_.grid.ForEachRange(p1, m_.diameter * 1.05f, [&](int begin, int end) {
      for (int k = begin + (pair_step - begin % pair_step) % pair_step; k < end; k += pair_step) {
        const Eigen::Vector3f d = sp[k] - p1;
        const float d2 = d.squaredNorm();
        if (d2 > max_d2 || d2 < min_d2) continue;
        const Eigen::Vector3f& n2 = normals_[k];
        const float inv = 1.0f / std::sqrt(d2);
        const float c2 = n1.dot(d) * inv, c3 = n2.dot(d) * inv, c4 = n1.dot(n2);
        if (c4 > m_.planar_cos && std::fabs(c2) < m_.planar_sin && std::fabs(c3) < m_.planar_sin) {
          continue;
        }
        int d0, d1, a0, a1, b0, b1, e0, e1;
        Spread(d2 * inv * inv_dstep, m_.n_dist, margin, &d0, &d1);
        Spread(Angle(c2), na, margin, &a0, &a1);
        Spread(Angle(c3), na, margin, &b0, &b1);
        Spread(Angle(c4), na, margin, &e0, &e1);
        const float alpha = FastAtan2(rz.dot(d), ry.dot(d));  // [-π, π]
        const int as = static_cast<int>((alpha + 3.14159265f) * (kAlphaUnits / 6.2831853f)) &
                       (kAlphaUnits - 1);
        const uint32_t bit = 1u << ((as * nb) >> 10);
        const int dv[2] = {d0, d1}, av[2] = {a0, a1}, bv[2] = {b0, b1}, ev[2] = {e0, e1};
        for (int i0 = 0; i0 < 2 && dv[i0] >= 0; ++i0) {
          for (int i1 = 0; i1 < 2 && av[i1] >= 0; ++i1) {
            const int k1 = (dv[i0] * na + av[i1]) * na;
            for (int i2 = 0; i2 < 2 && bv[i2] >= 0; ++i2) {
              const int k2 = (k1 + bv[i2]) * na;
              for (int i3 = 0; i3 < 2 && ev[i3] >= 0; ++i3) {
                const int key = k2 + ev[i3];
                const uint64_t word = occupied[key >> 6];
                if (!((word >> (key & 63)) & 1)) continue;
                const int ci = static_cast<int>(rank[key >> 6]) +
                               __builtin_popcountll(word & ((uint64_t{1} << (key & 63)) - 1));
                const uint32_t o0 = offsets[ci], o1 = offsets[ci + 1];
                if (flags[ci] & bit) continue;
                if (flags[ci] == 0) s->flagged.push_back(ci);
                flags[ci] |= bit;
                for (uint32_t o = o0; o < o1; ++o) {
                  const uint32_t e = entries[o];
                  const int bin = (((as - static_cast<int>(e & 1023u)) & 1023) * nb) >> 10;
                  const int idx = static_cast<int>(e >> 10) * nb + bin;
                  uint16_t& v = acc[idx];
                  if (v == 0) touched[n_touched++] = idx;
                  if (v != 0xFFFF) ++v;
                  if (v > best) {
                    best = v;
                    best_idx = idx;
                  }
                }
              }
            }
          }
        }
      }
    });
    Peak peak;
    if (best_idx >= 0) {
      peak.votes = best;
      peak.model_index = best_idx / nb;
      peak.alpha_bin = best_idx % nb;
    }
    for (int t = 0; t < n_touched; ++t) acc[touched[t]] = 0;
    for (int key : s->flagged) flags[key] = 0;
    s->flagged.clear();
    return peak;
  }

  Eigen::Isometry3d Pose(int a, const Peak& peak) const {
    const Eigen::Matrix3f Rs = RotationToX(normals_[a]);
    const Eigen::Matrix3f Rm = RotationToX(m_.normals[peak.model_index]);
    const float alpha = (static_cast<float>(peak.alpha_bin) + 0.5f) * m_.angle_step();
    const Eigen::Matrix3f R =
        Rs.transpose() * Eigen::AngleAxisf(alpha, Eigen::Vector3f::UnitX()).toRotationMatrix() * Rm;
    Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
    X.linear() = R.cast<double>();
    X.translation() = ((*points_)[a] - R * m_.points[peak.model_index]).cast<double>();
    return X;
  }

 private:
  const PpfModel& m_;
  const PreparedScene& scene_;
  const PpfMatchOptions& o_;
  const std::vector<Eigen::Vector3f>* points_;
  std::vector<Eigen::Vector3f> normals_;  // grid order
  float lut_[kLutSize];
};

struct Candidate {
  Eigen::Isometry3d X;
  int votes;
  int order;
};

struct Cluster {
  Eigen::Quaterniond q0;
  Eigen::Vector3d t0;
  Eigen::Vector4d q_sum = Eigen::Vector4d::Zero();
  Eigen::Vector3d t_sum = Eigen::Vector3d::Zero();
  double votes = 0.0;
};

std::vector<PoseHypothesis> ClusterPoses(std::vector<Candidate> cands, double t_th, double r_th,
                                         int max_hypotheses) {
  std::sort(cands.begin(), cands.end(), [](const Candidate& a, const Candidate& b) {
    return a.votes != b.votes ? a.votes > b.votes : a.order < b.order;
  });
  std::vector<Cluster> clusters;
  std::unordered_map<uint64_t, std::vector<int>> cells;
  const double inv = 1.0 / t_th;
  const double cos_half = std::cos(0.5 * r_th);
  auto cell_of = [&](const Eigen::Vector3d& t, int dx, int dy, int dz) {
    return GridKey(static_cast<int>(std::floor(t.x() * inv)) + dx,
                   static_cast<int>(std::floor(t.y() * inv)) + dy,
                   static_cast<int>(std::floor(t.z() * inv)) + dz);
  };
  for (const Candidate& c : cands) {
    const Eigen::Quaterniond q(c.X.linear());
    const Eigen::Vector3d t = c.X.translation();
    int found = -1;
    for (int dx = -1; dx <= 1; ++dx) {
      for (int dy = -1; dy <= 1; ++dy) {
        for (int dz = -1; dz <= 1; ++dz) {
          const auto it = cells.find(cell_of(t, dx, dy, dz));
          if (it == cells.end()) continue;
          for (int id : it->second) {
            if (found >= 0 && id > found) break;
            const Cluster& k = clusters[id];
            if ((k.t0 - t).squaredNorm() > t_th * t_th) continue;
            if (std::fabs(k.q0.dot(q)) < cos_half) continue;
            found = id;
          }
        }
      }
    }
    if (found < 0) {
      found = static_cast<int>(clusters.size());
      clusters.emplace_back();
      clusters.back().q0 = q;
      clusters.back().t0 = t;
      cells[cell_of(t, 0, 0, 0)].push_back(found);
    }
    Cluster& k = clusters[found];
    const double w = c.votes;
    k.q_sum += (k.q0.dot(q) < 0.0 ? -w : w) * q.coeffs();
    k.t_sum += w * t;
    k.votes += w;
  }
  std::vector<int> ids(clusters.size());
  for (size_t i = 0; i < ids.size(); ++i) ids[i] = static_cast<int>(i);
  std::stable_sort(ids.begin(), ids.end(),
                   [&](int a, int b) { return clusters[a].votes > clusters[b].votes; });
  std::vector<PoseHypothesis> out;
  for (int id : ids) {
    if (static_cast<int>(out.size()) >= max_hypotheses) break;
    const Cluster& k = clusters[id];
    PoseHypothesis h;
    Eigen::Quaterniond q;
    q.coeffs() = k.q_sum.normalized();
    h.X_SP.linear() = q.toRotationMatrix();
    h.X_SP.translation() = k.t_sum / k.votes;
    h.votes = k.votes;
    out.push_back(h);
  }
  return out;
}

}  // namespace

std::vector<PoseHypothesis> MatchPpf(const PpfModel& model, const PreparedScene& scene,
                                     const EstimateRequest& request,
                                     const PpfMatchOptions& options) {
  const NeighbourGrid& grid = scene.grid;
  if (!scene.cloud.has_normals() || grid.order().empty() || request.max_hypotheses <= 0) {
    return {};
  }
  const Matcher matcher(model, scene, options);
  std::vector<int> refs;  // grid positions
  if (!request.reference_indices.empty()) {
    std::vector<int> position(scene.cloud.size(), -1);
    for (size_t k = 0; k < grid.order().size(); ++k)
      position[grid.order()[k]] = static_cast<int>(k);
    for (int i : request.reference_indices) {
      if (i >= 0 && i < static_cast<int>(position.size()) && position[i] >= 0) {
        refs.push_back(position[i]);
      }
    }
  } else {
    const int step = std::max(1, request.reference_step);
    for (size_t k = 0; k < grid.order().size(); k += step) refs.push_back(static_cast<int>(k));
  }
  const int pair_step = std::max(1, request.pair_step);
  std::vector<Peak> peaks(refs.size());
  constexpr int kChunk = 8;
  const int n_chunks = static_cast<int>((refs.size() + kChunk - 1) / kChunk);
  std::atomic<int> next{0};
  std::atomic<bool> stopped{false};
  std::mutex stop_mu;
  auto worker = [&]() {
    Scratch scratch;
    matcher.InitScratch(&scratch);
    while (!stopped.load(std::memory_order_relaxed)) {
      const int chunk = next.fetch_add(1);
      if (chunk >= n_chunks) break;
      if (request.stop) {
        std::lock_guard<std::mutex> lock(stop_mu);
        if (request.stop()) {
          stopped = true;
          break;
        }
      }
      const int end = std::min<int>((chunk + 1) * kChunk, static_cast<int>(refs.size()));
      for (int r = chunk * kChunk; r < end; ++r)
        peaks[r] = matcher.Vote(refs[r], pair_step, &scratch);
    }
  };
  const int threads = std::clamp(request.threads, 1, std::max(1, n_chunks));
  std::vector<std::thread> pool;
  for (int t = 1; t < threads; ++t) pool.emplace_back(worker);
  worker();
  for (std::thread& t : pool) t.join();

  std::vector<Candidate> cands;
  for (size_t r = 0; r < refs.size(); ++r) {
    if (peaks[r].votes < options.min_votes) continue;
    cands.push_back({matcher.Pose(refs[r], peaks[r]), peaks[r].votes, static_cast<int>(r)});
  }
  return ClusterPoses(std::move(cands), options.cluster_translation_rel * model.diameter,
                      options.cluster_rotation, request.max_hypotheses);
}

}  // namespace cell::perception::internal
