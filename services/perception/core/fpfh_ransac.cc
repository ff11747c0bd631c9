// FPFH + RANSAC estimator (fpfh_ransac.h): model building, Estimate, and the CELLFPF1 blob.
// The PCL calls are in fpfh_pcl.cc.
//
// Blob layout (little-endian): "CELLFPF1", u32 format version, settings (f32 sampling,
// feature_radius, max_correspondence, inlier_fraction, similarity; i32 randomness, samples,
// iterations, rounds; u32 seed), f64 diameter, u32 n, n x (3 f32 point, 3 f32 normal, 33 f32
// FPFH), u64 FNV-1a of everything before it.
#include <cmath>
#include <cstdint>
#include <cstring>
#include <string>

#include "absl/strings/str_cat.h"
#include "services/perception/core/fpfh_internal.h"
#include "services/perception/core/fpfh_ransac.h"

namespace cell::perception {
namespace {

using internal::FpfhDescriptor;
using internal::FpfhSettings;

constexpr uint32_t kVersion = 1;
constexpr int kMinPoints = 10;

uint64_t Fnv1a(std::string_view bytes) {
  uint64_t h = 1469598103934665603ull;
  for (unsigned char c : bytes) {
    h ^= c;
    h *= 1099511628211ull;
  }
  return h;
}

template <typename T>
void Put(std::string& out, T v) {
  char b[sizeof(T)];
  std::memcpy(b, &v, sizeof(T));
  out.append(b, sizeof(T));
}

class Reader {
 public:
  explicit Reader(std::string_view data) : data_(data) {}
  template <typename T>
  bool Get(T* v) {
    if (data_.size() - pos_ < sizeof(T)) return false;
    std::memcpy(v, data_.data() + pos_, sizeof(T));
    pos_ += sizeof(T);
    return true;
  }
  size_t remaining() const { return data_.size() - pos_; }

 private:
  std::string_view data_;
  size_t pos_ = 0;
};

class FpfhRansacEstimator final : public PoseEstimator {
 public:
  FpfhRansacEstimator(Cloud model, std::vector<FpfhDescriptor> desc, FpfhSettings settings,
                      double diameter)
      : model_(std::move(model)),
        desc_(std::move(desc)),
        settings_(settings),
        diameter_(diameter) {}

  EstimatorKind kind() const override { return EstimatorKind::kFpfhRansac; }

  std::vector<PoseHypothesis> Estimate(const PreparedScene& scene,
                                       const EstimateRequest& request) const override {
    std::vector<PoseHypothesis> out;
    if (!scene.cloud.has_normals() || request.max_hypotheses <= 0) return out;
    std::vector<int> indices;
    const int n = static_cast<int>(scene.cloud.size());
    for (int i : request.reference_indices) {
      if (i >= 0 && i < n) indices.push_back(i);
    }
    if (!request.reference_indices.empty() && indices.empty()) return out;
    auto scene_desc =
        internal::ComputeFpfh(scene.cloud, indices, settings_.feature_radius, request.threads);
    if (!scene_desc.ok()) return out;
    Cloud subset;
    if (!indices.empty()) {
      subset.points.reserve(indices.size());
      subset.normals.reserve(indices.size());
      for (int i : indices) {
        subset.points.push_back(scene.cloud.points[i]);
        subset.normals.push_back(scene.cloud.normals[i]);
      }
    }
    const Cloud& target = indices.empty() ? scene.cloud : subset;
    auto found = internal::AlignPrerejective(model_, desc_, target, *scene_desc, scene.viewpoint_S,
                                             settings_, request.stop);
    if (!found.ok()) return out;
    for (const internal::RansacHypothesis& h : *found) {
      if (static_cast<int>(out.size()) >= request.max_hypotheses) break;
      out.push_back({h.X_target_source, h.inlier_fraction});
    }
    return out;
  }

  std::string Serialize() const override {
    std::string out(kFpfhMagic);
    Put(out, kVersion);
    const FpfhSettings& s = settings_;
    for (float f :
         {s.sampling, s.feature_radius, s.max_correspondence, s.inlier_fraction, s.similarity}) {
      Put(out, f);
    }
    for (int32_t i : {s.randomness, s.samples, s.iterations, s.rounds}) Put(out, i);
    Put(out, s.seed);
    Put(out, diameter_);
    Put(out, static_cast<uint32_t>(model_.size()));
    for (size_t i = 0; i < model_.size(); ++i) {
      for (int k = 0; k < 3; ++k) Put(out, model_.points[i][k]);
      for (int k = 0; k < 3; ++k) Put(out, model_.normals[i][k]);
      for (float f : desc_[i]) Put(out, f);
    }
    Put(out, Fnv1a(out));
    return out;
  }

