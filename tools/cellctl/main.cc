// cellctl: the cell's command-line client.
//   cellctl health ADDRESS      exit 0 SERVING, 1 NOT_SERVING, 3 unreachable (docker HEALTHCHECK)
//   cellctl status              health and identity of every service
//   cellctl detect              one wrist-camera frame through DetectParts (table, JSON, PNG)
//   cellctl start|stop|hold|unhold|suspend|unsuspend|reset|abort|clear, mode, run, watch, ack,
//           cell                the cell supervisor (supervisor_commands.h)
#include <cstdio>
#include <iostream>
#include <map>

#include "CLI/CLI.hpp"
#include "nlohmann/json.hpp"
#include "services/common/core/config.h"
#include "tools/cellctl/detect.h"
#include "tools/cellctl/health.h"
#include "tools/cellctl/services.h"
#include "tools/cellctl/supervisor_commands.h"

namespace cell::cellctl {
namespace {

int RunHealth(const std::string& address, int timeout_ms) {
  const ServiceReport r = Probe(address, std::chrono::milliseconds(timeout_ms));
  std::cout << address << " " << HealthName(r.health);
  if (!r.detail.empty()) std::cout << " (" << r.detail << ")";
  std::cout << "\n";
  switch (r.health) {
    case Health::kServing:
      return 0;
    case Health::kNotServing:
      return 1;
    case Health::kUnreachable:
      return 3;
  }
  return 3;
}

int RunStatus(const std::vector<std::string>& overrides, int timeout_ms, bool json) {
  std::vector<ServiceAddress> services = DefaultServices();
  for (const std::string& o : overrides) {
    const size_t eq = o.find('=');
    const std::string id = o.substr(0, eq);
    bool found = false;
    for (auto& s : services) {
      if (eq != std::string::npos && s.id == id) {
        s.address = o.substr(eq + 1);
        found = true;
      }
    }
    if (!found || !common::ValidateAddress(o.substr(eq + 1)).ok()) {
      std::cerr << "cellctl: --service '" << o
                << "' is not ID=HOST:PORT with ID one of robot-sim, calibration, motion, "
                   "perception, grasp, supervisor, gateway\n";
      return 2;
    }
  }
  int exit_code = 0;
  nlohmann::json out = nlohmann::json::array();
  if (!json) {
    std::printf("%-12s %-22s %-12s %8s %10s  %s\n", "SERVICE", "ADDRESS", "HEALTH", "PID",
                "UPTIME_S", "METRICS");
  }
  for (const auto& s : services) {
    const ServiceReport r = Probe(s.address, std::chrono::milliseconds(timeout_ms));
    if (r.health != Health::kServing) exit_code = 1;
    if (json) {
      out.push_back({{"service", s.id},
                     {"address", s.address},
                     {"health", HealthName(r.health)},
                     {"pid", r.pid},
                     {"uptime_s", r.uptime_s},
                     {"metrics_address", r.metrics_address},
                     {"detail", r.detail}});
    } else {
      std::printf("%-12s %-22s %-12s %8ld %10.1f  %s\n", s.id.c_str(), s.address.c_str(),
                  HealthName(r.health), r.pid, r.uptime_s,
                  r.metrics_address.empty() ? "-" : r.metrics_address.c_str());
    }
  }
  if (json) std::cout << out.dump(2) << "\n";
  return exit_code;
}

}  // namespace
}  // namespace cell::cellctl

