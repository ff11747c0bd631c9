// Suite `grasp` (bench.md): grasp planning on simulated bins, the best grasp of every scene
// executed in the simulator and judged by its ground truth.
//
// Per scene (seed + scene index): perception_scenes.h makes a settled bin of --parts brackets,
// walks the robot to the bin station (odometry off by the stop error) and captures at
// "bin_view"; the real detector (as in suite `perception`: true camera, bin prior from the
// odometry, refine_bin on) gives the parts, the labelled scene cloud and the refined bin; the
// GraspPlanner plans with an in-process reachability over the motion core (grasp_reach.h:
// ComputeIk with the scene cloud as occupancy). The base pose (and with it the bin and the
// cell's solids) is, by default, where the station's localization puts it (--base localized:
// the true pose, which LocateStation measures to < 1 mm, see suite `perception`); --base
// odometry plans with what the robot believes after the walk (2-3 cm off), --base bin with the
// odometry corrected by the refined bin. The best grasp is executed (grasp_exec.h: PlanPick,
// every segment run in the simulator, transfer to --transfer-pose "bin_view", a 1 s hold)
// and judged: the true part nearest the detected one must be in the gripper after the lift, the
// transfer and the hold, and the robot must have touched nothing. --target-margin also gives
// PlanPick's scene the points near the target's model (see ClaimTargetPoints).
//
// Keys: scenes, parts, grasp_success_rate, time_ms_p50/p95 (PlanGrasps wall time, after one
// warm-up call), reachability_ms_p50/p95 (inside it), time_excl_reachability_ms_p50,
// stage_ms_mean (the planner's stage_seconds), plan_pick_ms_p50/p95, detect_ms_p50,
// candidates_generated_p50, grasps_returned_p50, rejections (summed by reason, most common
// first), failure_kinds, failures [{scene, seed, reason}], per_scene.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <map>
#include <memory>
#include <optional>

#include "absl/strings/str_format.h"
#include "services/common/core/status_macros.h"
#include "services/common/model/part_library.h"
#include "services/grasp/core/gripper.h"
#include "services/grasp/core/planner.h"
#include "services/motion/core/motion_planner.h"
#include "services/perception/core/detector.h"
#include "services/perception/core/part_model.h"
#include "services/perception/core/segmenter.h"
#include "tools/cell-bench/grasp_exec.h"
#include "tools/cell-bench/grasp_reach.h"
#include "tools/cell-bench/grasp_suite_internal.h"
#include "tools/cell-bench/motion_problems.h"
#include "tools/cell-bench/perception_requests.h"
#include "tools/cell-bench/perception_scenes.h"
#include "tools/cell-bench/suite.h"

namespace cell::bench {
namespace {

using namespace grasp_bench;  // NOLINT: the suite's own helpers
using perception_bench::BenchScene;
using perception_bench::SceneSource;
using Clock = std::chrono::steady_clock;

double MsSince(Clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
}

int Bad(const std::string& message) {
  std::fprintf(stderr, "cell-bench grasp: %s\n", message.c_str());
  return 2;
}

// The bracket's perception model, as suite `perception` loads it.
absl::StatusOr<std::shared_ptr<const perception::PartModel>> LoadBracket(
    perception::ModelLibrary& library, const model::PartType& bracket) {
  auto loaded =
      library.Load(perception_bench::BracketSpec(bracket, perception::EstimatorKind::kPpf));
  if (!loaded.ok()) return loaded.status();
  return loaded->model;
}

// What PlanGrasps gets from DetectParts (the gRPC adapters' conversion, in process).
struct Seen {
  std::vector<grasp::PartIn> parts;
  grasp::SceneCloud cloud;
  grasp::Bin bin;
};

Seen Convert(const perception::DetectResult& d, const model::Bin& cell_bin, double clearance) {
  Seen s;
  for (size_t i = 0; i < d.instances.size(); ++i) {
    const perception::Instance& in = d.instances[i];
    grasp::PartIn p;
    p.instance_id = absl::StrFormat("i%d", i + 1);
    p.cloud_label = in.label;
    p.part_type = in.part_type;
    p.X_B_P = in.X_BP;
    p.pickability = in.pickability;
    p.pickable = in.rank > 0 && in.rejection == perception::Rejection::kNone;
    p.position_stddev = in.position_stddev;
    p.rotation_stddev = in.rotation_stddev;
    s.parts.push_back(std::move(p));
  }
  s.cloud.points = d.scene_cloud.points;
  s.cloud.labels = d.scene_labels;
  s.bin.X_B_bin = d.X_B_bin;
  s.bin.inner_size = cell_bin.inner_size;
  s.bin.wall_thickness = cell_bin.wall_thickness;
  s.bin.wall_clearance = clearance;
  return s;
}

// The robot's joint state now (full, as GetJointState reports it).
motion::JointStateIn StartState(const sim::RobotSim& sim) {
  const sim::RobotSnapshot now = sim.Snapshot();
  motion::JointStateIn s;
  s.name = now.joint_names;
  s.position.assign(now.q.data(), now.q.data() + now.q.size());
  return s;
}

class GraspBench {
 public:
  static absl::StatusOr<std::unique_ptr<GraspBench>> Create(const GraspOptions& o, uint64_t seed);
  absl::StatusOr<Row> RunScene(int index);
  /// One look at the bin: detect, plan and, when there is a grasp, execute it (true); false
  /// when there was none (row says why).
  absl::StatusOr<bool> RunLook(const BenchScene& scene, Row& row);

