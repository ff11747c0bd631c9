// PPF model building (Drost 2010 with Vidal 2018's normal-aware sampling) and its blob.
#include "services/perception/core/ppf_model.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <map>

#include "Eigen/Geometry"
#include "absl/strings/str_cat.h"
#include "services/perception/core/ppf.h"

namespace cell::perception::internal {

Eigen::Matrix3f RotationToX(const Eigen::Vector3f& n) {
  return Eigen::Quaternionf::FromTwoVectors(n, Eigen::Vector3f::UnitX()).toRotationMatrix();
}

float FastAtan2(float y, float x) {
  const float ax = std::fabs(x), ay = std::fabs(y);
  const float mx = std::max(ax, ay), mn = std::min(ax, ay);
  if (mx == 0.0f) return 0.0f;
  const float a = mn / mx, s = a * a;
  // Minimax polynomial for atan on [0, 1] (|error| < 1e-5 rad).
  float r =
      ((((0.0208351f * s - 0.0851330f) * s + 0.1801410f) * s - 0.3302995f) * s + 0.9998660f) * a;
  if (ay > ax) r = 1.57079637f - r;
  if (x < 0.0f) r = 3.14159274f - r;
  return y < 0.0f ? -r : r;
}

Cloud NormalAwareSubsample(const Cloud& cloud, float voxel, float max_normal_angle) {
  const float inv = 1.0f / voxel;
  const float cos_max = std::cos(max_normal_angle);
  struct Group {
    Eigen::Vector3f p = Eigen::Vector3f::Zero(), n = Eigen::Vector3f::Zero(), first_n;
    int count = 0;
  };
  std::map<uint64_t, std::vector<Group>> voxels;
  for (size_t i = 0; i < cloud.size(); ++i) {
    const Eigen::Vector3f& p = cloud.points[i];
    const Eigen::Vector3f& n = cloud.normals[i];
    if (!p.allFinite() || !n.allFinite()) continue;
    std::vector<Group>& groups =
        voxels[GridKey(GridCoord(p.x(), inv), GridCoord(p.y(), inv), GridCoord(p.z(), inv))];
    Group* match = nullptr;
    for (Group& g : groups) {
      if (g.first_n.dot(n) >= cos_max) {
        match = &g;
        break;
      }
    }
    if (match == nullptr) {
      groups.emplace_back();
      match = &groups.back();
      match->first_n = n;
    }
    match->p += p;
    match->n += n;
    ++match->count;
  }
  Cloud out;
  for (const auto& [key, groups] : voxels) {
    for (const Group& g : groups) {
      if (g.n.norm() < 1e-6f) continue;
      out.points.push_back(g.p / static_cast<float>(g.count));
      out.normals.push_back(g.n.normalized());
    }
  }
  return out;
}

absl::StatusOr<PpfModel> BuildPpfModel(const Cloud& model_P, double diameter,
                                       const EstimatorParams& params) {
  if (!model_P.has_normals()) {
    return absl::InvalidArgumentError(absl::StrCat("ppf: model cloud of ", model_P.size(),
                                                   " points has ", model_P.normals.size(),
                                                   " normals (one per point needed)"));
  }
  if (model_P.size() < 10) {
    return absl::InvalidArgumentError(
        absl::StrCat("ppf: model cloud has ", model_P.size(), " points (at least 10)"));
  }
  if (!(diameter > 0.0) || !std::isfinite(diameter)) {
    return absl::InvalidArgumentError(absl::StrCat("ppf: diameter ", diameter, " m not > 0"));
  }
  if (!(params.sampling_rel > 0.0 && params.sampling_rel <= 0.5)) {
    return absl::InvalidArgumentError(
        absl::StrCat("ppf: sampling_rel ", params.sampling_rel, " outside (0, 0.5]"));
  }
  if (params.angle_bins < 4 || params.angle_bins > 32 || params.angle_bins % 2 != 0) {
    return absl::InvalidArgumentError(
        absl::StrCat("ppf: angle_bins ", params.angle_bins, " not an even number in [4, 32]"));
  }
  PpfModel m;
  m.diameter = static_cast<float>(diameter);
  m.dist_step = static_cast<float>(params.sampling_rel * diameter);
  m.angle_bins = params.angle_bins;
  m.n_angle = params.angle_bins / 2;
  m.n_dist = static_cast<int>(std::floor(m.diameter / m.dist_step)) + 2;
  // Planar pairs within one angle step (12° for 30 bins) of coplanar are skipped; noisy scene
  // normals of a plane fall within that.
  const float planar_angle = m.angle_step();
  const int max_bin = 32;
  const float normal_group = 0.5236f;  // Vidal: one point per voxel and 30° normal group
  m.planar_cos = std::cos(planar_angle);
  m.planar_sin = std::sin(planar_angle);
  m.max_bin_entries = max_bin;
  const Cloud sampled = NormalAwareSubsample(model_P, m.dist_step, normal_group);
  if (sampled.size() < 10) {
    return absl::InvalidArgumentError(absl::StrCat(
        "ppf: model subsampled at ", m.dist_step, " m keeps ", sampled.size(),
        " points (at least 10): the model is too small for its diameter ", diameter, " m"));
  }
  if (sampled.size() >= (1u << 22)) {
    return absl::InvalidArgumentError(
        absl::StrCat("ppf: model subsampled to ", sampled.size(), " points (at most 4194303)"));
  }
  m.points = sampled.points;
  m.normals = sampled.normals;
  const int n = static_cast<int>(m.points.size());
  const double angle_step = m.angle_step();
  const float max_dist = m.diameter * 1.05f;
  std::vector<std::pair<uint32_t, uint32_t>> pairs;  // (key, entry)
  pairs.reserve(static_cast<size_t>(n) * n / 2);
  for (int i = 0; i < n; ++i) {
    const Eigen::Vector3f& p1 = m.points[i];
    const Eigen::Vector3f& n1 = m.normals[i];
    const Eigen::Matrix3f R = RotationToX(n1);
    for (int j = 0; j < n; ++j) {
      if (j == i) continue;
      const Eigen::Vector3f d = m.points[j] - p1;
      const float dist = d.norm();
      if (dist < 1e-6f || dist > max_dist) continue;
      const Eigen::Vector3f& n2 = m.normals[j];
      const float c2 = n1.dot(d) / dist, c3 = n2.dot(d) / dist, c4 = n1.dot(n2);
      if (c4 > m.planar_cos && std::fabs(c2) < m.planar_sin && std::fabs(c3) < m.planar_sin) {
        continue;
      }
      auto abin = [&](float c) {
        const int b = static_cast<int>(std::acos(std::clamp<double>(c, -1.0, 1.0)) / angle_step);
        return std::min(b, m.n_angle - 1);
      };
      const int db = std::min(static_cast<int>(dist / m.dist_step), m.n_dist - 1);
      const uint32_t key = static_cast<uint32_t>(
          ((db * m.n_angle + abin(c2)) * m.n_angle + abin(c3)) * m.n_angle + abin(c4));
      const Eigen::Vector3f q = R * d;
      const float alpha = std::atan2(q.z(), q.y());  // [-π, π]
      int units = static_cast<int>(std::lround((alpha + M_PI) / (2.0 * M_PI) * kAlphaUnits));
      units = ((units % kAlphaUnits) + kAlphaUnits) % kAlphaUnits;
      pairs.emplace_back(key, (static_cast<uint32_t>(i) << 10) | static_cast<uint32_t>(units));
    }
  }
  std::sort(pairs.begin(), pairs.end());
  const int n_keys = m.n_keys();
  m.offsets.assign(n_keys + 1, 0);
  m.entries.reserve(pairs.size());
  size_t k = 0;
  for (int key = 0; key < n_keys; ++key) {
    m.offsets[key] = static_cast<uint32_t>(m.entries.size());
    size_t end = k;
    while (end < pairs.size() && pairs[end].first == static_cast<uint32_t>(key)) ++end;
    const size_t count = end - k;
    // A crowded bin is thinned evenly (deterministic stride): it matches too much to tell
    // poses apart and would dominate the voting time.
    const size_t keep = std::min<size_t>(count, m.max_bin_entries);
    for (size_t e = 0; e < keep; ++e) m.entries.push_back(pairs[k + e * count / keep].second);
    k = end;
  }
  m.offsets[n_keys] = static_cast<uint32_t>(m.entries.size());
  FinalizePpfModel(&m);
  return m;
}

void FinalizePpfModel(PpfModel* m) {
  const int n_keys = m->n_keys();
  m->occupied.assign(n_keys / 64 + 1, 0);
  m->rank.assign(m->occupied.size(), 0);
  m->compact_offsets.clear();
  for (int k = 0; k < n_keys; ++k) {
    if ((k & 63) == 0) m->rank[k >> 6] = static_cast<uint32_t>(m->compact_offsets.size());
    if (m->offsets[k + 1] > m->offsets[k]) {
      m->occupied[k >> 6] |= uint64_t{1} << (k & 63);
      m->compact_offsets.push_back(m->offsets[k]);
    }
  }
  m->compact_offsets.push_back(m->offsets[n_keys]);
}

namespace {

template <class T>
void Put(std::string& s, const T& v) {
  s.append(reinterpret_cast<const char*>(&v), sizeof(T));
}
template <class T>
void PutVector(std::string& s, const std::vector<T>& v) {
  Put(s, static_cast<uint64_t>(v.size()));
  s.append(reinterpret_cast<const char*>(v.data()), v.size() * sizeof(T));
}

class Reader {
 public:
  explicit Reader(std::string_view blob) : blob_(blob) {}
  template <class T>
  bool Get(T* v) {
    if (blob_.size() - pos_ < sizeof(T)) return false;
    std::memcpy(v, blob_.data() + pos_, sizeof(T));
    pos_ += sizeof(T);
    return true;
  }
  template <class T>
  bool GetVector(std::vector<T>* v, uint64_t max_count) {
    uint64_t count = 0;
    if (!Get(&count) || count > max_count || (blob_.size() - pos_) / sizeof(T) < count) {
      return false;
    }
    v->resize(count);
    std::memcpy(static_cast<void*>(v->data()), blob_.data() + pos_, count * sizeof(T));
    pos_ += count * sizeof(T);
    return true;
  }
  size_t remaining() const { return blob_.size() - pos_; }