 private:
  Cloud model_;  // sampled, in P
  std::vector<FpfhDescriptor> desc_;
  FpfhSettings settings_;
  double diameter_;
};

bool FiniteCloud(const Cloud& c) {
  for (size_t i = 0; i < c.size(); ++i) {
    if (!c.points[i].allFinite() || !c.normals[i].allFinite()) return false;
  }
  return true;
}

}  // namespace

absl::StatusOr<std::unique_ptr<PoseEstimator>> BuildFpfhRansacEstimator(
    const Cloud& model_P, double diameter, const EstimatorParams& params,
    const FpfhRansacOptions& o) {
  if (!model_P.has_normals()) {
    return absl::InvalidArgumentError(absl::StrCat("fpfh model: needs one normal per point (",
                                                   model_P.size(), " points, ",
                                                   model_P.normals.size(), " normals)"));
  }
  if (model_P.size() < static_cast<size_t>(kMinPoints)) {
    return absl::InvalidArgumentError(
        absl::StrCat("fpfh model: ", model_P.size(), " points, at least ", kMinPoints));
  }
  if (!(diameter > 0) || !std::isfinite(diameter)) {
    return absl::InvalidArgumentError(absl::StrCat("fpfh model: diameter ", diameter, " <= 0"));
  }
  if (!(params.sampling_rel > 0) || params.sampling_rel > 1) {
    return absl::InvalidArgumentError(
        absl::StrCat("fpfh model: sampling_rel ", params.sampling_rel, " not in (0, 1]"));
  }
  if (!FiniteCloud(model_P)) {
    return absl::InvalidArgumentError("fpfh model: non-finite point or normal");
  }
  if (o.iterations < 1 || o.rounds < 1 || o.randomness < 1 || !(o.similarity >= 0) ||
      !(o.similarity < 1) || !(o.inlier_fraction >= 0) || !(o.inlier_fraction <= 1) ||
      !(o.feature_radius_rel > 0) || !(o.correspondence_rel > 0)) {
    return absl::InvalidArgumentError(
        "fpfh options: iterations, rounds, randomness >= 1, similarity in [0, 1), "
        "inlier_fraction in [0, 1], radii > 0");
  }
  FpfhSettings s;
  s.sampling = static_cast<float>(params.sampling_rel * diameter);
  s.feature_radius = static_cast<float>(o.feature_radius_rel * s.sampling);
  s.max_correspondence = static_cast<float>(o.correspondence_rel * s.sampling);
  s.inlier_fraction = static_cast<float>(o.inlier_fraction);
  s.similarity = static_cast<float>(o.similarity);
  s.randomness = o.randomness;
  s.iterations = o.iterations;
  s.rounds = o.rounds;
  s.seed = params.seed;
  Cloud sampled = VoxelDownsample(model_P, s.sampling);
  if (sampled.size() < static_cast<size_t>(kMinPoints) || !sampled.has_normals()) {
    return absl::InvalidArgumentError(absl::StrCat("fpfh model: ", sampled.size(),
                                                   " points after sampling at ", s.sampling,
                                                   " m, at least ", kMinPoints));
  }
  auto desc = internal::ComputeFpfh(sampled, {}, s.feature_radius, 2);
  if (!desc.ok()) return desc.status();
  return std::make_unique<FpfhRansacEstimator>(std::move(sampled), std::move(*desc), s, diameter);
}

absl::StatusOr<std::unique_ptr<PoseEstimator>> BuildFpfhRansacEstimator(
    const Cloud& model_P, double diameter, const EstimatorParams& params) {
  return BuildFpfhRansacEstimator(model_P, diameter, params, FpfhRansacOptions{});
}

absl::StatusOr<std::unique_ptr<PoseEstimator>> LoadFpfhRansacEstimator(std::string_view blob) {
  const size_t header = kFpfhMagic.size();
  if (blob.size() < header + sizeof(uint64_t) || blob.substr(0, header) != kFpfhMagic) {
    return absl::DataLossError("fpfh blob: no CELLFPF1 header");
  }
  const std::string_view body = blob.substr(0, blob.size() - sizeof(uint64_t));
  uint64_t checksum = 0;
  std::memcpy(&checksum, blob.data() + body.size(), sizeof(checksum));
  if (checksum != Fnv1a(body)) {
    return absl::DataLossError(absl::StrCat("fpfh blob: checksum mismatch (", blob.size(),
                                            " bytes, truncated or corrupted)"));
  }
  Reader r(body.substr(header));
  uint32_t version = 0, n = 0;
  FpfhSettings s;
  double diameter = 0;
  int32_t ints[4];
  bool ok = r.Get(&version) && r.Get(&s.sampling) && r.Get(&s.feature_radius) &&
            r.Get(&s.max_correspondence) && r.Get(&s.inlier_fraction) && r.Get(&s.similarity);
  for (int32_t& i : ints) ok = ok && r.Get(&i);
  ok = ok && r.Get(&s.seed) && r.Get(&diameter) && r.Get(&n);
  if (!ok || version != kVersion) {
    return absl::DataLossError(absl::StrCat("fpfh blob: bad header (version ", version, ")"));
  }
  s.randomness = ints[0];
  s.samples = ints[1];
  s.iterations = ints[2];
  s.rounds = ints[3];
  constexpr size_t kPerPoint = (3 + 3 + 33) * sizeof(float);
  if (r.remaining() != static_cast<size_t>(n) * kPerPoint || n < kMinPoints || !(s.sampling > 0) ||
      s.iterations < 1 || s.rounds < 1 || s.randomness < 1) {
    return absl::DataLossError(
        absl::StrCat("fpfh blob: ", n, " points do not match ", r.remaining(), " bytes"));
  }
  Cloud model;
  model.points.resize(n);
  model.normals.resize(n);
  std::vector<FpfhDescriptor> desc(n);
  for (uint32_t i = 0; i < n; ++i) {
    for (int k = 0; k < 3; ++k) r.Get(&model.points[i][k]);
    for (int k = 0; k < 3; ++k) r.Get(&model.normals[i][k]);
    for (float& f : desc[i]) r.Get(&f);
  }
  return std::make_unique<FpfhRansacEstimator>(std::move(model), std::move(desc), s, diameter);
}

}  // namespace cell::perception
