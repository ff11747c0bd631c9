// Suite `motion` (bench.md): the cell's own motions with the humanoid (motion_problems.h),
// a mix of kinds in an order shuffled by the seed, planned in-process by the motion core.
//  - problems, success_rate, plan_ms_p50/p95 (Plan::planning_time_s, the whole request),
//    duration_over_lower_bound_p50/p95 (Plan::duration_s / Plan::lower_bound_s per success);
//  - per_kind: the same keys per kind; outcomes: counts by outcome; failures: reasons.
#include <algorithm>
#include <cmath>
#include <map>
#include <random>

#include "tools/cell-bench/motion_problems.h"
#include "tools/cell-bench/suite.h"

namespace cell::bench {
namespace {

using cell_motion::Kind;
using cell_motion::KindName;
using cell_motion::kKinds;
using cell_motion::kShare;
using cell_motion::ProblemResult;

struct MotionOptions {
  int problems = 200;
  double timeout_s = 5.0;
  int path_restarts = 3;  // config/motion.yaml's value
  std::string root;
  std::vector<std::string> kinds;  // empty: all
  bool verbose = false;
};

nlohmann::json Summary(const std::vector<const ProblemResult*>& rs) {
  std::vector<double> ms, ratio;
  int ok = 0;
  for (const ProblemResult* r : rs) {
    ms.push_back(r->plan_ms);
    if (r->success) {
      ++ok;
      if (r->ratio > 0) ratio.push_back(r->ratio);
    }
  }
  nlohmann::json j;
  j["problems"] = rs.size();
  j["success_rate"] = rs.empty() ? 0.0 : static_cast<double>(ok) / static_cast<double>(rs.size());
  j["plan_ms_p50"] = Percentile(ms, 0.5);
  j["plan_ms_p95"] = Percentile(ms, 0.95);
  j["duration_over_lower_bound_p50"] = Percentile(ratio, 0.5);
  j["duration_over_lower_bound_p95"] = Percentile(ratio, 0.95);
  return j;
}

int RunMotion(const MotionOptions& o, const CommonOptions& c, Report& report) {
  if (o.problems < 1 || !(o.timeout_s > 0)) {
    std::fprintf(stderr, "cell-bench motion: --problems >= 1 and --timeout > 0\n");
    return 2;
  }
  const std::string root = cell_motion::FindRoot(o.root);
  auto assets = cell_motion::LoadAssets(root);
  if (!assets.ok()) {
    std::fprintf(stderr, "cell-bench motion: %s (repository root %s; see --root)\n",
                 std::string(assets.status().message()).c_str(), root.c_str());
    return 2;
  }
  motion::MotionPlannerConfig config;
  config.urdf_path = root + "/sim/assets/robot/humanoid.urdf";
  config.limits_path = root + "/sim/assets/robot/limits.yaml";
  config.cell_path = root + "/sim/assets/cell/cell.yaml";
  config.parts_path = root + "/sim/assets/parts";
  config.seed = c.seed == 0 ? 1 : c.seed;
  // As the cell's service runs (config/motion.yaml): extra searches for paths with corners.
  config.path_restarts = o.path_restarts;
  auto planner = motion::MotionPlanner::Create(config);
  if (!planner.ok()) {
    std::fprintf(stderr, "cell-bench motion: %s\n",
                 std::string(planner.status().message()).c_str());
    return 2;
  }
  // The mix: a share of the problems per kind, in an order shuffled by the seed.
  std::vector<Kind> kinds;
  for (size_t k = 0; k < std::size(kKinds); ++k) {
    const int n = k + 1 == std::size(kKinds)
                      ? o.problems - static_cast<int>(kinds.size())
                      : static_cast<int>(std::lround(kShare[k] * o.problems));
    for (int i = 0; i < n && static_cast<int>(kinds.size()) < o.problems; ++i) {
      kinds.push_back(kKinds[k]);
    }
  }
  std::mt19937_64 shuffle(c.seed);
  std::shuffle(kinds.begin(), kinds.end(), shuffle);
  if (!o.kinds.empty()) {  // only the asked kinds, each at its place in the full mix
    for (const std::string& k : o.kinds) {
      if (std::none_of(std::begin(kKinds), std::end(kKinds),
                       [&](Kind x) { return k == KindName(x); })) {
        std::fprintf(stderr, "cell-bench motion: --kinds: unknown kind '%s'\n", k.c_str());
        return 2;
      }
    }
  }

  std::vector<ProblemResult> results;
  std::vector<size_t> index;  // problem number in the full mix
  for (size_t i = 0; i < kinds.size(); ++i) {
    if (o.kinds.empty() ||
        std::find(o.kinds.begin(), o.kinds.end(), KindName(kinds[i])) != o.kinds.end()) {
      index.push_back(i);
    }
  }
  for (size_t n = 0; n < index.size(); ++n) {
    const size_t i = index[n];
    results.push_back(
        cell_motion::RunProblem(*assets, **planner, kinds[i], (c.seed << 20) + i + 1, o.timeout_s));
    const ProblemResult& r = results.back();
    if (o.verbose) {
      std::fprintf(stderr, "problem %zu %s: %s %.1f ms dur/lb %.3f %s\n", i, KindName(kinds[i]),
                   r.success ? "ok" : "FAILED", r.plan_ms, r.ratio, r.reason.c_str());
    }
    Progress("motion", static_cast<long>(n + 1), static_cast<long>(index.size()));
  }

  std::vector<const ProblemResult*> all;
  std::map<std::string, std::vector<const ProblemResult*>> by_kind;
  std::map<std::string, int> outcomes;
  nlohmann::json failures = nlohmann::json::array();
  for (size_t n = 0; n < results.size(); ++n) {
    const ProblemResult& r = results[n];
    const size_t i = index[n];
    all.push_back(&r);
    by_kind[KindName(r.kind)].push_back(&r);
    const std::string outcome = r.success ? "SUCCESS" : r.reason.substr(0, r.reason.find(':'));
    ++outcomes[outcome];
    if (!r.success && failures.size() < 100) {
      failures.push_back({{"problem", i}, {"kind", KindName(r.kind)}, {"reason", r.reason}});
    }
  }
  const nlohmann::json summary = Summary(all);
  for (const char* key : {"problems", "success_rate", "plan_ms_p50", "plan_ms_p95",
                          "duration_over_lower_bound_p50", "duration_over_lower_bound_p95"}) {
    report.Set(key, summary[key]);
  }
  report.Set("timeout_s", o.timeout_s);
  report.Set("path_restarts", o.path_restarts);
  nlohmann::json per_kind = nlohmann::json::object();
  FILE* table = c.json_path == "-" ? stderr : stdout;
  std::fprintf(table, "%-10s %8s %8s %12s %12s %10s %10s\n", "kind", "problems", "success",
               "plan_ms_p50", "plan_ms_p95", "dur/lb_p50", "dur/lb_p95");
  for (const auto& [kind, rs] : by_kind) {
    const nlohmann::json s = Summary(rs);
    per_kind[kind] = s;
    std::fprintf(table, "%-10s %8d %8.3f %12.2f %12.2f %10.3f %10.3f\n", kind.c_str(),
                 s["problems"].get<int>(), s["success_rate"].get<double>(),
                 s["plan_ms_p50"].get<double>(), s["plan_ms_p95"].get<double>(),
                 s["duration_over_lower_bound_p50"].get<double>(),
                 s["duration_over_lower_bound_p95"].get<double>());
  }
  report.Set("per_kind", per_kind);
  report.Set("outcomes", outcomes);
  report.Set("failures", failures);
  return 0;
}

}  // namespace

SuiteRun AddMotionSuite(CLI::App& suite) {
  auto o = std::make_shared<MotionOptions>();
  suite.add_option("--problems", o->problems, "generated motions")->capture_default_str();
  suite.add_option("--timeout", o->timeout_s, "planning timeout per request, s")
      ->capture_default_str();
  suite
      .add_option("--path-restarts", o->path_restarts,
                  "extra searches for paths with corners (the cell's config/motion.yaml: 3)")
      ->capture_default_str();
  suite
      .add_option("--kinds", o->kinds,
                  "only these kinds (bin_view, pick, transfer, fixture, conveyor); the others "
                  "are generated but not planned")
      ->delimiter(',');
  suite.add_flag("--verbose", o->verbose, "one line per problem on stderr");
  suite.add_option("--root", o->root,
                   "repository root (sim/assets); default: $CELL_SOURCE_DIR, '.', or above the "
                   "binary");
  return [o](const CommonOptions& c, Report& r) { return RunMotion(*o, c, r); };
}

}  // namespace cell::bench
