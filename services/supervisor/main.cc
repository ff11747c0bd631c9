// cell-supervisor: the PackML state machine and the machine-tending cycle with its layered
// recovery, behind cell.supervisor.v1.Supervisor. It drives the robot (robot_address) and calls
// perception, grasp and motion planning through GrpcCellPort; it feeds the robot's heartbeat
// watchdog while it runs. SERVING once the cell description, part library and robot model are
// loaded; the cell starts STOPPED (RESET, then START or RunCycles).
#include <memory>
#include <string>

#include "absl/strings/str_cat.h"
#include "cell/supervisor/v1/supervisor.grpc.pb.h"
#include "services/common/grpc/server.h"
#include "services/supervisor/core/supervisor.h"
#include "services/supervisor/grpc/grpc_cell_port.h"
#include "services/supervisor/grpc/supervisor_service.h"
#include "spdlog/spdlog.h"

namespace cell::supervisor {
namespace {

void AddOptions(common::ConfigSchema& s) {
  const GrpcCellPortOptions p;
  const SupervisorConfig c;
  s.Address("robot_address", p.robot_address, "robot (or robot-sim) service")
      .Address("perception_address", p.perception_address, "perception service")
      .Address("grasp_address", p.grasp_address, "grasp planning service")
      .Address("motion_address", p.motion_address, "motion planning service")
      .Address("calibration_address", "127.0.0.1:50055", "calibration service (not used yet)")
      .String("cell_id", c.cell_id, "cell id reported in the status and to MES", false)
      .Path("cell", "", "cell description (sim/assets/cell/cell.yaml): stations, bin, fixture")
      .Path("parts_dir", "", "part library (sim/assets/parts): grasps, fixture seats")
      .Path("urdf", "", "robot URDF (sim/assets/robot/humanoid.urdf)")
      .Path("limits", "", "companion limits file of the URDF: named poses")
      .String("part_type", c.cycle.part_type, "part type the bin holds", false)
      .Int("bin_parts", c.cycle.bin_parts, 0, 10000, "parts a full bin is believed to hold")
      .Enum("initial_mode", "produce", {"produce", "maintenance", "manual"},
            "PackML unit mode at start")
      .Int("plan_attempts", c.cycle.plan_attempts, 1, 100,
           "grasp options PlanPick tries per look before the pick counts as failed")
      .Int("max_failed_picks", c.cycle.max_failed_picks, 1, 100,
           "consecutive failed picks after which the cell holds with an alarm")
      .Int("max_shakes", c.cycle.max_shakes, 0, 100,
           "bin shakes per pick when nothing is pickable, then the pick counts as failed")
      .Double("avoid_radius_m", c.cycle.avoid_radius_m, 0, 0.5,
              "a grasp within this distance of one that failed in the cycle is not tried, m")
      .Int("step_retries", c.cycle.step_retries, 0, 10,
           "retries of a failed robot step (walk, door, locate, load) before the cell holds")
      .Double("speed_scaling", p.speed_scaling, 0.01, 1, "of every trajectory and walk")
      .Enum("insertion", "auto", {"auto", "compliant", "stiff"},
            "fixture insertion: compliant, stiff, or compliant with a stiff fallback")
      .Int("plan_seed", static_cast<int64_t>(p.plan_seed), 0, 1 << 30,
           "planning seed sent with every motion request; 0 = the motion service's")
      .Bool("heartbeat", true, "feed the robot's heartbeat watchdog (it retreats without)")
      .Int("heartbeat_period_ms", 100, 10, 400, "between heartbeats (the watchdog: 500 ms)");
}

absl::StatusOr<GrpcCellPortOptions> PortOptionsFrom(const common::Config& c) {
  GrpcCellPortOptions p;
  p.robot_address = c.GetString("robot_address");
  p.perception_address = c.GetString("perception_address");
  p.grasp_address = c.GetString("grasp_address");
  p.motion_address = c.GetString("motion_address");
  p.cell_path = c.GetString("cell");
  p.parts_dir = c.GetString("parts_dir");
  p.urdf_path = c.GetString("urdf");
  p.limits_path = c.GetString("limits");
  p.part_types = {c.GetString("part_type")};
  p.speed_scaling = c.GetDouble("speed_scaling");
  const std::string insertion = c.GetString("insertion");
  p.insertion = insertion == "compliant" ? InsertionMode::kCompliant
                : insertion == "stiff"   ? InsertionMode::kStiff
                                         : InsertionMode::kAuto;
  p.plan_seed = static_cast<uint64_t>(c.GetInt("plan_seed"));
  return p;
}

SupervisorConfig SupervisorConfigFrom(const common::Config& c) {
  SupervisorConfig s;
  s.cell_id = c.GetString("cell_id");
  s.cycle.bin_parts = static_cast<int>(c.GetInt("bin_parts"));
  const std::string mode = c.GetString("initial_mode");
  s.initial_mode = mode == "maintenance" ? Mode::kMaintenance
                   : mode == "manual"    ? Mode::kManual
                                         : Mode::kProduce;
  s.cycle.part_type = c.GetString("part_type");
  s.cycle.plan_attempts = static_cast<int>(c.GetInt("plan_attempts"));
  s.cycle.max_failed_picks = static_cast<int>(c.GetInt("max_failed_picks"));
  s.cycle.max_shakes = static_cast<int>(c.GetInt("max_shakes"));
  s.cycle.avoid_radius_m = c.GetDouble("avoid_radius_m");
  s.cycle.step_retries = static_cast<int>(c.GetInt("step_retries"));
  return s;
}

class SupervisorServiceImpl final : public common::ServiceImpl {
 public:
  static absl::StatusOr<std::unique_ptr<common::ServiceImpl>> Create(
      const common::Config& config, std::shared_ptr<prometheus::Registry> registry) {
    auto impl = std::unique_ptr<SupervisorServiceImpl>(new SupervisorServiceImpl);
    impl->registry_ = std::move(registry);
    absl::StatusOr<GrpcCellPortOptions> options = PortOptionsFrom(config);
    if (!options.ok()) return options.status();
    absl::StatusOr<std::unique_ptr<GrpcCellPort>> port = GrpcCellPort::Create(*options);
    if (!port.ok()) return port.status();
    impl->port_ = std::move(*port);
    impl->core_ = std::make_unique<Supervisor>(SupervisorConfigFrom(config), impl->port_.get());
    impl->service_ = std::make_unique<SupervisorService>(*impl->core_, *impl->registry_);
    if (config.GetBool("heartbeat")) {
      HeartbeatOptions h;
      h.robot_address = options->robot_address;
      h.period = std::chrono::milliseconds(config.GetInt("heartbeat_period_ms"));
      impl->heartbeat_ = std::make_unique<HeartbeatSender>(h);
    }
    return std::unique_ptr<common::ServiceImpl>(std::move(impl));
  }

