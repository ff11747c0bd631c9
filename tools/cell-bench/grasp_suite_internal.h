#pragma once
// Private pieces of the `grasp` suite shared by grasp_suite.cc (the pipeline) and
// grasp_summary.cc (the report): its options and the record of one scene.
#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include "services/grasp/core/grasp_types.h"
#include "services/grasp/core/planner.h"
#include "services/perception/core/detector.h"
#include "tools/cell-bench/grasp_exec.h"
#include "tools/cell-bench/report.h"

namespace cell::bench::grasp_bench {

struct GraspOptions {
  int scenes = 50;
  int parts = 20;
  std::string root;
  std::string cache_dir = "/tmp/cell-bench-perception-cache";
  std::string grasp_cache_dir = "/tmp/cell-bench-grasp-cache";
  std::string transfer_pose = "bin_view";
  double pick_timeout_s = 20.0;
  double hold_s = 1.0;
  double wall_clearance = 0.005;
  std::string base = "localized";
  double target_margin = 0.0;
  bool reach_sequential = false;
  int rejected = 0;    ///< rejected candidates listed per scene
  int max_shakes = 6;  ///< shakes after NO_GRASP before the scene fails (as config/supervisor.yaml)
  /// Perception's OUT_OF_VIEW threshold (DetectorConfig::max_out_of_view).
  double max_out_of_view = perception::DetectorConfig().max_out_of_view;
  /// The grasp planner's largest approach tilt from straight down, rad
  /// (GraspPlannerConfig::max_approach_tilt; config/grasp.yaml's max_approach_tilt).
  double max_approach_tilt = grasp::GraspPlannerConfig().max_approach_tilt;
};

/// What one scene gave.
struct Row {
  int index = 0;
  uint64_t seed = 0;
  int instances = 0, pickable = 0;
  double detect_ms = 0.0;
  double plan_ms = -1.0, reach_ms = 0.0;  ///< the last PlanGrasps; -1 when it did not run
  std::vector<double> plan_ms_looks;      ///< every PlanGrasps of the scene (one per look)
  std::vector<double> reach_ms_looks;     ///< their reachability times
  int shakes = 0;                         ///< bin shakes after NO_GRASP
  double shake_s = 0.0;                   ///< sim seconds of shaking and settling
  int reach_calls = 0;
  int claimed = 0;  ///< cloud points given to the target (--target-margin)
  size_t cloud_points = 0;
  /// Bin parts (truth at the look) with no detection within 10 mm of them: the planner did
  /// not know them as parts (only as scene points, where the camera saw them).
  std::vector<std::string> undetected;
  grasp::Candidate grasp;  ///< the best one, when there is one
  uint32_t generated = 0, returned = 0;
  std::map<std::string, double> stages;
  std::map<grasp::Rejection, uint32_t> rejections;
  std::vector<grasp::Candidate> rejected;  ///< the first --rejected of them
  std::string grasp_name;
  double grasp_score = 0.0;
  ExecResult exec;
  bool executed = false;
  Failure failure = Failure::kNone;
  std::string reason;
};

/// Fills the report (bench.md "grasp" keys and the suite's own) from every scene's row.
void Summarize(const std::vector<Row>& rows, const GraspOptions& o, Report& report);

}  // namespace cell::bench::grasp_bench
