// cell-robot-sim: the Bullet-simulated humanoid and workstation behind cell.robot.v1.Robot, with
// cell.sim.v1.SimControl for tests and evaluation. Health is NOT_SERVING while the robot, the
// cell and the part library load and the bin is filled, SERVING after.
#include <chrono>
#include <limits>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "absl/strings/numbers.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_join.h"
#include "absl/strings/str_split.h"
#include "cell/robot/v1/robot.grpc.pb.h"
#include "cell/sim/v1/sim.grpc.pb.h"
#include "services/common/core/status_macros.h"
#include "services/common/grpc/server.h"
#include "services/common/model/cell_description.h"
#include "services/common/model/part_library.h"
#include "sim/core/robot_sim.h"
#include "sim/grpc/robot_service.h"
#include "sim/grpc/sim_control_service.h"

namespace cell::sim {
namespace {

void AddOptions(common::ConfigSchema& schema) {
  schema.Path("urdf", "", "robot URDF (sim/assets/robot/humanoid.urdf)")
      .Path("limits", "", "companion limits file: acceleration, jerk, groups, named poses")
      .Path("cell", "", "cell description (sim/assets/cell/cell.yaml)")
      .Path("parts_dir", "", "part library folder, one <type>/part.yaml per part type")
      .Path("randomization", "", "domain randomization YAML; empty = built-in defaults",
            /*allow_empty=*/true)
      .Double("control_rate_hz", 500, 100, 5000, "control and physics rate, Hz (sim time)")
      .String("start_station", "bin", "station the robot starts at (cell.yaml)",
              /*allow_empty=*/false)
      .Int("seed", 1, 0, std::numeric_limits<int64_t>::max(), "seed of the first episode")
      .Enum("time_mode", "real_time", {"real_time", "fast"},
            "pace of the simulation: real time, or as fast as possible")
      .Double("fast_max_real_time_factor", 200, 1, 100000,
              "fast mode: at most this many sim seconds per wall second")
      .Double("machining_time_s", 20, 0, 3600, "duration of a CNC machining cycle, s (sim time)")
      .Double("walk_speed", 0.6, 0.05, 3.0, "nominal gait speed of the walking base, m/s")
      .Int("heartbeat_timeout_ms", 500, 50, 60000, "heartbeat watchdog timeout, ms (wall time)")
      .Bool("randomize", true, "first episode with the configured randomization (else none)")
      .String("default_parts", "bracket:20",
              "bin contents of an episode as type:count,... (e.g. bracket:18,flange:2)",
              /*allow_empty=*/false);
}

absl::Status BadKey(const std::string& key, const std::string& value, const std::string& why) {
  return absl::InvalidArgumentError(absl::StrCat("config key '", key, "' = '", value, "': ", why));
}

/// "bracket:18,flange:2" → {{bracket, 18}, {flange, 2}}, each type in the library.
absl::StatusOr<std::vector<PartCountSpec>> ParseDefaultParts(const std::string& value,
                                                             const model::PartLibrary& library) {
  std::vector<std::string> known;
  for (const model::PartType& p : library.parts()) known.push_back(p.name);
  std::vector<PartCountSpec> parts;
  int total = 0;
  const std::vector<std::string> items = absl::StrSplit(value, ',');
  for (const std::string& item : items) {
    const std::vector<std::string> kv = absl::StrSplit(item, ':');
    int count = 0;
    if (kv.size() != 2 || kv[0].empty() || !absl::SimpleAtoi(kv[1], &count)) {
      return BadKey("default_parts", value,
                    absl::StrCat("'", item, "' is not type:count (e.g. bracket:20)"));
    }
    if (library.Find(kv[0]) == nullptr) {
      return BadKey("default_parts", value,
                    absl::StrCat("part type '", kv[0], "' is not in the part library (",
                                 absl::StrJoin(known, ", "), ")"));
    }
    if (count < 1 || count > 60) {
      return BadKey("default_parts", value,
                    absl::StrCat("count ", count, " of '", kv[0], "' must lie in [1, 60]"));
    }
    total += count;
    parts.push_back({kv[0], count});
  }
  if (total > 60) {
    return BadKey("default_parts", value, absl::StrCat(total, " parts do not fit the bin (60)"));
  }
  return parts;
}

absl::StatusOr<RobotSimOptions> OptionsFromConfig(const common::Config& config) {
  RobotSimOptions o;
  o.urdf_path = config.GetString("urdf");
  o.limits_path = config.GetString("limits");
  o.cell_path = config.GetString("cell");
  o.parts_dir = config.GetString("parts_dir");
  o.randomization_path = config.GetString("randomization");
  o.control_rate_hz = config.GetDouble("control_rate_hz");
  o.start_station = config.GetString("start_station");
  o.seed = static_cast<uint64_t>(config.GetInt("seed"));
  o.time_mode = config.GetString("time_mode") == "fast" ? TimeMode::kFast : TimeMode::kRealTime;
  o.fast_max_real_time_factor = config.GetDouble("fast_max_real_time_factor");
  o.machine.machining_time_s = config.GetDouble("machining_time_s");
  o.walk_speed = config.GetDouble("walk_speed");
  o.heartbeat_timeout = std::chrono::milliseconds(config.GetInt("heartbeat_timeout_ms"));
  o.randomize = config.GetBool("randomize");
  // The cheap files are read here, so that a bad station or part type stops the service
  // with exit code 2 before it listens; the engine (and the bin) load in Load().
  CELL_ASSIGN_OR_RETURN(const model::PartLibrary library, model::PartLibrary::Load(o.parts_dir));
  CELL_ASSIGN_OR_RETURN(o.default_parts,
                        ParseDefaultParts(config.GetString("default_parts"), library));
  CELL_ASSIGN_OR_RETURN(const model::CellDescription cell, model::LoadCellDescription(o.cell_path));
  if (cell.FindStation(o.start_station) == nullptr) {
    std::vector<std::string> stations;
    for (const model::Station& s : cell.stations) stations.push_back(s.name);
    return BadKey(
        "start_station", o.start_station,
        absl::StrCat("not a station of ", o.cell_path, " (", absl::StrJoin(stations, ", "), ")"));
  }
  return o;
}

class RobotSimService final : public common::ServiceImpl {
 public:
  explicit RobotSimService(RobotSimOptions options)
      : options_(std::move(options)), robot_(&handle_), control_(&handle_) {}

