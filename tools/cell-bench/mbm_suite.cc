// Suite `mbm` (bench.md): MotionBenchMaker problems (MoveIt planning-scene and motion-plan-
// request YAML) planned by the motion core's PlanToJoints, and by the baseline
// `ompl_rrtconnect_fcl` (OMPL RRTConnect, FCL mesh checks at MoveIt's 0.005 segment fraction,
// OMPL's default simplifier) in the same run, on the same scenes, with the same timeout.
//
// Success = a path whose every state and every straight edge, checked at a metric step of at
// most 5 mm (the collision model's displacement bound) against the EXACT collision geometry of
// the scene, is free. The check here is independent of the planner's own final validation: its
// own collision checker, built from the scene file, over the returned geometric path
// (Plan::free_path, before time parameterization). Planner failures (an outcome other than
// SUCCESS) and paths failing this check are counted separately.
//
// plan_ms = search + simplification (wall); total_ms = the whole request (scene setup, search,
// simplification, time parameterization, the planner's own validation); validate_ms = this
// suite's check of the path. Percentiles are over every problem, failures with the time they
// took (validate_ms: over the solved ones). The baseline's OMPL draws from OMPL's process-wide
// generator, seeded once from --seed, so a run is deterministic apart from timings (and from
// searches that end at the timeout). An unreadable or unsupported problem file stops the run
// with exit code 2 and the loader's message.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <map>
#include <memory>

#include "ompl/util/RandomNumbers.h"
#include "services/motion/core/collision_checker.h"
#include "services/motion/core/fcl_baseline_checker.h"
#include "services/motion/core/free_space_planner.h"
#include "services/motion/core/motion_planner.h"
#include "tools/cell-bench/mbm_problems.h"
#include "tools/cell-bench/suite.h"

