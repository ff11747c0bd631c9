// Suite `perception` (bench.md): DetectParts (cell::perception::Detector) on simulated bins,
// scored against the simulator's ground truth.
//
// Per scene (perception_scenes.h): the in-process simulator reset with seed + scene, the robot
// walked to the bin station (odometry off by the stop error), the arm at "bin_view", one RGB-D
// capture with the sensor model. The request uses the TRUE camera (intrinsics, X_base_C): a
// perfect calibration is assumed (calibration is issue 8); the bin prior is what the robot
// believes (X_base_odometry⁻¹ · X_W_bin, refine_bin on); the models come from
// sim/assets/parts/bracket/mesh.ply with the grasp approaches of part.yaml.
//
// Keys: scenes, parts, top_pick_success_rate (rank 1 within 2 mm and 1° of a true part, modulo
// the bracket's symmetry; nothing pickable = failure), recall (parts >= 50 % visible matched
// by a pickable instance), recall_with_rejected, time_ms_p50/p95 (wall time of Detect only,
// after one warm-up frame), mean_instances, mean_rejected, stage_ms_mean, failures (capped),
// per_scene. --png-dir writes the detection overlay of every scene.
#include <chrono>
#include <cmath>
#include <filesystem>
#include <map>
#include <memory>

#include "absl/strings/str_format.h"
#include "services/common/model/part_library.h"
#include "services/perception/core/detector.h"
#include "services/perception/core/overlay.h"
#include "services/perception/core/part_model.h"
#include "services/perception/core/segmenter.h"
#include "tools/cell-bench/perception_requests.h"
#include "tools/cell-bench/perception_scenes.h"
#include "tools/cell-bench/perception_score.h"
#include "tools/cell-bench/suite.h"