  std::vector<common::RegisteredService> Services() override {
    return {common::Registered<robot::v1::Robot>(&robot_),
            common::Registered<sim::v1::SimControl>(&control_)};
  }

  absl::Status Load() override {
    CELL_ASSIGN_OR_RETURN(std::unique_ptr<RobotSim> sim, RobotSim::Create(options_));
    return handle_.Attach(std::move(sim));
  }

 private:
  RobotSimOptions options_;
  SimHandle handle_;  // owns the engine; destroyed after the services
  RobotService robot_;
  SimControlService control_;
};

}  // namespace
}  // namespace cell::sim

int main(int argc, char** argv) {
  return cell::common::RunService(
      argc, argv,
      {.id = "robot-sim",
       .description = "cell-robot-sim: simulated robot and workstation (Bullet physics, RGB-D)",
       .default_grpc_port = 50060,
       .default_metrics_port = 9107,
       .add_options = cell::sim::AddOptions,
       .create = [](const cell::common::Config& config, std::shared_ptr<prometheus::Registry>)
           -> absl::StatusOr<std::unique_ptr<cell::common::ServiceImpl>> {
         CELL_ASSIGN_OR_RETURN(cell::sim::RobotSimOptions options,
                               cell::sim::OptionsFromConfig(config));
         return std::make_unique<cell::sim::RobotSimService>(std::move(options));
       }});
}