 private:
  std::string_view blob_;
  size_t pos_ = 0;
};

}  // namespace

std::string SerializePpfModel(const PpfModel& m) {
  std::string s(kPpfMagic);
  Put(s, kPpfVersion);
  Put(s, m.diameter);
  Put(s, m.dist_step);
  Put(s, static_cast<int32_t>(m.angle_bins));
  Put(s, static_cast<int32_t>(m.n_dist));
  Put(s, static_cast<int32_t>(m.n_angle));
  Put(s, m.planar_cos);
  Put(s, m.planar_sin);
  Put(s, static_cast<int32_t>(m.max_bin_entries));
  PutVector(s, m.points);
  PutVector(s, m.normals);
  PutVector(s, m.offsets);
  PutVector(s, m.entries);
  return s;
}

absl::StatusOr<PpfModel> ParsePpfModel(std::string_view blob) {
  if (blob.substr(0, kPpfMagic.size()) != kPpfMagic) {
    return absl::DataLossError("ppf blob: missing CELLPPF1 header");
  }
  Reader r(blob.substr(kPpfMagic.size()));
  uint32_t version = 0;
  if (!r.Get(&version)) return absl::DataLossError("ppf blob: truncated before the version");
  if (version != kPpfVersion) {
    return absl::DataLossError(
        absl::StrCat("ppf blob: version ", version, " (this build reads ", kPpfVersion, ")"));
  }
  PpfModel m;
  int32_t angle_bins = 0, n_dist = 0, n_angle = 0, max_bin = 0;
  if (!r.Get(&m.diameter) || !r.Get(&m.dist_step) || !r.Get(&angle_bins) || !r.Get(&n_dist) ||
      !r.Get(&n_angle) || !r.Get(&m.planar_cos) || !r.Get(&m.planar_sin) || !r.Get(&max_bin)) {
    return absl::DataLossError("ppf blob: truncated in the parameters");
  }
  m.angle_bins = angle_bins;
  m.n_dist = n_dist;
  m.n_angle = n_angle;
  m.max_bin_entries = max_bin;
  if (!(m.diameter > 0.0f) || !(m.dist_step > 0.0f) || angle_bins < 4 || angle_bins > 32 ||
      n_angle != angle_bins / 2 || n_dist < 2 || n_dist > 1000) {
    return absl::DataLossError(absl::StrCat("ppf blob: bad parameters (diameter ", m.diameter,
                                            ", angle_bins ", angle_bins, ", n_dist ", n_dist, ")"));
  }
  const uint64_t limit = uint64_t{1} << 40;
  if (!r.GetVector(&m.points, 1u << 22) || !r.GetVector(&m.normals, 1u << 22) ||
      !r.GetVector(&m.offsets, limit) || !r.GetVector(&m.entries, limit)) {
    return absl::DataLossError("ppf blob: truncated in the model arrays");
  }
  if (r.remaining() != 0) {
    return absl::DataLossError(absl::StrCat("ppf blob: ", r.remaining(), " trailing bytes"));
  }
  if (m.points.size() != m.normals.size() || m.points.size() < 10 ||
      m.offsets.size() != static_cast<size_t>(m.n_keys()) + 1 || m.offsets.front() != 0 ||
      m.offsets.back() != m.entries.size()) {
    return absl::DataLossError("ppf blob: inconsistent array sizes");
  }
  for (size_t k = 1; k < m.offsets.size(); ++k) {
    if (m.offsets[k] < m.offsets[k - 1]) return absl::DataLossError("ppf blob: bad offsets");
  }
  for (uint32_t e : m.entries) {
    if ((e >> 10) >= m.points.size()) return absl::DataLossError("ppf blob: bad entry");
  }
  FinalizePpfModel(&m);
  return m;
}

}  // namespace cell::perception::internal
