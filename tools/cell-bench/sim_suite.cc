// Suite `sim` (bench.md): the simulated robot and workstation, in-process, fast mode.
//  - real_time_factor: simulated seconds per wall second with a settled bin of N parts and the
//    arm executing a representative trajectory (home -> bin view -> safe -> home, repeated);
//  - render_ms_p50/p95: one 640x480 RGB-D capture of the wrist camera with the sensor model;
//  - deterministic: two resets with the same seed give bit-identical part poses.
#include <chrono>
#include <cstring>

#include "sim/core/robot_sim.h"
#include "tools/cell-bench/suite.h"

namespace cell::bench {
namespace {

struct SimOptions {
  int parts = 20;
  double seconds = 30.0;
  int renders = 50;
  std::string root = ".";
};

sim::JointTrajectory Tour(const sim::RobotSim& s, const Eigen::VectorXd& q0) {
  const auto& names = s.robot().actuated_joints();
  // Home and an arm lifted sideways (free space at the bin station), and back: the arm moves
  // through its range while the bin of parts rests on the table.
  Eigen::VectorXd side = s.robot().named_poses().at("home");
  for (size_t i = 0; i < names.size(); ++i) {
    if (names[i] == "arm_joint_2") side[i] = 0.5;
    if (names[i] == "arm_joint_3") side[i] = 0.5;
    if (names[i] == "arm_joint_4") side[i] = 0.8;
  }
  Eigen::VectorXd start = q0;
  for (size_t i = 0; i < names.size(); ++i) {
    const model::JointLimits& l = s.robot().FindJoint(names[i])->limits;
    start[i] = std::clamp(start[i], l.lower, l.upper);
  }
  std::vector<Eigen::VectorXd> stops = {start, side, s.robot().named_poses().at("home")};
  sim::JointTrajectory t;
  for (size_t i = 0; i < names.size(); ++i) {
    if (names[i] != "finger_left") t.joint_names.push_back(names[i]);
  }
  for (size_t p = 0; p < stops.size(); ++p) {
    sim::TrajectoryPoint pt;
    pt.time_from_start = 2.5 * static_cast<double>(p);
    for (size_t i = 0; i < names.size(); ++i) {
      if (names[i] == "finger_left") continue;
      pt.positions.push_back(stops[p][i]);
      pt.velocities.push_back(0.0);
    }
    t.points.push_back(pt);
  }
  return t;
}

int RunSim(const SimOptions& o, const CommonOptions& c, Report& report) {
  if (o.parts < 0 || o.parts > 60 || o.seconds <= 0 || o.renders < 1) {
    std::fprintf(stderr, "cell-bench sim: --parts in [0, 60], --seconds > 0, --renders >= 1\n");
    return 2;
  }
  sim::RobotSimOptions options;
  options.urdf_path = o.root + "/sim/assets/robot/humanoid.urdf";
  options.limits_path = o.root + "/sim/assets/robot/limits.yaml";
  options.cell_path = o.root + "/sim/assets/cell/cell.yaml";
  options.parts_dir = o.root + "/sim/assets/parts";
  options.randomization_path = o.root + "/sim/config/randomization.yaml";
  options.start_thread = false;
  options.seed = c.seed;
  options.default_parts = {{"bracket", o.parts}};
  auto created = sim::RobotSim::Create(options);
  if (!created.ok()) {
    std::fprintf(stderr, "cell-bench sim: %s\n", std::string(created.status().message()).c_str());
    return 2;
  }
  sim::RobotSim& s = **created;

  // Determinism: reset twice with the seed, compare every part pose's bytes.
  sim::ResetCommand reset;
  reset.seed = c.seed;
  auto first = s.Reset(reset);
  const sim::GroundTruth a = s.Truth();
  auto second = s.Reset(reset);
  const sim::GroundTruth b = s.Truth();
  bool deterministic = first.ok() && second.ok() && first->digest == second->digest &&
                       a.parts.size() == b.parts.size();
  for (size_t i = 0; deterministic && i < a.parts.size(); ++i) {
    deterministic = std::memcmp(a.parts[i].X_W_part.data(), b.parts[i].X_W_part.data(),
                                sizeof(double) * 16) == 0;
  }

  // Real-time factor with the arm moving over the settled bin.
  const auto wall0 = std::chrono::steady_clock::now();
  double simulated = 0.0;
  const double chunk = 0.5;
  while (simulated < o.seconds) {
    if (!s.Snapshot().moving) {
      auto id = s.StartTrajectory(Tour(s, s.Snapshot().q), {});
      if (!id.ok()) {
        std::fprintf(stderr, "cell-bench sim: %s\n", std::string(id.status().message()).c_str());
        return 1;
      }
    }
    s.AdvanceForTest(chunk);
    simulated += chunk;
    Progress("sim physics", static_cast<long>(simulated / chunk),
             static_cast<long>(std::ceil(o.seconds / chunk)));
  }
  const double wall =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();

  std::vector<double> render_ms;
  for (int i = 0; i < o.renders; ++i) {
    const auto t0 = std::chrono::steady_clock::now();
    auto frame = s.CaptureRgbd();
    const auto t1 = std::chrono::steady_clock::now();
    if (!frame.ok()) return 1;
    render_ms.push_back(std::chrono::duration<double, std::milli>(t1 - t0).count());
    Progress("sim render", i + 1, o.renders);
  }
  report.Set("parts", o.parts);
  report.Set("simulated_s", simulated);
  report.Set("wall_s", wall);
  report.Set("real_time_factor", simulated / wall);
  report.Set("render_ms_p50", Percentile(render_ms, 0.5));
  report.Set("render_ms_p95", Percentile(render_ms, 0.95));
  report.Set("deterministic", deterministic);
  report.Set("settle_s", first.ok() ? first->settle_time : 0.0);
  return 0;
}

}  // namespace

SuiteRun AddSimSuite(CLI::App& suite) {
  auto o = std::make_shared<SimOptions>();
  suite.add_option("--parts", o->parts, "parts in the bin")->capture_default_str();
  suite.add_option("--seconds", o->seconds, "simulated seconds with the arm moving")
      ->capture_default_str();
  suite.add_option("--renders", o->renders, "RGB-D captures timed")->capture_default_str();
  suite.add_option("--root", o->root, "repository root (sim/assets, sim/config)")
      ->capture_default_str();
  return [o](const CommonOptions& c, Report& r) { return RunSim(*o, c, r); };
}

}  // namespace cell::bench