  std::vector<common::RegisteredService> Services() override {
    return {common::Registered<v1::Supervisor>(service_.get())};
  }

  absl::Status Load() override {
    if (heartbeat_ != nullptr) heartbeat_->Start();
    spdlog::info("supervisor ready: cell STOPPED; heartbeat {}",
                 heartbeat_ != nullptr ? "on" : "off");
    return absl::OkStatus();
  }

  void Shutdown() override {
    service_->Shutdown();
    if (heartbeat_ != nullptr) heartbeat_->Stop();  // disarmed: the robot does not retreat
  }

 private:
  SupervisorServiceImpl() = default;

  std::shared_ptr<prometheus::Registry> registry_;
  std::unique_ptr<GrpcCellPort> port_;
  std::unique_ptr<Supervisor> core_;
  std::unique_ptr<SupervisorService> service_;
  std::unique_ptr<HeartbeatSender> heartbeat_;
};

}  // namespace
}  // namespace cell::supervisor

int main(int argc, char** argv) {
  return cell::common::RunService(
      argc, argv,
      {.id = "supervisor",
       .description = "cell-supervisor: runs the machine-tending cycle and its recovery",
       .default_grpc_port = 50051,
       .default_metrics_port = 9101,
       .add_options = cell::supervisor::AddOptions,
       .create = cell::supervisor::SupervisorServiceImpl::Create});
}