int main(int argc, char** argv) {
  CLI::App app("cellctl: command-line client of the robot cell", "cellctl");
  app.require_subcommand(1);
  int timeout_ms = 2000;

  std::string address;
  CLI::App* health = app.add_subcommand(
      "health", "health of one service: exit 0 SERVING, 1 NOT_SERVING, 3 unreachable");
  health->add_option("address", address, "host:port of the service")->required();
  health->add_option("--timeout-ms", timeout_ms, "deadline of the call")->capture_default_str();

  std::vector<std::string> overrides;
  bool json = false;
  CLI::App* status = app.add_subcommand(
      "status", "health, pid, uptime and metrics address of every service; exit 0 if all SERVING");
  status->add_option("--service", overrides,
                     "ID=HOST:PORT, where a service is not at its default port (repeatable)");
  status->add_option("--timeout-ms", timeout_ms, "deadline of each call")->capture_default_str();
  status->add_flag("--json", json, "print JSON instead of a table");

  cell::cellctl::DetectOptions detect_options;
  CLI::App* detect = app.add_subcommand(
      "detect",
      "capture a frame at the robot and find parts in the bin with DetectParts: prints rank, "
      "type, position (mm), roll-pitch-yaw (deg), score, visibility, pickability and "
      "rejection of each instance (base frame); X_base_camera is the frame's nominal pose");
  detect->add_option("--robot", detect_options.robot, "robot (cell.robot.v1.Robot) host:port")
      ->capture_default_str();
  detect->add_option("--perception", detect_options.perception, "perception host:port")
      ->capture_default_str();
  detect->add_option("--part-type", detect_options.part_types, "part type to find (repeatable)")
      ->capture_default_str();
  detect->add_option("--cell", detect_options.cell,
                     "cell description with the bin (default sim/assets/cell/cell.yaml)");
  detect->add_option("--parts-dir", detect_options.parts_dir,
                     "part library, meshes for --png (default sim/assets/parts)");
  detect->add_flag("--json", detect_options.json, "print the response as JSON");
  detect->add_flag("--pickable-only", detect_options.pickable_only,
                   "leave the rejected instances out");
  detect->add_option("--png", detect_options.png,
                     "write the camera image with the detections drawn to this PNG file");
  detect->add_option("--timeout-ms", detect_options.timeout_ms, "deadline of each call")
      ->capture_default_str();

  // The cell supervisor.
  cell::cellctl::SupervisorOptions sup;
  auto supervisor_options = [&sup](CLI::App* c) {
    c->add_option("--supervisor", sup.address, "supervisor host:port")->capture_default_str();
    c->add_option("--user", sup.user, "who sends it (default cellctl:$USER)");
    c->add_option("--timeout-ms", sup.timeout_ms, "deadline of each call")->capture_default_str();
  };
  std::string reason;
  std::vector<std::pair<std::string, CLI::App*>> packml;
  for (const char* name :
       {"start", "stop", "hold", "unhold", "suspend", "unsuspend", "reset", "abort", "clear"}) {
    CLI::App* c = app.add_subcommand(
        name, std::string("send the PackML command ") + name + " to the supervisor" +
                  (std::string(name) == "clear" || std::string(name) == "reset"
                       ? " (after a safety stop: by a named person, --user)"
                       : ""));
    supervisor_options(c);
    c->add_option("--reason", reason, "why (recorded as the stop reason)");
    packml.emplace_back(name, c);
  }
  std::string mode_name;
  CLI::App* mode =
      app.add_subcommand("mode", "set the PackML unit mode (in STOPPED, IDLE, ABORTED)");
  mode->add_option("mode", mode_name, "produce, maintenance or manual")->required();
  supervisor_options(mode);
  unsigned cycles = 20;
  bool until_empty = false, detach = false;
  CLI::App* run = app.add_subcommand(
      "run",
      "run production cycles (RESET first when STOPPED or COMPLETE), with a progress line "
      "and a summary; exit 0 when the run completed");
  run->add_option("--cycles", cycles, "cycles to run, 0 = until stopped")->capture_default_str();
  run->add_flag("--until-empty", until_empty, "end the run when the bin is empty");
  run->add_flag("--detach", detach, "return once started");
  supervisor_options(run);
  std::vector<std::string> kinds;
  bool watch_json = false;
  int max_events = 0;
  CLI::App* watch = app.add_subcommand(
      "watch", "follow the supervisor's events (a status line first) until interrupted");
  watch
      ->add_option("--kinds", kinds,
                   "state, mode, step, pick, cycle, alarm, recovery, status (default: all but "
                   "step)")
      ->delimiter(',');
  watch->add_flag("--json", watch_json, "one JSON object per event");
  watch->add_option("--max-events", max_events, "stop after this many events (0: never)");
  supervisor_options(watch);
  std::string alarm_id, comment;
  CLI::App* ack = app.add_subcommand("ack", "acknowledge an alarm");
  ack->add_option("alarm_id", alarm_id, "alarm id, e.g. a-000003")->required();
  ack->add_option("--comment", comment, "comment");
  supervisor_options(ack);
  bool cell_json = false;
  CLI::App* cell_status = app.add_subcommand(
      "cell", "the cell's status: PackML state, cycle, counters, cycle times, parts, alarms");
  cell_status->add_flag("--json", cell_json, "print the status as JSON");
  supervisor_options(cell_status);

  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e) == 0 ? 0 : 2;
  }
  if (detect->parsed()) {
    if (detect_options.timeout_ms <= 0) {
      std::cerr << "cellctl: --timeout-ms " << detect_options.timeout_ms << " must be > 0\n";
      return 2;
    }
    return cell::cellctl::RunDetect(detect_options, argv[0]);
  }
  if (sup.timeout_ms <= 0) {
    std::cerr << "cellctl: --timeout-ms " << sup.timeout_ms << " must be > 0\n";
    return 2;
  }
  if (!cell::common::ValidateAddress(sup.address).ok()) {
    std::cerr << "cellctl: --supervisor '" << sup.address << "' is not host:port\n";
    return 2;
  }
  for (const auto& [name, c] : packml) {
    if (c->parsed()) return cell::cellctl::RunPackmlCommand(sup, name, reason);
  }
  if (mode->parsed()) return cell::cellctl::RunSetMode(sup, mode_name);
  if (run->parsed()) return cell::cellctl::RunCycles(sup, cycles, until_empty, detach);
  if (watch->parsed()) return cell::cellctl::RunWatch(sup, kinds, watch_json, max_events);
  if (ack->parsed()) return cell::cellctl::RunAcknowledge(sup, alarm_id, comment);
  if (cell_status->parsed()) return cell::cellctl::RunCellStatus(sup, cell_json);
  if (timeout_ms <= 0) {
    std::cerr << "cellctl: --timeout-ms " << timeout_ms << " must be > 0\n";
    return 2;
  }
  if (health->parsed()) {
    if (!cell::common::ValidateAddress(address).ok()) {
      std::cerr << "cellctl: address '" << address << "' is not host:port\n";
      return 2;
    }
    return cell::cellctl::RunHealth(address, timeout_ms);
  }
  return cell::cellctl::RunStatus(overrides, timeout_ms, json);
}