 private:
  GraspBench() = default;
  // PlanGrasps (timed) and its best grasp; false when there is none (row says why).
  absl::StatusOr<bool> Plan(const Seen& seen, MotionReachability& reach, bool warm_up, Row& row,
                            grasp::Candidate* best, Eigen::Vector3d* p_B);

  GraspOptions o_;
  std::unique_ptr<SceneSource> source_;
  std::unique_ptr<perception::ModelLibrary> library_;
  std::shared_ptr<const perception::PartModel> model_;
  std::unique_ptr<perception::Segmenter> segmenter_;
  std::unique_ptr<perception::Detector> detector_;
  std::unique_ptr<motion::MotionPlanner> motion_;
  std::unique_ptr<grasp::GraspPlanner> planner_;
  grasp::Gripper gripper_;
  const model::PartType* bracket_ = nullptr;
  /// The tcp's orientation at --transfer-pose (the slip check carries the part there).
  std::optional<Eigen::Matrix3d> R_B_T_carry_;
};

absl::StatusOr<std::unique_ptr<GraspBench>> GraspBench::Create(const GraspOptions& o,
                                                               uint64_t seed) {
  std::unique_ptr<GraspBench> b(new GraspBench());
  b->o_ = o;
  CELL_ASSIGN_OR_RETURN(b->source_, SceneSource::Create(o.root, o.parts, seed));
  const sim::RobotSim& sim = b->source_->sim();
  b->bracket_ = sim.parts().Find("bracket");
  if (b->bracket_ == nullptr) return absl::NotFoundError("no part 'bracket' in sim/assets/parts");
  perception::ModelLibraryOptions lo;
  lo.cache_dir = o.cache_dir;
  b->library_ = std::make_unique<perception::ModelLibrary>(lo);
  CELL_ASSIGN_OR_RETURN(b->model_, LoadBracket(*b->library_, *b->bracket_));
  b->segmenter_ = perception::MakeGeometricSegmenter();
  perception::DetectorConfig dc;
  dc.max_out_of_view = o.max_out_of_view;
  b->detector_ = std::make_unique<perception::Detector>(*b->library_, *b->segmenter_, dc);
  motion::MotionPlannerConfig mc;
  mc.urdf_path = o.root + "/sim/assets/robot/humanoid.urdf";
  mc.limits_path = o.root + "/sim/assets/robot/limits.yaml";
  mc.cell_path = o.root + "/sim/assets/cell/cell.yaml";
  mc.parts_path = o.root + "/sim/assets/parts";
  mc.seed = seed == 0 ? 1 : seed;
  mc.path_restarts = 3;  // as config/motion.yaml
  mc.carry_velocity_scaling = 0.6;
  mc.carry_acceleration_scaling = 0.25;
  CELL_ASSIGN_OR_RETURN(b->motion_, motion::MotionPlanner::Create(mc));
  CELL_ASSIGN_OR_RETURN(b->gripper_, grasp::GripperFromRobot(sim.robot()));
  grasp::GraspPlannerConfig gc;
  gc.parts_dir = o.root + "/sim/assets/parts";
  gc.model_cache_dir = o.grasp_cache_dir;
  gc.grippers[b->gripper_.name] = b->gripper_;
  gc.max_approach_tilt = o.max_approach_tilt;
  CELL_ASSIGN_OR_RETURN(b->planner_, grasp::GraspPlanner::Create(gc, sim.cell()));
  const auto pose = sim.robot().named_poses().find(o.transfer_pose);
  if (pose == sim.robot().named_poses().end()) {
    return absl::InvalidArgumentError("--transfer-pose '" + o.transfer_pose +
                                      "' is not a named pose of limits.yaml");
  }
  CELL_ASSIGN_OR_RETURN(const Eigen::Isometry3d X_B_T_carry,
                        sim.robot().ForwardKinematics(pose->second, "tcp"));
  b->R_B_T_carry_ = X_B_T_carry.linear();
  return b;
}

absl::StatusOr<bool> GraspBench::Plan(const Seen& seen, MotionReachability& reach, bool warm_up,
                                      Row& row, grasp::Candidate* best, Eigen::Vector3d* p_B) {
  grasp::PlanGraspsIn in;
  in.parts = seen.parts;
  in.cloud = seen.cloud;
  in.gripper = gripper_;
  in.bin = seen.bin;
  in.reachability = &reach;
  in.R_B_T_carry = R_B_T_carry_;
  in.max_rejected_reported = static_cast<uint32_t>(std::max(0, o_.rejected));
  if (warm_up) (void)planner_->PlanGrasps(in);  // first-touch allocations, caches
  reach.ResetStats();
  const auto t0 = Clock::now();
  absl::StatusOr<grasp::PlanGraspsOut> out = planner_->PlanGrasps(in);
  row.plan_ms = MsSince(t0);
  row.plan_ms_looks.push_back(row.plan_ms);
  if (!out.ok()) return out.status();
  row.reach_ms = reach.stats().seconds * 1e3;
  row.reach_ms_looks.push_back(row.reach_ms);
  row.reach_calls = reach.stats().ik_calls;
  row.generated = out->candidates_generated;
  row.returned = static_cast<uint32_t>(out->grasps.size());
  row.stages = out->stage_seconds;
  for (const auto& [why, n] : out->rejection_counts) row.rejections[why] += n;
  row.rejected = out->rejected;
  if (!out->ok || out->grasps.empty()) {
    row.failure = Failure::kNoGrasp;
    row.reason = "no grasp: " + out->message;
    return false;
  }
  *best = out->grasps.front();
  row.grasp_name = best->name;
  row.grasp_score = best->score;
  *p_B = best->X_B_T_grasp.translation();
  for (const grasp::PartIn& p : seen.parts) {
    if (p.instance_id == best->instance_id) *p_B = p.X_B_P.translation();
  }
  return true;
}

absl::StatusOr<Row> GraspBench::RunScene(int index) {
  Row row;
  row.index = index;
  CELL_ASSIGN_OR_RETURN(BenchScene scene, source_->Make(index));
  row.seed = scene.seed;
  // NO_GRASP is the supervisor's cue to shake the bin and look again (architecture.md §6):
  // up to --max-shakes times, then the scene counts as failed.
  for (;;) {
    // Every look starts its own record; only the latencies of every call and the rejection
    // counts add up over the looks.
    row.failure = Failure::kNone;
    row.reason.clear();
    row.rejected.clear();
    row.plan_ms = -1.0;
    row.reach_ms = 0.0;
    row.reach_calls = 0;
    row.generated = row.returned = 0;
    row.stages.clear();
    row.grasp_name.clear();
    row.grasp_score = 0.0;
    CELL_ASSIGN_OR_RETURN(const bool executed, RunLook(scene, row));
    if (executed || row.shakes >= o_.max_shakes) return row;
    sim::RobotSim::ShakeResult shake;
    CELL_ASSIGN_OR_RETURN(scene, source_->ShakeAndLook(scene, &shake));
    ++row.shakes;
    row.shake_s += shake.shake_s + shake.settle_s;
    std::fprintf(stderr,
                 "  scene %d: %s; shook the bin (%d of at most %d, %.1f s) and looks again\n",
                 index + 1, row.reason.substr(0, 60).c_str(), row.shakes, o_.max_shakes,
                 shake.shake_s + shake.settle_s);
  }
}

absl::StatusOr<bool> GraspBench::RunLook(const BenchScene& scene, Row& row) {
  const int index = row.index;
  const perception::DetectRequest request = perception_bench::DetectRequestFor(scene);
  auto t0 = Clock::now();
  CELL_ASSIGN_OR_RETURN(perception::DetectResult detected, detector_->Detect(request));
  row.detect_ms = MsSince(t0);
  Seen seen = Convert(detected, source_->sim().cell().bin, o_.wall_clearance);
  // Localized: the bin where the station's localization puts it (from the bin_view only its
  // floor height is measured; its x and y would come from the odometry).
  if (o_.base == "localized") {
    seen.bin.X_B_bin =
        source_->sim().Truth().X_W_base.inverse() * source_->sim().cell().bin.X_W_bin;
  }
  row.instances = static_cast<int>(seen.parts.size());
  row.cloud_points = seen.cloud.points.size();
  row.pickable = 0;
  for (const grasp::PartIn& p : seen.parts) row.pickable += p.pickable;
  row.undetected.clear();
  {
    const sim::GroundTruth truth = source_->sim().Truth();
    for (const sim::PartTruthValue& t : truth.parts) {
      if (t.location != sim::PartLocationKind::kBin) continue;
      const Eigen::Vector3d p_B = truth.X_W_base.inverse() * t.X_W_part.translation();
      bool seen_it = false;
      for (const grasp::PartIn& p : seen.parts) {
        seen_it = seen_it || (p.X_B_P.translation() - p_B).norm() < 0.01;
      }
      if (!seen_it) row.undetected.push_back(t.id);
    }
  }
  if (seen.parts.empty()) {
    row.failure = Failure::kNoGrasp;
    row.reason = "no grasp: perception found no part (" + detected.message + ")";
    return false;
  }
  sim::RobotSim& sim = source_->sim();
  // The base pose the robot plans with: its odometry, or corrected by the refined bin.
  ExecScene exec_scene;
  exec_scene.X_world_base = sim.Snapshot().X_W_base_odometry;
  if (o_.base == "bin")
    exec_scene.X_world_base = sim.cell().bin.X_W_bin * detected.X_B_bin.inverse();
  if (o_.base == "localized") exec_scene.X_world_base = sim.Truth().X_W_base;
  exec_scene.cloud_B = seen.cloud;
  motion::SceneIn reach_scene;
  reach_scene.X_world_base = exec_scene.X_world_base;
  ReachOptions ro;
  ro.open_width = gripper_.width_max;
  ro.sequential = o_.reach_sequential;
  MotionReachability reach(*motion_, StartState(sim), reach_scene, seen.cloud, ro);
  grasp::Candidate best;
  Eigen::Vector3d p_B = Eigen::Vector3d::Zero();
  CELL_ASSIGN_OR_RETURN(const bool planned,
                        Plan(seen, reach, index == 0 && scene.look == 0, row, &best, &p_B));
  if (!planned) return false;
  if (o_.target_margin > 0 && best.cloud_label != 0) {
    for (const grasp::PartIn& p : seen.parts) {
      if (p.instance_id != best.instance_id) continue;
      row.claimed = ClaimTargetPoints(model_->points.points, p.X_B_P, best.cloud_label,
                                      o_.target_margin, &exec_scene.cloud_B);
    }
  }
  ExecOptions eo;
  eo.transfer_pose = o_.transfer_pose;
  eo.hold_s = o_.hold_s;
  eo.planning.timeout_s = o_.pick_timeout_s;
  eo.planning.seed = scene.seed;
  row.grasp = best;
  CELL_ASSIGN_OR_RETURN(row.exec, ExecuteGrasp(sim, *motion_, best, p_B, exec_scene, eo));
  row.executed = true;
  row.failure = row.exec.failure;
  row.reason = row.exec.reason;
  return true;
}

int RunGrasp(const GraspOptions& given, const CommonOptions& c, Report& report) {
  GraspOptions o = given;
  o.root = cell_motion::FindRoot(o.root);
  if (o.max_shakes < 0 || o.max_shakes > 10) {
    return Bad(absl::StrFormat("--max-shakes must lie in [0, 10], got %d", o.max_shakes));
  }
  if (o.scenes < 1 || o.scenes > 10000) {
    return Bad(absl::StrFormat("--scenes must lie in [1, 10000], got %d", o.scenes));
  }
  if (o.parts < 1 || o.parts > 60) {
    return Bad(absl::StrFormat("--parts must lie in [1, 60], got %d", o.parts));
  }
  if (!(o.hold_s >= 0) || !(o.pick_timeout_s > 0) || !(o.wall_clearance >= 0) ||
      !(o.target_margin >= 0)) {
    return Bad("--hold-s, --wall-clearance and --target-margin must be >= 0, --pick-timeout-s > 0");
  }
  if (!(o.max_out_of_view >= 0 && o.max_out_of_view <= 1)) {
    return Bad(absl::StrFormat("--max-out-of-view must lie in [0, 1], got %g", o.max_out_of_view));
  }
  if (!(o.max_approach_tilt > 0 && o.max_approach_tilt <= M_PI)) {
    return Bad(
        absl::StrFormat("--max-approach-tilt must lie in (0, pi], got %g", o.max_approach_tilt));
  }
  if (o.base != "odometry" && o.base != "bin" && o.base != "localized") {
    return Bad("--base '" + o.base + "' unknown (odometry, bin or localized)");
  }
  std::error_code ec;
  if (!std::filesystem::is_regular_file(o.root + "/sim/assets/cell/cell.yaml", ec)) {
    return Bad("--root '" + o.root + "' has no sim/assets/cell/cell.yaml");
  }
  auto bench = GraspBench::Create(o, c.seed);
  if (!bench.ok()) return Bad(std::string(bench.status().message()));
  std::vector<Row> rows;
  for (int i = 0; i < o.scenes; ++i) {
    absl::StatusOr<Row> row = (*bench)->RunScene(i);
    if (!row.ok()) {
      std::fprintf(stderr, "cell-bench grasp: scene %d: %s\n", i,
                   std::string(row.status().message()).c_str());
      return 1;
    }
    const Row& r = *row;
    std::fprintf(stderr,
                 "grasp scene %d/%d (seed %llu): %d instances (%d pickable), %u candidates, %u "
                 "grasps, PlanGrasps %.1f ms (reach %.1f ms, %d IK calls), PlanPick %.0f ms%s: "
                 "%s\n",
                 i + 1, o.scenes, static_cast<unsigned long long>(r.seed), r.instances, r.pickable,
                 r.generated, r.returned, r.plan_ms, r.reach_ms, r.reach_calls,
                 r.executed ? r.exec.plan_ms : 0.0,
                 r.shakes > 0 ? absl::StrFormat(", after %d shake(s)", r.shakes).c_str() : "",
                 r.failure == Failure::kNone ? "held" : r.reason.c_str());
    rows.push_back(*row);
  }
  Summarize(rows, o, report);
  FILE* table = c.json_path == "-" ? stderr : stdout;
  std::fprintf(table, "%5s %5s %6s %9s %8s %8s %9s  %s\n", "scene", "pick", "shakes", "plan_ms",
               "reach_ms", "cands", "pick_ms", "result");
  for (const Row& r : rows) {
    std::fprintf(table, "%5d %5d %6d %9.1f %8.1f %8u %9.0f  %s\n", r.index, r.pickable, r.shakes,
                 r.plan_ms, r.reach_ms, r.generated, r.executed ? r.exec.plan_ms : 0.0,
                 r.failure == Failure::kNone ? "held" : r.reason.substr(0, 90).c_str());
  }
  return 0;
}

}  // namespace

SuiteRun AddGraspSuite(CLI::App& suite) {
  auto o = std::make_shared<GraspOptions>();
  suite.add_option("--scenes", o->scenes, "simulated bins (scene i uses seed + i)")
      ->capture_default_str();
  suite.add_option("--parts", o->parts, "brackets per bin")->capture_default_str();
  suite.add_option(
      "--root", o->root,
      "repository root (sim/assets); default $CELL_SOURCE_DIR, ., or above the binary");
  suite
      .add_option("--transfer-pose", o->transfer_pose,
                  "named pose of limits.yaml the part is carried to after the lift")
      ->capture_default_str();
  suite.add_option("--rejected", o->rejected,
                   "list this many rejected candidates per scene in per_scene (name, reason, "
                   "detail)");
  suite.add_option("--hold-s", o->hold_s, "sim seconds the part is held at the transfer pose")
      ->capture_default_str();
  suite.add_option("--pick-timeout-s", o->pick_timeout_s, "PlanPick budget, s")
      ->capture_default_str();
  suite
      .add_option("--max-approach-tilt", o->max_approach_tilt,
                  "grasp planner: largest approach angle from straight down, rad")
      ->capture_default_str();
  suite
      .add_option("--wall-clearance", o->wall_clearance,
                  "clearance the gripper keeps from the bin walls, m")
      ->capture_default_str();
  suite
      .add_option("--base", o->base,
                  "base pose for motion planning: odometry (what the robot believes), bin "
                  "(corrected by perception's refined bin) or localized (the true base, as "
                  "LocateStation measures it to < 1 mm)")
      ->capture_default_str();
  suite
      .add_option(
          "--target-margin", o->target_margin,
          "m; > 0: scene points within this distance of the target's detected model are "
          "the target's in PlanPick's scene (0: its cloud label only, as the cell sends it)")
      ->capture_default_str();
  suite
      .add_option("--max-shakes", o->max_shakes,
                  "after a NO_GRASP the bin is shaken and looked at again, at most this often "
                  "(as the supervisor does; 0: a NO_GRASP fails the scene)")
      ->capture_default_str();
  suite
      .add_option("--max-out-of-view", o->max_out_of_view,
                  "perception: fraction of a part beyond the image border that makes it "
                  "OUT_OF_VIEW (1: never)")
      ->capture_default_str();
  suite.add_flag("--reach-sequential", o->reach_sequential,
                 "one ComputeIk call per reachability query (to measure the grouping)");
  suite.add_option("--cache-dir", o->cache_dir, "perception model cache")->capture_default_str();
  suite.add_option("--grasp-cache-dir", o->grasp_cache_dir, "sampled-grasp cache")
      ->capture_default_str();
  suite.footer(
      "Per scene (seed + scene index): a settled bin of --parts brackets, the robot walked to the "
      "bin station and its wrist camera at bin_view; DetectParts (perception core); PlanGrasps "
      "(grasp core) with reachability by the motion core's ComputeIk; on NO_GRASP the bin is "
      "shaken (the station's shaker, RobotSim::ShakeBin) and looked at again, up "
      "to --max-shakes times; the best grasp planned "
      "with PlanPick (transfer to --transfer-pose), run in the simulator and held --hold-s; "
      "success = the simulator's truth has the detected part in the gripper after the lift, the "
      "transfer and the hold, and no robot contact. Keys: scenes, grasp_success_rate, "
      "time_ms_p50/p95 (PlanGrasps wall), reachability_ms_p50/p95 and "
      "time_excl_reachability_ms_p50 over every look's call; candidates and stage times of "
      "each scene's last look; rejections summed over all looks; "
      "no_grasp_first_look_rate, shakes_total, stage_ms_mean, plan_pick_ms_p50/p95, "
      "candidates_generated_p50, rejections, failure_kinds, failures, per_scene.");
  return [o](const CommonOptions& c, Report& r) { return RunGrasp(*o, c, r); };
}

}  // namespace cell::bench
