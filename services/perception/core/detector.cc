// Detector::Detect: the DetectParts pipeline, stage by stage (see detector.h).
#include "services/perception/core/detector.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <map>
#include <thread>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "absl/strings/str_join.h"
#include "services/common/core/status_macros.h"
#include "services/perception/core/detector_internal.h"
#include "services/perception/core/parallel.h"

namespace cell::perception {
namespace {

using Clock = std::chrono::steady_clock;
double Since(Clock::time_point t) {
  return std::chrono::duration<double>(Clock::now() - t).count();
}

// Points of the pixels with `mask` set (and a known normal).
Cloud GatherPoints(const OrganizedCloud& cloud, const std::vector<uint8_t>& mask) {
  Cloud out;
  for (size_t i = 0; i < cloud.points.size(); ++i) {
    if (!mask[i] || !cloud.valid[i]) continue;
    if (!cloud.normals[i].allFinite()) continue;
    out.points.push_back(cloud.points[i]);
    out.normals.push_back(cloud.normals[i]);
  }
  return out;
}

struct SearchTask {
  int segment = 0;
  const PartModel* model = nullptr;
  const PoseEstimator* estimator = nullptr;
};

}  // namespace

const char* RejectionName(Rejection r) {
  switch (r) {
    case Rejection::kNone:
      return "NONE";
    case Rejection::kLowScore:
      return "LOW_SCORE";
    case Rejection::kOccluded:
      return "OCCLUDED";
    case Rejection::kCovered:
      return "COVERED";
    case Rejection::kFreeSpaceViolation:
      return "FREE_SPACE_VIOLATION";
    case Rejection::kOutsideRoi:
      return "OUTSIDE_ROI";
    case Rejection::kGraspSideHidden:
      return "GRASP_SIDE_HIDDEN";
    case Rejection::kUncertainPose:
      return "UNCERTAIN_POSE";
    case Rejection::kOutOfView:
      return "OUT_OF_VIEW";
  }
  return "UNKNOWN";
}

Detector::Detector(const ModelLibrary& library, const Segmenter& segmenter, DetectorConfig config)
    : library_(library), segmenter_(segmenter), config_(config) {}

absl::StatusOr<const PoseEstimator*> Detector::AlternateEstimator(const PartModel& model,
                                                                  EstimatorKind kind) const {
  const std::string key =
      absl::StrCat(model.part_type, "/", model.digest, "/", static_cast<int>(kind));
  std::lock_guard<std::mutex> lock(mu_);
  auto it = alternates_.find(key);
  if (it != alternates_.end()) return it->second.get();
  EstimatorParams params;
  params.kind = kind;
  CELL_ASSIGN_OR_RETURN(std::unique_ptr<PoseEstimator> built,
                        BuildPoseEstimator(model.points, model.diameter, params));
  const PoseEstimator* raw = built.get();
  alternates_[key] = std::move(built);
  return raw;
}

absl::StatusOr<DetectResult> Detector::Detect(const DetectRequest& r) const {
  const Clock::time_point start = Clock::now();
  CELL_RETURN_IF_ERROR(internal::CheckRequest(r));
  std::vector<std::shared_ptr<const PartModel>> models;
  for (size_t i = 0; i < r.part_types.size(); ++i) {
    std::shared_ptr<const PartModel> m = library_.Find(r.part_types[i]);
    if (m == nullptr) {
      return absl::InvalidArgumentError(
          absl::StrCat("part_types[", i, "]: unknown part type '", r.part_types[i], "'"));
    }
    models.push_back(std::move(m));
  }
  // The estimator of each type: its own, or the one the request forces (built once).
  std::vector<const PoseEstimator*> estimators;
  for (const auto& m : models) {
    if (!r.estimator.has_value() || *r.estimator == m->estimator_kind) {
      estimators.push_back(m->estimator.get());
      continue;
    }
    CELL_ASSIGN_OR_RETURN(const PoseEstimator* e, AlternateEstimator(*m, *r.estimator));
    estimators.push_back(e);
  }
  const auto stopped = [&] { return r.stop && r.stop(); };
  const absl::Status deadline = absl::DeadlineExceededError("DetectParts: deadline reached");
  DetectResult result;

  // 1. Preprocess: the cloud in B, the region of interest, the background removed.
  Clock::time_point t = Clock::now();
  CELL_ASSIGN_OR_RETURN(OrganizedCloud cloud,
                        DepthToCloud(r.image, r.intrinsics, r.X_BC, r.depth_min, r.depth_max));
  std::vector<uint8_t> foreground;
  std::optional<BinRegion> bin = r.bin;
  if (bin.has_value()) {
    if (r.refine_bin) {
      const BinFit fit = RefineBin(cloud, *bin);
      bin->X_B_bin = fit.X_B_bin;
      result.bin_refined = fit.refined;
      result.bin_fit = fit.message;
      if (!fit.refined && fit.floor_seen) {
        // No wall in view (the camera straight above the bin): the floor still gives z.
        bin->X_B_bin.translation() += fit.floor_offset * bin->X_B_bin.linear().col(2);
        result.bin_refined = true;  // in height only: the response's pose is not the request's
        absl::StrAppend(&result.bin_fit, "; floor height from the floor (",
                        absl::StrFormat("%+.1f", 1e3 * fit.floor_offset), " mm)");
      }
    }
    result.X_B_bin = bin->X_B_bin;
    foreground = BinForeground(cloud, *bin);
  } else if (r.X_B_box.has_value()) {
    foreground = BoxForeground(cloud, *r.X_B_box, r.box_size);
  } else {
    foreground = cloud.valid;
  }
  result.valid_depth_fraction =
      internal::ValidDepthFraction(cloud, r.intrinsics, r.X_BC, bin.has_value() ? &*bin : nullptr);
  double max_diameter = 0.0, min_diameter = 1e9;
  for (const auto& m : models) {
    max_diameter = std::max(max_diameter, m->diameter);
    min_diameter = std::min(min_diameter, m->diameter);
  }
  const float vote_voxel =
      config_.voxel > 0.0f ? config_.voxel : static_cast<float>(0.04 * min_diameter);
  result.timings.preprocess = Since(t);
  if (stopped()) return deadline;
  // The fine scene (for ICP and the returned cloud) is built on a second thread while the
  // segmentation runs on this one; its time counts to the segmentation stage.
  PreparedScene fine;
  std::thread fine_thread([&] {
    fine =
        PrepareScene(GatherPoints(cloud, foreground), config_.refine_voxel, 0.012f, cloud.camera_B);
  });
  struct Joiner {
    std::thread& t;
    ~Joiner() {
      if (t.joinable()) t.join();
    }
  } join_fine{fine_thread};

  // 2. Segmentation into instances.
  t = Clock::now();
  SegmentationInput seg_input;
  seg_input.cloud = &cloud;
  seg_input.foreground = &foreground;
  seg_input.image = &r.image;
  CELL_ASSIGN_OR_RETURN(Segmentation seg, segmenter_.Segment(seg_input));
  // Segments are labelled largest first: the first max_segments are searched.
  const int searched = std::min(seg.count, config_.max_segments);
  std::vector<Cloud> segment_points(searched);
  for (size_t i = 0; i < cloud.points.size(); ++i) {
    const int32_t label = seg.labels[i];
    if (label < 1 || label > searched || !foreground[i] || !cloud.valid[i]) continue;
    if (!cloud.normals[i].allFinite()) continue;
    segment_points[label - 1].points.push_back(cloud.points[i]);
    segment_points[label - 1].normals.push_back(cloud.normals[i]);
  }
  std::vector<PreparedScene> prepared(searched);
  internal::ParallelFor(searched, config_.threads, [&](int k) {
    prepared[k] = PrepareScene(segment_points[k], vote_voxel, static_cast<float>(max_diameter),
                               cloud.camera_B);
  });
  std::vector<PreparedScene> segments;
  for (PreparedScene& s : prepared) {
    if (static_cast<int>(s.cloud.size()) >= config_.min_segment_points) {
      segments.push_back(std::move(s));
    }
  }
  fine_thread.join();
  result.timings.segmentation = Since(t);
  if (stopped()) return deadline;

  // 3. Pose hypotheses, one search per segment and part type.
  t = Clock::now();
  std::vector<SearchTask> tasks;
  for (size_t s = 0; s < segments.size(); ++s) {
    for (size_t m = 0; m < models.size(); ++m) {
      tasks.push_back({static_cast<int>(s), models[m].get(), estimators[m]});
    }
  }
  std::vector<std::vector<PoseHypothesis>> hypotheses(tasks.size());
  internal::ParallelFor(static_cast<int>(tasks.size()), config_.threads, [&](int i) {
    if (stopped()) return;
    EstimateRequest er;
    er.max_hypotheses = config_.hypotheses_per_segment;
    er.reference_step = config_.reference_step;
    er.threads = 1;
    er.stop = r.stop;
    hypotheses[i] = tasks[i].estimator->Estimate(segments[tasks[i].segment], er);
  });
  result.timings.pose = Since(t);
  if (stopped()) return deadline;

  // 4. A coarse check of every hypothesis against the depth image (cheap), one per place, and
  // ICP refinement of the survivors against the finer scene.
  t = Clock::now();
  const internal::DepthView view =
      internal::MakeDepthView(r.image, r.intrinsics, r.X_BC, r.depth_min, r.depth_max);
  std::vector<internal::Candidate> coarse;
  for (size_t i = 0; i < tasks.size(); ++i) {
    for (const PoseHypothesis& h : hypotheses[i]) {
      internal::Candidate c;
      c.model = tasks[i].model;
      c.segment = tasks[i].segment;
      c.votes = h.votes;
      c.icp.X_SP = h.X_SP;
      coarse.push_back(std::move(c));
    }
  }
  internal::ParallelFor(static_cast<int>(coarse.size()), config_.threads, [&](int j) {
    internal::Candidate& c = coarse[j];
    const float spacing = static_cast<float>(0.04 * c.model->diameter);
    c.verification = internal::Verify(view, c.model->points, c.icp.X_SP,
                                      std::max(config_.fit_tolerance, vote_voxel), spacing);
    c.centroid_B = c.icp.X_SP * c.model->centroid_P;
  });
  std::vector<internal::Candidate> candidates = internal::Deduplicate(std::move(coarse));
  // Only places whose coarse fit could become pickable are refined; the others are reported
  // (as rejected) with their coarse pose.
  std::vector<int> refine;
  for (size_t j = 0; j < candidates.size(); ++j) {
    if (static_cast<int>(refine.size()) >= config_.max_refined) break;
    if (candidates[j].verification.score >= config_.min_coarse_score) {
      refine.push_back(static_cast<int>(j));
    }
  }
  std::map<const PartModel*, Cloud> icp_models;
  for (const auto& m : models) icp_models[m.get()] = EvenSubsample(m->points, config_.icp_points);
  internal::ParallelFor(static_cast<int>(refine.size()), config_.threads, [&](int k) {
    internal::Candidate& c = candidates[refine[k]];
    IcpParams params;
    params.max_iterations = 15;
    params.max_correspondence = std::max(0.01f, 2.5f * vote_voxel);
    params.final_correspondence = config_.fit_tolerance;
    c.icp = RefineIcp(icp_models.at(c.model), fine, c.icp.X_SP, params);
  });
  result.timings.refine = Since(t);
  if (stopped()) return deadline;

  // 5. Verification against the depth image, de-duplication, ranking.
  t = Clock::now();
  internal::ParallelFor(static_cast<int>(candidates.size()), config_.threads, [&](int j) {
    internal::Candidate& c = candidates[j];
    c.verification = internal::Verify(view, c.model->points, c.icp.X_SP, config_.fit_tolerance,
                                      static_cast<float>(0.04 * c.model->diameter));
    c.centroid_B = c.icp.X_SP * c.model->centroid_P;
  });
  std::vector<internal::Candidate> unique = internal::Deduplicate(std::move(candidates));
  // The best few places (the pick candidates) are polished with every model point.
  const int polish = std::min<int>(config_.polished, unique.size());
  internal::ParallelFor(polish, config_.threads, [&](int j) {
    internal::Candidate& c = unique[j];
    if (c.verification.score < config_.min_coarse_score) return;
    IcpParams params;
    params.max_iterations = 8;
    params.max_correspondence = 2.0f * config_.fit_tolerance;
    params.final_correspondence = config_.fit_tolerance;
    c.icp = RefineIcp(c.model->points, fine, c.icp.X_SP, params);
    c.verification = internal::Verify(view, c.model->points, c.icp.X_SP, config_.fit_tolerance,
                                      static_cast<float>(0.04 * c.model->diameter));
    c.centroid_B = c.icp.X_SP * c.model->centroid_P;
  });
  result.instances = internal::Rank(unique, r, config_, bin.has_value() ? &bin->X_B_bin : nullptr);
  result.timings.verify = Since(t);

  // 6. Outcome, counts, the labelled scene cloud.
  std::map<std::string, int> rejected;
  int pickable = 0;
  for (const Instance& in : result.instances) {
    if (in.rejection == Rejection::kNone) {
      ++pickable;
    } else {
      ++rejected[RejectionName(in.rejection)];
    }
  }
  std::vector<std::string> counts;
  for (const auto& [name, n] : rejected) counts.push_back(absl::StrCat(n, " ", name));
  result.rejected_counts = counts;
  if (!r.include_rejected) {
    result.instances.erase(
        std::remove_if(result.instances.begin(), result.instances.end(),
                       [](const Instance& in) { return in.rejection != Rejection::kNone; }),
        result.instances.end());
  }
  if (unique.empty()) {
    result.outcome = Outcome::kNoPartFound;
    result.message = absl::StrCat("no part found (", segments.size(), " segments searched)");
  } else if (pickable == 0) {
    result.outcome = Outcome::kNonePickable;
    result.message =
        absl::StrCat(unique.size(), " instances, none pickable: ", absl::StrJoin(counts, ", "));
  } else {
    result.outcome = Outcome::kOk;
    result.message = absl::StrCat(pickable, " pickable of ", unique.size(), " instances");
    if (!counts.empty())
      absl::StrAppend(&result.message, "; rejected: ", absl::StrJoin(counts, ", "));
  }
  if (r.want_scene_cloud) {
    std::vector<const PartModel*> instance_models;
    for (const Instance& in : result.instances) {
      const PartModel* m = nullptr;
      for (const auto& mm : models) {
        if (mm->part_type == in.part_type) m = mm.get();
      }
      instance_models.push_back(m);
    }
    const float voxel = r.scene_voxel > 0.0f ? r.scene_voxel : config_.scene_cloud_voxel;
    internal::LabelledSceneCloud(
        fine.cloud, result.instances, instance_models, voxel > config_.refine_voxel ? voxel : 0.0f,
        2.0f * config_.fit_tolerance, &result.scene_cloud, &result.scene_labels);
    for (size_t i = 0; i < result.instances.size(); ++i) {
      result.instances[i].label = static_cast<uint32_t>(i + 1);
    }
  } else {
    for (size_t i = 0; i < result.instances.size(); ++i) {
      result.instances[i].label = static_cast<uint32_t>(i + 1);
    }
  }
  result.timings.total = Since(start);
  return result;
}

}  // namespace cell::perception
