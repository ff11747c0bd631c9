#pragma once
// Internal to the PPF estimator (ppf.h): the model table and the quantization shared by model
// building and matching. Not a public header.
//
// Feature of an ordered pair (p1, n1), (p2, n2) with d = p2 - p1 (Drost et al. 2010):
//   F = (|d|, angle(n1, d), angle(n2, d), angle(n1, n2)),
// quantized with step dist_step (the sampling distance) and angle_step = 2π / angle_bins;
// the three angles lie in [0, π] (angle_bins / 2 bins each). Planar pairs (n1 ≈ n2, both
// perpendicular to d) are left out on both sides: on the planes that fill a scene they are
// most pairs, they vote for every position on every planar face of the model and carry no
// pose information a plane-to-plane ICP would not add.
// The table is CSR: offsets[key] .. offsets[key + 1] index `entries`, each the model point i
// (upper 22 bits) and its alpha_m quantized to kAlphaUnits per turn (lower 10 bits).

#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "Eigen/Core"
#include "absl/status/statusor.h"
#include "services/perception/core/pose_estimator.h"

namespace cell::perception::internal {

inline constexpr int kAlphaUnits = 1024;  // fine alpha quantization per turn (10 bits)
inline constexpr uint32_t kPpfVersion = 1;

struct PpfModel {
  float diameter = 0.0f;
  float dist_step = 0.0f;   // m, = sampling_rel · diameter
  int angle_bins = 30;      // alpha bins over 2π; feature angles use angle_bins / 2 over [0, π]
  int n_dist = 0;           // distance bins
  int n_angle = 0;          // bins of each feature angle
  float planar_cos = 0.0f;  // a pair is planar when n1·n2 > planar_cos and |n·d̂| < planar_sin
  float planar_sin = 0.0f;
  int max_bin_entries = 0;               // crowded bins are thinned to this many entries
  std::vector<Eigen::Vector3f> points;   // normal-aware subsampled model, P
  std::vector<Eigen::Vector3f> normals;  // unit, outward
  std::vector<uint32_t> offsets;         // n_keys + 1
  std::vector<uint32_t> entries;         // (i << 10) | alpha_m units
  // Derived (FinalizePpfModel): a bit per key with entries (fits in L1), the rank of each
  // 64-bit word, and the offsets of the occupied keys only, so that the arrays touched per
  // lookup stay in cache.
  std::vector<uint64_t> occupied;
  std::vector<uint32_t> rank;
  std::vector<uint32_t> compact_offsets;

  int n_keys() const { return n_dist * n_angle * n_angle * n_angle; }
  float angle_step() const { return 6.28318530718f / static_cast<float>(angle_bins); }
};

/// Rotation taking the unit normal n to +x (the frame of Drost's alpha).
Eigen::Matrix3f RotationToX(const Eigen::Vector3f& n);
/// atan2 with |error| < 1e-5 rad, in [-π, π].
float FastAtan2(float y, float x);

/// Vidal's normal-aware subsampling: one point per voxel and per group of normals within
/// `max_normal_angle` (rad) of each other, each the mean of its group. Deterministic.
Cloud NormalAwareSubsample(const Cloud& cloud, float voxel, float max_normal_angle);

absl::StatusOr<PpfModel> BuildPpfModel(const Cloud& model_P, double diameter,
                                       const EstimatorParams& params);
/// Computes the derived fields (occupied) from offsets.
void FinalizePpfModel(PpfModel* model);
std::string SerializePpfModel(const PpfModel& model);
/// DATA_LOSS naming what is wrong for a truncated, foreign or inconsistent blob.
absl::StatusOr<PpfModel> ParsePpfModel(std::string_view blob);

/// Tuning of the matching (Estimate); defaults are the ones the tests and benchmarks use.
struct PpfMatchOptions {
  float spread_margin = 0.2f;            // Vidal neighbour bins: residual < margin or > 1 - margin
  int min_votes = 3;                     // a reference point's peak needs this many votes
  float cluster_translation_rel = 0.1f;  // of the diameter
  float cluster_rotation = 0.5236f;      // rad (30°)
};

std::vector<PoseHypothesis> MatchPpf(const PpfModel& model, const PreparedScene& scene,
                                     const EstimateRequest& request,
                                     const PpfMatchOptions& options);

}  // namespace cell::perception::internal