namespace cell::bench {
namespace {

using namespace perception_bench;  // NOLINT: the suite's own helpers
using Clock = std::chrono::steady_clock;

constexpr size_t kMaxFailures = 50;

struct PerceptionOptions {
  int scenes = 50;
  int parts = 20;
  std::string root = ".";
  std::string png_dir;
  std::string estimator = "ppf";
  std::string cache_dir = "/tmp/cell-bench-perception-cache";
};

int Bad(const std::string& message) {
  std::fprintf(stderr, "cell-bench perception: %s\n", message.c_str());
  return 2;
}

const char* OutcomeName(perception::Outcome o) {
  switch (o) {
    case perception::Outcome::kOk:
      return "ok";
    case perception::Outcome::kNoPartFound:
      return "no part found";
    case perception::Outcome::kNonePickable:
      return "none pickable";
  }
  return "?";
}

absl::StatusOr<std::shared_ptr<const perception::PartModel>> LoadBracket(
    perception::ModelLibrary& library, const std::string& root, perception::EstimatorKind kind,
    Report& report) {
  auto parts = model::PartLibrary::Load(root + "/sim/assets/parts");
  if (!parts.ok()) return parts.status();
  const model::PartType* bracket = parts->Find("bracket");
  if (bracket == nullptr) return absl::NotFoundError("no part 'bracket' in sim/assets/parts");
  auto loaded = library.Load(BracketSpec(*bracket, kind));
  if (!loaded.ok()) return loaded.status();
  report.Set("model_cache_hit", loaded->cache_hit);
  report.Set("model_build_s", loaded->build_time_s);
  report.Set("model_symmetries", loaded->model->symmetries.size());
  return loaded->model;
}

absl::Status WriteOverlay(const BenchScene& s, const perception::DetectResult& result,
                          const perception::PartModel& model, const std::string& dir) {
  std::vector<perception::DrawnPart> drawn;
  for (const perception::Instance& in : result.instances) {
    perception::DrawnPart d;
    d.model = &model;
    d.X_BP = in.X_BP;
    d.rank = in.rank;
    d.rejected = in.rank <= 0 || in.rejection != perception::Rejection::kNone;
    d.label = d.rejected ? perception::RejectionName(in.rejection)
                         : absl::StrFormat("#%d %.2f", in.rank, in.score);
    drawn.push_back(std::move(d));
  }
  auto rgb = perception::DrawDetections(s.image, s.intrinsics, s.X_BC, drawn);
  if (!rgb.ok()) return rgb.status();
  return perception::WritePng(*rgb, s.image.width, s.image.height,
                              absl::StrFormat("%s/scene_%03d.png", dir, s.index));
}

struct SceneRow {
  int index = 0;
  uint64_t seed = 0;
  int in_bin = 0;
  SceneScore score;
  std::string error;  // Detect failed
  std::string outcome;
  double ms = 0.0;
  bool bin_refined = false;
  double stop_error_m = 0.0;
};

int RunPerception(const PerceptionOptions& o, const CommonOptions& c, Report& report) {
  if (o.scenes < 1 || o.scenes > 10000) {
    return Bad(absl::StrFormat("--scenes must lie in [1, 10000], got %d", o.scenes));
  }
  if (o.parts < 1 || o.parts > 60) {
    return Bad(absl::StrFormat("--parts must lie in [1, 60], got %d", o.parts));
  }
  perception::EstimatorKind kind;
  if (o.estimator == "ppf") {
    kind = perception::EstimatorKind::kPpf;
  } else if (o.estimator == "fpfh_ransac") {
    kind = perception::EstimatorKind::kFpfhRansac;
  } else {
    return Bad("--estimator '" + o.estimator + "' unknown (ppf or fpfh_ransac)");
  }
  std::error_code ec;
  if (!std::filesystem::is_regular_file(o.root + "/sim/assets/cell/cell.yaml", ec)) {
    return Bad("--root '" + o.root + "' has no sim/assets/cell/cell.yaml");
  }
  if (!o.png_dir.empty()) {
    std::filesystem::create_directories(o.png_dir, ec);
    if (ec || !std::filesystem::is_directory(o.png_dir)) {
      return Bad("--png-dir '" + o.png_dir + "' cannot be created: " + ec.message());
    }
  }
  auto source = SceneSource::Create(o.root, o.parts, c.seed);
  if (!source.ok()) return Bad("simulator: " + std::string(source.status().message()));
  perception::ModelLibraryOptions lo;
  lo.cache_dir = o.cache_dir;
  perception::ModelLibrary library(lo);
  auto model = LoadBracket(library, o.root, kind, report);
  if (!model.ok()) return Bad("model: " + std::string(model.status().message()));
  const perception::PartModel& bracket = **model;
  const std::unique_ptr<perception::Segmenter> segmenter = perception::MakeGeometricSegmenter();
  const perception::Detector detector(library, *segmenter, perception::DetectorConfig());
  const PoseErrorFn error = [&bracket](const Eigen::Isometry3d& est, const Eigen::Isometry3d& t) {
    return perception::SymmetricPoseError(bracket, est, t);
  };
  const Tolerance tolerance;

  std::vector<SceneRow> rows;
  std::vector<double> ms, top_mm, top_deg;
  perception::StageSeconds stages;
  int timed = 0;
  for (int i = 0; i < o.scenes; ++i) {
    auto scene = (*source)->Make(i);
    if (!scene.ok()) {
      std::fprintf(stderr, "cell-bench perception: scene %d: %s\n", i,
                   std::string(scene.status().message()).c_str());
      return 1;
    }
    const perception::DetectRequest request = DetectRequestFor(*scene, kind);
    if (i == 0) (void)detector.Detect(request);  // warm-up: caches, first-touch allocations
    const auto t0 = Clock::now();
    absl::StatusOr<perception::DetectResult> result = detector.Detect(request);
    const double elapsed = std::chrono::duration<double, std::milli>(Clock::now() - t0).count();

    SceneRow row;
    row.index = i;
    row.seed = scene->seed;
    row.in_bin = static_cast<int>(scene->parts.size());
    row.ms = elapsed;
    row.stop_error_m = scene->stop_error_m;
    std::vector<DetectedPose> detected;
    if (result.ok()) {
      row.outcome = OutcomeName(result->outcome);
      row.bin_refined = result->bin_refined;
      for (const perception::Instance& in : result->instances) {
        detected.push_back(
            {in.X_BP, in.rank, in.rank <= 0 || in.rejection != perception::Rejection::kNone});
      }
      ms.push_back(elapsed);
      ++timed;
      stages.preprocess += result->timings.preprocess;
      stages.segmentation += result->timings.segmentation;
      stages.pose += result->timings.pose;
      stages.refine += result->timings.refine;
      stages.verify += result->timings.verify;
      stages.total += result->timings.total;
    } else {
      row.error = "Detect: " + std::string(result.status().message());
      row.outcome = "error";
    }
    row.score = ScoreScene(
        detected, scene->parts, error, tolerance,
        result.ok() ? (result->outcome == perception::Outcome::kNoPartFound ? "no part found"
                                                                            : "none pickable")
                    : row.error);
    if (row.score.has_top) {
      top_mm.push_back(row.score.top_translation * 1e3);
      top_deg.push_back(row.score.top_rotation * 180.0 / M_PI);
    }
    if (!o.png_dir.empty() && result.ok()) {
      if (absl::Status st = WriteOverlay(*scene, *result, bracket, o.png_dir); !st.ok()) {
        std::fprintf(stderr, "cell-bench perception: %s\n", std::string(st.message()).c_str());
        return 1;
      }
    }
    std::fprintf(
        stderr,
        "perception scene %d/%d (seed %llu): %d in bin, %d >= 50%% visible, %d pickable "
        "+ %d rejected, top %s, found %d/%d, %.1f ms\n",
        i + 1, o.scenes, static_cast<unsigned long long>(row.seed), row.in_bin,
        row.score.visible_parts, row.score.pickable, row.score.rejected,
        row.score.top_ok
            ? ("ok (" + FormatError(row.score.top_translation, row.score.top_rotation) + ")")
                  .c_str()
            : row.score.failure.c_str(),
        row.score.found, row.score.visible_parts, elapsed);
    rows.push_back(std::move(row));
  }

  int top_ok = 0, visible = 0, found = 0, found_rej = 0, pickable = 0, rejected = 0, refined = 0,
      errors = 0;
  std::map<std::string, int> outcomes;
  nlohmann::json failures = nlohmann::json::array();
  nlohmann::json per_scene = nlohmann::json::array();
  for (const SceneRow& r : rows) {
    top_ok += r.score.top_ok;
    visible += r.score.visible_parts;
    found += r.score.found;
    found_rej += r.score.found_with_rejected;
    pickable += r.score.pickable;
    rejected += r.score.rejected;
    refined += r.bin_refined;
    errors += !r.error.empty();
    ++outcomes[r.outcome];
    if (!r.score.top_ok && failures.size() < kMaxFailures) {
      failures.push_back({{"scene", r.index}, {"seed", r.seed}, {"reason", r.score.failure}});
    }
    nlohmann::json s = {{"scene", r.index},
                        {"seed", r.seed},
                        {"parts_in_bin", r.in_bin},
                        {"visible_parts", r.score.visible_parts},
                        {"found", r.score.found},
                        {"pickable", r.score.pickable},
                        {"rejected", r.score.rejected},
                        {"top_ok", r.score.top_ok},
                        {"outcome", r.outcome},
                        {"bin_refined", r.bin_refined},
                        {"stop_error_mm", r.stop_error_m * 1e3},
                        {"time_ms", r.ms}};
    if (r.score.has_top) {
      s["top_error_mm"] = r.score.top_translation * 1e3;
      s["top_error_deg"] = r.score.top_rotation * 180.0 / M_PI;
      s["top_part"] = r.score.top_part;
    }
    per_scene.push_back(s);
  }
  const double n = static_cast<double>(rows.size());
  report.Set("scenes", rows.size());
  report.Set("parts", o.parts);
  report.Set("estimator", o.estimator);
  report.Set("top_pick_success_rate", top_ok / n);
  report.Set("recall", visible > 0 ? static_cast<double>(found) / visible : 0.0);
  report.Set("recall_with_rejected", visible > 0 ? static_cast<double>(found_rej) / visible : 0.0);
  report.Set("time_ms_p50", Percentile(ms, 0.5));
  report.Set("time_ms_p95", Percentile(ms, 0.95));
  report.Set("mean_instances", pickable / n);
  report.Set("mean_rejected", rejected / n);
  report.Set("visible_parts", visible);
  report.Set("top_error_mm_p50", Percentile(top_mm, 0.5));
  report.Set("top_error_deg_p50", Percentile(top_deg, 0.5));
  report.Set("bin_refined_rate", refined / n);
  report.Set("detect_errors", errors);
  report.Set("tolerance_mm", tolerance.translation * 1e3);
  report.Set("tolerance_deg", tolerance.rotation * 180.0 / M_PI);
  report.Set("min_visible_fraction", tolerance.min_visible);
  report.Set("calibration",
             "perfect: the simulator's true camera intrinsics and X_base_C (calibration is "
             "issue 8)");
  report.Set("bin_prior", "X_base_odometry^-1 * X_W_bin after a walk, refine_bin on");
  const double t = timed > 0 ? 1e3 / timed : 0.0;
  report.Set("stage_ms_mean", {{"preprocess", stages.preprocess * t},
                               {"segmentation", stages.segmentation * t},
                               {"pose", stages.pose * t},
                               {"refine", stages.refine * t},
                               {"verify", stages.verify * t},
                               {"total", stages.total * t}});
  nlohmann::json outcome_json = nlohmann::json::object();
  for (const auto& [k, v] : outcomes) outcome_json[k] = v;
  report.Set("outcomes", outcome_json);
  report.Set("failures", failures);
  report.Set("per_scene", per_scene);

  FILE* table = c.json_path == "-" ? stderr : stdout;
  std::fprintf(table, "%5s %6s %6s %7s %8s %8s %-28s %9s\n", "scene", "in_bin", "vis50", "found",
               "pickable", "rejected", "top pick", "ms");
  for (const SceneRow& r : rows) {
    const std::string top = r.score.top_ok
                                ? "ok " + FormatError(r.score.top_translation, r.score.top_rotation)
                                : r.score.failure.substr(0, 28);
    std::fprintf(table, "%5d %6d %6d %7d %8d %8d %-28s %9.1f\n", r.index, r.in_bin,
                 r.score.visible_parts, r.score.found, r.score.pickable, r.score.rejected,
                 top.c_str(), r.ms);
  }
  return errors == static_cast<int>(rows.size()) ? 1 : 0;
}

}  // namespace

SuiteRun AddPerceptionSuite(CLI::App& suite) {
  auto o = std::make_shared<PerceptionOptions>();
  suite.add_option("--scenes", o->scenes, "simulated bins")->capture_default_str();
  suite.add_option("--parts", o->parts, "brackets per bin")->capture_default_str();
  suite.add_option("--root", o->root, "repository root (sim/assets, sim/config)")
      ->capture_default_str();
  suite.add_option("--png-dir", o->png_dir, "write each scene's detection overlay here as PNG");
  suite.add_option("--estimator", o->estimator, "ppf or fpfh_ransac")->capture_default_str();
  suite.add_option("--cache-dir", o->cache_dir, "model cache directory")->capture_default_str();
  return [o](const CommonOptions& c, Report& r) { return RunPerception(*o, c, r); };
}

}  // namespace cell::bench