namespace cell::bench {
namespace {

using mbm::ProblemFiles;
using mbm::Request;
using mbm::Robot;
using motion::internal::StateChecker;
using Clock = std::chrono::steady_clock;

constexpr double kValidationStep = 0.005;  // m, bench.md
constexpr const char* kBaselineName = "ompl_rrtconnect_fcl";

struct MbmOptions {
  std::string robot;
  std::string srdf;
  std::string problems;
  std::string baseline = kBaselineName;
  double timeout_s = 5.0;
  int limit = 0;
};

struct Result {
  std::string folder, id;
  bool solved = false;  // planner outcome SUCCESS
  bool valid = false;   // solved and the path passed the check
  std::string reason;   // failure reason
  double plan_ms = 0, total_ms = 0, validate_ms = 0;
  bool has_baseline = false;
  bool base_solved = false, base_valid = false;
  std::string base_reason;
  double base_plan_ms = 0;
};

double Ms(Clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
}

StateChecker MakeChecker(const Robot& robot, const Request& r,
                         motion::internal::LinkPosePredicate is_free,
                         const motion::CollisionChecker* exact) {
  return StateChecker(
      *robot.kinematics, std::move(is_free),
      [exact](const Eigen::VectorXd& dq) { return exact->DisplacementBound(dq); }, r.q_start,
      r.group);
}

void RunBaseline(const Robot& robot, const MbmOptions& o, const Request& r,
                 const motion::SceneGeometry& scene, const motion::CollisionChecker* exact,
                 StateChecker& exact_states, uint64_t seed, Result* res) {
  res->has_baseline = true;
  auto fcl = motion::FclBaselineChecker::Create(*robot.collision, scene);
  if (!fcl.ok()) {
    res->base_reason = "baseline scene: " + std::string(fcl.status().message());
    return;
  }
  const motion::FclBaselineChecker* f = fcl->get();
  StateChecker baseline = MakeChecker(
      robot, r,
      [f](const std::vector<Eigen::Isometry3d>& X, motion::Contact*) { return f->IsFree(X); },
      exact);
  motion::internal::FreeSpaceRequest fr;
  fr.start = r.start;
  fr.goal = r.goal;
  const motion::Kinematics& k = *robot.kinematics;
  fr.lower.resize(r.start.size());
  fr.upper.resize(r.start.size());
  for (size_t i = 0; i < r.group.size(); ++i) {
    const int qi = r.group[i];
    fr.lower[static_cast<int>(i)] = std::isfinite(k.lower()[qi]) ? k.lower()[qi] : -M_PI;
    fr.upper[static_cast<int>(i)] = std::isfinite(k.upper()[qi]) ? k.upper()[qi] : M_PI;
  }
  fr.timeout_s = o.timeout_s;
  fr.seed = seed;
  motion::internal::FreeSpaceResult out = motion::internal::PlanBaselineOmpl(baseline, fr);
  res->base_plan_ms = (out.search_s + out.simplify_s) * 1e3;
  res->base_solved = out.status == motion::internal::FreeSpaceResult::Status::kSolved;
  if (!res->base_solved) {
    res->base_reason = "OMPL: " + out.reason;
    return;
  }
  res->base_reason = mbm::CheckPath(exact_states, out.path, r.start, r.goal, kValidationStep);
  res->base_valid = res->base_reason.empty();
}

// One problem: 2 = unreadable input (exit code), else 0 with `res` filled.
int RunProblem(const motion::MotionPlanner& planner, const Robot& robot, const MbmOptions& o,
               const ProblemFiles& p, uint64_t seed, Result* res) {
  res->folder = p.folder;
  res->id = p.id;
  auto scene_text = mbm::ReadFile(p.scene);
  auto request_text = mbm::ReadFile(p.request);
  if (!scene_text.ok() || !request_text.ok()) {
    std::fprintf(stderr, "cell-bench mbm: cannot read %s\n",
                 (scene_text.ok() ? p.request : p.scene).c_str());
    return 2;
  }
  auto mr = motion::LoadMoveItRequest(*request_text);
  auto scene = motion::LoadMoveItScene(*scene_text, robot.model->root_link());
  if (!mr.ok() || !scene.ok()) {
    std::fprintf(stderr, "cell-bench mbm: %s: %s\n", (mr.ok() ? p.scene : p.request).c_str(),
                 std::string((mr.ok() ? scene.status() : mr.status()).message()).c_str());
    return 2;
  }
  auto request = mbm::MakeRequest(robot, *mr);
  if (!request.ok()) {
    std::fprintf(stderr, "cell-bench mbm: %s: %s\n", p.request.c_str(),
                 std::string(request.status().message()).c_str());
    return 2;
  }
  const Request& r = *request;
  auto checker = motion::CollisionChecker::Create(*robot.collision, *scene);
  if (!checker.ok()) {
    std::fprintf(stderr, "cell-bench mbm: %s: %s\n", p.scene.c_str(),
                 std::string(checker.status().message()).c_str());
    return 2;
  }
  const motion::CollisionChecker* exact = checker->get();
  StateChecker exact_states = MakeChecker(
      robot, r,
      [exact](const std::vector<Eigen::Isometry3d>& X, motion::Contact* c) {
        return exact->IsFree(X, c);
      },
      exact);

  motion::PlanToJointsRequest pr;
  pr.group = r.group_name;
  pr.start = r.start_in;
  pr.goal = r.goal_in;
  pr.scene.moveit_scene_yaml = *scene_text;
  pr.options.timeout_s = o.timeout_s;
  pr.options.seed = seed;
  auto plan = planner.PlanToJoints(pr);
  if (!plan.ok()) {
    res->reason = "request rejected: " + std::string(plan.status().message());
  } else {
    res->plan_ms = (plan->timing.search_s + plan->timing.simplify_s) * 1e3;
    res->total_ms = plan->planning_time_s * 1e3;
    res->solved = plan->outcome == motion::Outcome::kSuccess;
    if (!res->solved) {
      res->reason = std::string(motion::OutcomeName(plan->outcome)) + ": " + plan->reason;
    } else {
      const auto tv = Clock::now();
      res->reason = mbm::CheckPath(exact_states, plan->free_path, r.start, r.goal, kValidationStep);
      res->validate_ms = Ms(tv);
      res->valid = res->reason.empty();
    }
  }
  if (o.baseline == kBaselineName) {
    RunBaseline(robot, o, r, *scene, exact, exact_states, seed, res);
  }
  return 0;
}

nlohmann::json Summary(const std::vector<const Result*>& rs, bool with_baseline) {
  std::vector<double> plan, total, validate, base_plan;
  int valid = 0, solved = 0, base_valid = 0, base_solved = 0;
  for (const Result* r : rs) {
    plan.push_back(r->plan_ms);
    total.push_back(r->total_ms);
    if (r->solved) validate.push_back(r->validate_ms);
    valid += r->valid;
    solved += r->solved;
    base_valid += r->base_valid;
    base_solved += r->base_solved;
    base_plan.push_back(r->base_plan_ms);
  }
  const double n = std::max<double>(1.0, static_cast<double>(rs.size()));
  nlohmann::json j;
  j["problems"] = rs.size();
  j["success_rate"] = valid / n;
  j["plan_ms_p50"] = Percentile(plan, 0.5);
  j["plan_ms_p95"] = Percentile(plan, 0.95);
  j["total_ms_p50"] = Percentile(total, 0.5);
  j["total_ms_p95"] = Percentile(total, 0.95);
  j["validate_ms_p50"] = Percentile(validate, 0.5);
  j["planner_failures"] = static_cast<int>(rs.size()) - solved;
  j["validation_failures"] = solved - valid;
  if (with_baseline) {
    nlohmann::json b;
    b["name"] = kBaselineName;
    b["success_rate"] = base_valid / n;
    b["raw_success_rate"] = base_solved / n;
    b["plan_ms_p50"] = Percentile(base_plan, 0.5);
    b["plan_ms_p95"] = Percentile(base_plan, 0.95);
    b["planner_failures"] = static_cast<int>(rs.size()) - base_solved;
    b["validation_failures"] = base_solved - base_valid;
    j["baseline"] = b;
    const double ours = j["plan_ms_p50"].get<double>();
    j["speedup_vs_baseline_p50"] = ours > 0 ? b["plan_ms_p50"].get<double>() / ours : 0.0;
  }
  return j;
}

int RunMbm(const MbmOptions& o, const CommonOptions& c, Report& report) {
  if (o.robot.empty() || o.problems.empty()) {
    std::fprintf(stderr, "cell-bench mbm: --robot URDF and --problems DIR are required\n");
    return 2;
  }
  if (o.baseline != kBaselineName && o.baseline != "none") {
    std::fprintf(stderr, "cell-bench mbm: --baseline '%s' unknown (%s or none)\n",
                 o.baseline.c_str(), kBaselineName);
    return 2;
  }
  if (!(o.timeout_s > 0) || o.limit < 0) {
    std::fprintf(stderr, "cell-bench mbm: --timeout must be > 0 and --limit >= 0\n");
    return 2;
  }
  auto folders = mbm::FindProblems(o.problems, o.limit);
  if (!folders.ok()) {
    std::fprintf(stderr, "cell-bench mbm: %s\n", std::string(folders.status().message()).c_str());
    return 2;
  }
  // OMPL's process-wide seed (the baseline samples with OMPL's own generators).
  ompl::RNG::setSeed(static_cast<std::uint_fast32_t>(c.seed == 0 ? 1 : c.seed));
  auto robot = mbm::LoadRobot(o.robot, o.srdf);
  if (!robot.ok()) {
    std::fprintf(stderr, "cell-bench mbm: %s\n", std::string(robot.status().message()).c_str());
    return 2;
  }
  motion::MotionPlannerConfig config;
  config.urdf_path = o.robot;
  config.srdf_path = o.srdf;
  config.seed = c.seed == 0 ? 1 : c.seed;
  auto planner = motion::MotionPlanner::Create(config);
  if (!planner.ok()) {
    std::fprintf(stderr, "cell-bench mbm: %s\n", std::string(planner.status().message()).c_str());
    return 2;
  }
  long total = 0;
  for (const auto& f : *folders) total += static_cast<long>(f.size());
  std::vector<Result> results;
  results.reserve(static_cast<size_t>(total));
  for (const auto& folder : *folders) {
    for (const ProblemFiles& p : folder) {
      Result res;
      const uint64_t seed = (c.seed << 20) + results.size() + 1;
      if (RunProblem(**planner, *robot, o, p, seed, &res) != 0) return 2;
      results.push_back(std::move(res));
      Progress("mbm", static_cast<long>(results.size()), total);
    }
  }

  const bool with_baseline = o.baseline == kBaselineName;
  std::vector<const Result*> all;
  std::map<std::string, std::vector<const Result*>> by_scene;
  nlohmann::json failures = nlohmann::json::array();
  nlohmann::json base_failures = nlohmann::json::array();
  for (const Result& r : results) {
    all.push_back(&r);
    by_scene[r.folder].push_back(&r);
    if (!r.valid && failures.size() < 100) {
      failures.push_back({{"scene", r.folder},
                          {"problem", r.id},
                          {"kind", r.solved ? "validation" : "planner"},
                          {"reason", r.reason}});
    }
    if (r.has_baseline && !r.base_valid && base_failures.size() < 100) {
      base_failures.push_back({{"scene", r.folder},
                               {"problem", r.id},
                               {"kind", r.base_solved ? "validation" : "planner"},
                               {"reason", r.base_reason}});
    }
  }
  const nlohmann::json summary = Summary(all, with_baseline);
  for (const char* key : {"problems", "success_rate", "plan_ms_p50", "plan_ms_p95", "total_ms_p50",
                          "total_ms_p95", "validate_ms_p50", "planner_failures",
                          "validation_failures", "speedup_vs_baseline_p50", "baseline"}) {
    if (summary.contains(key)) report.Set(key, summary[key]);
  }
  report.Set("timeout_s", o.timeout_s);
  report.Set("validation_step_m", kValidationStep);
  nlohmann::json per_scene = nlohmann::json::object();
  FILE* table = c.json_path == "-" ? stderr : stdout;
  std::fprintf(table, "%-26s %8s %8s %12s %12s", "scene", "problems", "success", "plan_ms_p50",
               "plan_ms_p95");
  if (with_baseline) std::fprintf(table, " %12s %14s", "base_success", "base_ms_p50");
  std::fprintf(table, "\n");
  for (const auto& [scene, rs] : by_scene) {
    const nlohmann::json s = Summary(rs, with_baseline);
    per_scene[scene] = s;
    std::fprintf(table, "%-26s %8d %8.3f %12.3f %12.3f", scene.c_str(), s["problems"].get<int>(),
                 s["success_rate"].get<double>(), s["plan_ms_p50"].get<double>(),
                 s["plan_ms_p95"].get<double>());
    if (with_baseline) {
      std::fprintf(table, " %12.3f %14.3f", s["baseline"]["success_rate"].get<double>(),
                   s["baseline"]["plan_ms_p50"].get<double>());
    }
    std::fprintf(table, "\n");
  }
  report.Set("per_scene", per_scene);
  report.Set("failures", failures);
  if (with_baseline) report.Set("baseline_failures", base_failures);
  FILE* out = c.json_path == "-" ? stderr : stdout;
  if (with_baseline) {
    const nlohmann::json& b = summary["baseline"];
    std::fprintf(
        out, "baseline %s: success_rate %.3f (OMPL solved %.3f), plan_ms_p50 %.3f, p95 %.3f\n",
        kBaselineName, b["success_rate"].get<double>(), b["raw_success_rate"].get<double>(),
        b["plan_ms_p50"].get<double>(), b["plan_ms_p95"].get<double>());
  }
  return 0;
}

}  // namespace

SuiteRun AddMbmSuite(CLI::App& suite) {
  auto o = std::make_shared<MbmOptions>();
  suite.add_option("--robot", o->robot, "robot URDF")->required();
  suite.add_option("--srdf", o->srdf, "SRDF (groups, disabled collision pairs)");
  suite
      .add_option("--problems", o->problems,
                  "folder of scene folders (sceneNNNN.yaml + requestNNNN.yaml), or one")
      ->required();
  suite.add_option("--baseline", o->baseline, "ompl_rrtconnect_fcl or none")->capture_default_str();
  suite.add_option("--timeout", o->timeout_s, "planning timeout per problem, s")
      ->capture_default_str();
  suite.add_option("--limit", o->limit, "first N problems of each scene folder (0: all)")
      ->capture_default_str();
  return [o](const CommonOptions& c, Report& r) { return RunMbm(*o, c, r); };
}

}  // namespace cell::bench
