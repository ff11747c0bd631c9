// cell-motion: IK, collision-free paths, Cartesian segments, pick and place sequences, time
// parameterization and trajectory checks behind cell.motion.v1.MotionPlanner. Health is
// NOT_SERVING (and every RPC UNAVAILABLE) while the robot, its collision geometry, the cell and
// the part library load, SERVING after.
#include <chrono>
#include <limits>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "cell/motion/v1/motion.grpc.pb.h"
#include "services/common/core/status_macros.h"
#include "services/common/grpc/server.h"
#include "services/motion/core/motion_planner.h"
#include "services/motion/grpc/motion_service.h"
#include "spdlog/spdlog.h"

namespace cell::motion {
namespace {

void AddOptions(common::ConfigSchema& schema) {
  const MotionPlannerConfig d;
  schema.Path("urdf", "", "robot URDF (sim/assets/robot/humanoid.urdf)")
      .Path("limits", "", "companion limits file: acceleration, jerk, groups, named poses",
            /*allow_empty=*/true)
      .Path("srdf", "", "SRDF: planning groups, disabled collision pairs; empty = none",
            /*allow_empty=*/true)
      .Path("cell", "",
            "cell description, the static world (sim/assets/cell/cell.yaml); empty = "
            "none (scenes then carry moveit_scene_yaml or objects)",
            /*allow_empty=*/true)
      .Path("parts_dir", "", "part library folder (attached parts by part_type); empty = none",
            /*allow_empty=*/true)
      .Double("default_timeout_s", d.default_timeout_s, 0.001, 600,
              "planning budget of a request with timeout_s 0 and no call deadline, s (wall)")
      .Double("default_padding", d.default_padding, 0, 0.5,
              "obstacle padding of the search for scenes with padding 0, m")
      .Double("occupancy_resolution", d.occupancy_resolution, 0.001, 0.1,
              "octree leaf size of occupancy clouds with resolution 0, m")
      .Int("seed", static_cast<int64_t>(d.seed), 0, std::numeric_limits<int64_t>::max(),
           "seed of the planners' sampling for requests with seed 0")
      .Enum("planner", "rrt_connect", {"rrt_connect", "rrt_star", "prm", "bit_star"},
            "free-space planner of requests with planner DEFAULT")
      .Double("sample_dt", d.sample_dt, 0.001, 0.1, "time between trajectory points, s")
      .Int("path_restarts", d.path_restarts, 0, 20,
           "extra searches for free segments with corners; the fastest path is kept")
      .Double("carry_velocity_scaling", d.carry_velocity_scaling, 0.01, 1,
              "joint velocity limits of PlanPick's lift and transfer (part in hand), fraction")
      .Double("carry_acceleration_scaling", d.carry_acceleration_scaling, 0.01, 1,
              "joint acceleration and jerk limits of PlanPick's lift and transfer, fraction")
      .Double("start_bounds_tolerance", d.start_bounds_tolerance, 0, 0.5,
              "a start state this far beyond a joint limit is taken as on it (rad or m)")
      .Int("ik_restarts", d.ik_restarts, 0, 10000,
           "random IK restarts per target for requests with restarts 0")
      .Double("cartesian.max_step", d.cartesian.max_step, 1e-4, 0.05,
              "largest TCP translation between Cartesian interpolation poses, m")
      .Double("cartesian.max_rotation_step", d.cartesian.max_rotation_step, 1e-3, 0.5,
              "largest TCP rotation between Cartesian interpolation poses, rad")
      .Double("cartesian.min_manipulability", d.cartesian.min_manipulability, 0, 1,
              "smallest Yoshikawa manipulability along Cartesian segments (else SINGULAR), m^3")
      .Double("cartesian.max_joint_step", d.cartesian.max_joint_step, 1e-3, 0.5,
              "largest joint jump between Cartesian interpolation poses, rad");
}

PlannerKind PlannerOf(const std::string& name) {
  if (name == "rrt_star") return PlannerKind::kRrtStar;
  if (name == "prm") return PlannerKind::kPrm;
  if (name == "bit_star") return PlannerKind::kBitStar;
  return PlannerKind::kRrtConnect;
}

MotionPlannerConfig ConfigFrom(const common::Config& config) {
  MotionPlannerConfig c;
  c.urdf_path = config.GetString("urdf");
  c.limits_path = config.GetString("limits");
  c.srdf_path = config.GetString("srdf");
  c.cell_path = config.GetString("cell");
  c.parts_path = config.GetString("parts_dir");
  c.default_timeout_s = config.GetDouble("default_timeout_s");
  c.default_padding = config.GetDouble("default_padding");
  c.occupancy_resolution = config.GetDouble("occupancy_resolution");
  c.seed = static_cast<uint64_t>(config.GetInt("seed"));
  c.default_planner = PlannerOf(config.GetString("planner"));
  c.sample_dt = config.GetDouble("sample_dt");
  c.ik_restarts = static_cast<uint32_t>(config.GetInt("ik_restarts"));
  c.path_restarts = static_cast<int>(config.GetInt("path_restarts"));
  c.carry_velocity_scaling = config.GetDouble("carry_velocity_scaling");
  c.start_bounds_tolerance = config.GetDouble("start_bounds_tolerance");
  c.carry_acceleration_scaling = config.GetDouble("carry_acceleration_scaling");
  c.cartesian.max_step = config.GetDouble("cartesian.max_step");
  c.cartesian.max_rotation_step = config.GetDouble("cartesian.max_rotation_step");
  c.cartesian.min_manipulability = config.GetDouble("cartesian.min_manipulability");
  c.cartesian.max_joint_step = config.GetDouble("cartesian.max_joint_step");
  return c;
}

class MotionServiceImpl final : public common::ServiceImpl {
 public:
  MotionServiceImpl(MotionPlannerConfig config, std::shared_ptr<prometheus::Registry> registry)
      : config_(std::move(config)), registry_(std::move(registry)), service_(*registry_) {}

  std::vector<common::RegisteredService> Services() override {
    return {common::Registered<v1::MotionPlanner>(&service_)};
  }

  absl::Status Load() override {
    const auto start = std::chrono::steady_clock::now();
    CELL_ASSIGN_OR_RETURN(std::unique_ptr<MotionPlanner> planner, MotionPlanner::Create(config_));
    spdlog::info("motion planner loaded in {:.2f} s: {} actuated joints",
                 std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count(),
                 planner->joint_names().size());
    service_.Attach(std::move(planner));
    return absl::OkStatus();
  }

 private:
  MotionPlannerConfig config_;
  std::shared_ptr<prometheus::Registry> registry_;  // the metrics' registry, kept alive
  MotionService service_;
};

}  // namespace
}  // namespace cell::motion

int main(int argc, char** argv) {
  return cell::common::RunService(
      argc, argv,
      {.id = "motion",
       .description = "cell-motion: plans collision-free, time-optimal robot motions",
       .default_grpc_port = 50054,
       .default_metrics_port = 9104,
       .add_options = cell::motion::AddOptions,
       .create = [](const cell::common::Config& config,
                    std::shared_ptr<prometheus::Registry> registry)
           -> absl::StatusOr<std::unique_ptr<cell::common::ServiceImpl>> {
         return std::make_unique<cell::motion::MotionServiceImpl>(cell::motion::ConfigFrom(config),
                                                                  std::move(registry));
       }});
}
