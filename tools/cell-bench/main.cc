// cell-bench: the cell's benchmarks, one suite per capability (../shared/docs/bench.md).
//   cell-bench SUITE [suite options] [--json FILE|-] [--seed N]
#include <iostream>
#include <map>

#include "tools/cell-bench/suite.h"

namespace {

// Suites of bench.md that later issues build; asking for one says so instead of measuring a stub.
const std::map<std::string, std::string> kPlanned = {{"calibration", "calibration (issue 8)"}};

}  // namespace

int main(int argc, char** argv) {
  if (argc >= 2 && kPlanned.count(argv[1]) > 0) {
    std::cerr << "cell-bench: suite '" << argv[1] << "' is not built yet: it comes with "
              << kPlanned.at(argv[1])
              << ". Available suites: rpc, sim, mbm, motion, pose, perception, grasp, cycle\n";
    return 2;
  }
  CLI::App app(
      "cell-bench: benchmarks of the robot cell. Each suite prints a table and, with --json, "
      "one JSON object (keys in ../shared/docs/bench.md).",
      "cell-bench");
  app.require_subcommand(1);
  cell::bench::CommonOptions common;
  std::map<std::string, std::pair<CLI::App*, cell::bench::SuiteRun>> suites;
  auto add = [&](const std::string& name, const std::string& help, auto adder) {
    CLI::App* sub = app.add_subcommand(name, help);
    sub->add_option("--json", common.json_path, "write the result as JSON to FILE ('-': stdout)");
    sub->add_option("--seed", common.seed, "random seed")->capture_default_str();
    suites[name] = {sub, adder(*sub)};
  };
  add("rpc", "round-trip latency of a unary call through the common service bootstrap",
      cell::bench::AddRpcSuite);
  add("sim", "simulator: real-time factor, RGB-D render time, determinism",
      cell::bench::AddSimSuite);
  add("mbm", "motion planning on MotionBenchMaker problems, against OMPL RRTConnect + FCL",
      cell::bench::AddMbmSuite);
  add("motion", "motion planning of the cell's own motions (bin, fixture, conveyor, door)",
      cell::bench::AddMotionSuite);
  add("pose", "6D pose of a model in a point-cloud scene (files), against PCL and OpenCV PPF",
      cell::bench::AddPoseSuite);
  add("perception", "DetectParts on simulated bins of parts, scored against the simulator's truth",
      cell::bench::AddPerceptionSuite);
  add("grasp",
      "grasp planning on simulated bins, each best grasp picked in the simulator and judged by its "
      "truth",
      cell::bench::AddGraspSuite);
  add("cycle",
      "the whole cell running (tools/cell up): production cycles in fast simulation, each judged "
      "by the simulator's truth; the bench brings fresh bins and acts as the person on call",
      cell::bench::AddCycleSuite);
  std::string planned;
  for (const auto& [name, what] : kPlanned) planned += "  " + name + ": " + what + "\n";
  app.footer("Suites still to come:\n" + planned);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e) == 0 ? 0 : 2;
  }
  for (auto& [name, suite] : suites) {
    if (!suite.first->parsed()) continue;
    cell::bench::Report report(name);
    report.Set("seed", common.seed);
    const int code = suite.second(common, report);
    if (code == 2) return 2;
    if (absl::Status s = report.Emit(common.json_path); !s.ok()) {
      std::cerr << "cell-bench: " << s.message() << "\n";
      return 1;
    }
    return code;
  }
  return 2;
}
