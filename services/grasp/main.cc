// cell-grasp: collision-aware, reachable grasps and placements, ranked with a stated score,
// behind cell.grasp.v1.GraspPlanner. Health is NOT_SERVING (and every RPC UNAVAILABLE) while the
// part library loads and the model grasps are analysed (or read from the model cache), SERVING
// after. Reachability goes through the motion service at motion_address.
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <limits>
#include <memory>
#include <optional>
#include <string>
#include <system_error>
#include <utility>
#include <vector>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_split.h"
#include "absl/strings/strip.h"
#include "cell/grasp/v1/grasp.grpc.pb.h"
#include "services/common/core/status_macros.h"
#include "services/common/grpc/server.h"
#include "services/common/model/cell_description.h"
#include "services/common/model/robot_model.h"
#include "services/grasp/core/gripper.h"
#include "services/grasp/core/planner.h"
#include "services/grasp/grpc/grasp_service.h"
#include "services/grasp/grpc/gripper_file.h"
#include "spdlog/spdlog.h"

namespace cell::grasp {
namespace {

constexpr int64_t kMaxInt = std::numeric_limits<int32_t>::max();

std::string DefaultCacheDir() {
  const char* xdg = std::getenv("XDG_CACHE_HOME");
  if (xdg != nullptr && *xdg != '\0') return absl::StrCat(xdg, "/cell-grasp");
  return "/tmp/cell-grasp-cache";
}

void AddModelOptions(common::ConfigSchema& s) {
  s.Path("parts_dir", "", "part library folder (sim/assets/parts): grasp annotations, meshes")
      .Path("cell", "", "cell description (sim/assets/cell/cell.yaml): fixture, conveyor, stations")
      .Path("urdf", "", "robot URDF (sim/assets/robot/humanoid.urdf): the gripper's geometry")
      .Path("limits", "", "companion limits file of the URDF", /*allow_empty=*/true)
      .String("carry_pose", "bin_view",
              "named pose of the limits file the part is carried to after the lift (the slip "
              "check follows the hand there; a request's carry_posture overrides joints); "
              "empty = the grasp's orientation only",
              /*allow_empty=*/true)
      .String("gripper_name", "parallel_90", "gripper_id of the robot's own gripper",
              /*allow_empty=*/false)
      .String("gripper_flange_link", "arm_link_7", "URDF link the gripper is mounted on")
      .String("gripper_tcp_link", "tcp", "URDF link of the TCP frame")
      .String("gripper_finger_joint", "finger_left", "prismatic finger joint (jaw gap = 2 q)")
      .String("gripper_housing_links", "palm,camera_link",
              "comma-separated links forming the palm and housing")
      .Double("gripper_friction", 0.0, 0.0, 2.0,
              "pad friction coefficient; 0 = the part material's")
      .Path("grippers_file", "", "YAML file with more grippers (gripper_file.h); empty = none",
            /*allow_empty=*/true)
      .String("model_cache_dir", "",
              "on-disk cache of the grasps sampled on the CAD, created when missing; empty = "
              "$XDG_CACHE_HOME/cell-grasp, else /tmp/cell-grasp-cache")
      .Bool("model_cache", true, "use the on-disk cache (false: sample at every start)");
}

void AddMotionOptions(common::ConfigSchema& s) {
  const MotionReachabilityOptions r;
  s.Address("motion_address", "127.0.0.1:50054", "motion service, for reachability and IK")
      .Double("motion_timeout_s", 5.0, 0.01, 600,
              "budget of all the ComputeIk calls of a request without a deadline, s")
      .String("ik_group", r.group, "planning group of the reachability IK", false)
      .String("ik_tip_link", r.tip_link, "link whose pose the grasp poses give", false)
      .Int("ik_max_solutions", r.max_solutions, 1, 64,
           "IK solutions asked per pose (one IK branch per candidate is chosen among them)")
      .Int("ik_restarts", r.restarts, 0, 10000, "random IK restarts per pose; 0 = motion's")
      .Double("ik_max_branch_distance", r.max_branch_distance, 0.01, 10,
              "joint distance to the pre-grasp solution beyond which a pose is re-solved, rad")
      .Int("ik_max_reseed_calls", r.max_reseed_calls, 0, 100,
           "extra ComputeIk calls per batch for IK branch jumps")
      .Double("occupancy_resolution", r.occupancy_resolution, 0, 0.1,
              "octree leaf of the scene cloud in the motion scene, m; 0 = motion's");
}

void AddPlannerOptions(common::ConfigSchema& s) {
  const GraspPlannerConfig d;
  const ScoreWeights& w = d.weights;
  s.Double("weights.antipodality", w.antipodality, 0, 1, "score weight: antipodality")
      .Double("weights.friction_margin", w.friction_margin, 0, 1, "score weight: friction margin")
      .Double("weights.slip_margin", w.slip_margin, 0, 1, "score weight: slip margin")
      .Double("weights.clearance", w.clearance, 0, 1, "score weight: clearance")
      .Double("weights.reachability", w.reachability, 0, 1, "score weight: reachability")
      .Double("weights.pickability", w.pickability, 0, 1,
              "score weight: perception's pickability (the six weights sum to 1)")
      .Int("max_grasps", d.max_grasps, 1, kMaxGrasps, "grasps returned for max_grasps 0")
      .Double("min_score", d.min_score, 0, 1, "smallest total score accepted, for min_score 0")
      .Double("approach_distance", d.approach_distance, 0.001, kMaxDistance,
              "pre-grasp to grasp along the approach, m, for approach_distance 0")
      .Double("lift_height", d.lift_height, 0.001, kMaxDistance,
              "lift above the grasp along base z, m, for lift_height 0")
      .Double("open_margin", d.open_margin, 0, 0.1, "opening added to the grasp width, m")
      .Double("grip_force", d.grip_force, 0.1, 10000, "grip force per jaw, N (capped by gripper)")
      .Double("close_speed", d.close_speed, 0.001, 1, "closing speed, m/s")
      .Double("slip_safety_factor", d.slip_safety_factor, 1, 100,
              "the slip check's torque and load stay below the friction limits divided by this")
      .Double("max_approach_tilt", d.max_approach_tilt, 0, 3.1416,
              "largest approach tilt from straight down for bin picks, rad")
      .Int("roll_steps", d.roll_steps, 0, 360,
           "turns of each model grasp about its closing axis (2 pi / roll_steps apart; < 2: none)")
      .Double("roll_min_gain", d.roll_min_gain, 0, 3.1416,
              "a turned grasp is tried when its approach is this much nearer vertical, rad")
      .Double("max_position_stddev", d.max_position_stddev, 0, 0.1,
              "pose uncertainty beyond which model-based grasps are POSE_UNCERTAIN, m")
      .Double("max_rotation_stddev", d.max_rotation_stddev, 0, 1,
              "rotation uncertainty beyond which model-based grasps are POSE_UNCERTAIN, rad")
      .Double("manipulability_full", d.manipulability_full, 1e-6, 10,
              "manipulability at which the reachability term reaches 1, m^3")
      .Int("reachability_batch", d.reachability_batch, 1, 1000,
           "candidates checked for reachability per ComputeIk batch, best first")
      .Int("enough_candidates", d.enough_candidates, 1, 100000,
           "candidates passing the geometric checks after which no further target is tried")
      .Int("min_targets", static_cast<int64_t>(d.min_targets), 1, 1000,
           "target parts tried (in pickability order) before enough_candidates can stop");
  const ModelSamplingOptions& m = d.model_sampling;
  s.Int("model_sampling.surface_samples", m.surface_samples, 0, 1000000,
        "surface points tried for the grasps sampled on the CAD")
      .Int("model_sampling.approach_angles", m.approach_angles, 1, 360,
           "approach directions around each closing axis")
      .Int("model_sampling.depths", m.depths, 1, 100, "pad depths along the approach")
      .Double("model_sampling.min_antipodality", m.min_antipodality, 0, 1,
              "cosine of the largest normal-to-axis angle kept")
      .Int("model_sampling.max_grasps", m.max_grasps, 0, 100000, "sampled grasps kept per part")
      .Int("model_sampling.seed", static_cast<int64_t>(m.seed), 0, kMaxInt, "sampling seed");
  const SceneSamplingOptions& f = d.scene_sampling;
  s.Int("scene_sampling.samples", f.samples, 0, 1000000, "model-free seed points per part")
      .Double("scene_sampling.normal_radius", f.normal_radius, 0.001, 0.1,
              "radius of the scene normals, m")
      .Double("scene_sampling.min_antipodality", f.min_antipodality, 0, 1,
              "cosine of the largest normal-to-axis angle of model-free pairs")
      .Double("scene_sampling.max_approach_tilt", f.max_approach_tilt, 0, 3.1416,
              "largest model-free approach tilt from straight down, rad")
      .Int("scene_sampling.approach_angles", f.approach_angles, 1, 360,
           "model-free approach directions per pair")
      .Int("scene_sampling.seed", static_cast<int64_t>(f.seed), 0, kMaxInt, "sampling seed");
  const WorldOptions& o = d.world;
  s.Double("world.octree_resolution", o.octree_resolution, 0.0005, 0.1,
           "octree leaf of the scene points, m (the motion service's occupancy_resolution)")
      .Bool("world.points_as_motion_sees_them", o.points_as_motion_sees_them,
            "every scene point but the target's label is an obstacle, as for the motion service")
      .Double(
          "world.bin_point_margin", o.bin_point_margin, 0, 0.1,
          "(points_as_motion_sees_them false) scene points this close to the bin belong to it, m")
      .Double(
          "world.part_point_margin", o.part_point_margin, 0, 0.1,
          "(points_as_motion_sees_them false) scene points this close to a part belong to it, m")
      .Double("world.rim_band", o.rim_band, 0, 0.1, "height of the rim band of the walls, m")
      .Double("world.clearance_full", o.clearance_full, 1e-4, 0.1,
              "clearance at which the clearance term reaches 1, m");
  const PlacementConfig& p = d.placement;
  s.Double("placement.approach_distance", p.approach_distance, 0.001, kMaxDistance,
           "pre-place to place along the insertion axis, m")
      .Double("placement.retreat_distance", p.retreat_distance, 0.001, kMaxDistance,
              "retreat after release along the TCP's -z, m")
      .Double("placement.release_margin", p.release_margin, 0, 0.1,
              "opening added to the grasp width for the release, m")
      .Double("placement.max_insertion_force", p.max_insertion_force, 0.1, 10000,
              "force limit of the compliant insertion, N")
      .Double("placement.conveyor_release_height", p.conveyor_release_height, 0, kMaxDistance,
              "release height above the belt, m, for release_height 0");
}

void AddOptions(common::ConfigSchema& schema) {
  AddModelOptions(schema);
  AddMotionOptions(schema);
  AddPlannerOptions(schema);
}

/// Configuration problems found while wiring: INVALID_ARGUMENT naming the key (exit code 2).
absl::Status KeyError(const std::string& key, const absl::Status& status) {
  return absl::InvalidArgumentError(absl::StrCat(key, ": ", status.message()));
}

absl::StatusOr<GraspPlannerConfig> PlannerConfigFrom(const common::Config& c) {
  GraspPlannerConfig d;
  d.parts_dir = c.GetString("parts_dir");
  ScoreWeights& w = d.weights;
  w.antipodality = c.GetDouble("weights.antipodality");
  w.friction_margin = c.GetDouble("weights.friction_margin");
  w.slip_margin = c.GetDouble("weights.slip_margin");
  w.clearance = c.GetDouble("weights.clearance");
  w.reachability = c.GetDouble("weights.reachability");
  w.pickability = c.GetDouble("weights.pickability");
  const double sum = w.antipodality + w.friction_margin + w.slip_margin + w.clearance +
                     w.reachability + w.pickability;
  if (std::abs(sum - 1.0) > 1e-6) {
    return absl::InvalidArgumentError(
        absl::StrCat("weights: the six score weights sum to ", sum, ", they must sum to 1"));
  }
  d.max_grasps = static_cast<uint32_t>(c.GetInt("max_grasps"));
  d.min_score = c.GetDouble("min_score");
  d.approach_distance = c.GetDouble("approach_distance");
  d.lift_height = c.GetDouble("lift_height");
  d.open_margin = c.GetDouble("open_margin");
  d.grip_force = c.GetDouble("grip_force");
  d.close_speed = c.GetDouble("close_speed");
  d.slip_safety_factor = c.GetDouble("slip_safety_factor");
  d.max_approach_tilt = c.GetDouble("max_approach_tilt");
  d.roll_steps = static_cast<int>(c.GetInt("roll_steps"));
  d.roll_min_gain = c.GetDouble("roll_min_gain");
  d.max_position_stddev = c.GetDouble("max_position_stddev");
  d.max_rotation_stddev = c.GetDouble("max_rotation_stddev");
  d.manipulability_full = c.GetDouble("manipulability_full");
  d.reachability_batch = static_cast<int>(c.GetInt("reachability_batch"));
  d.enough_candidates = static_cast<int>(c.GetInt("enough_candidates"));
  d.min_targets = static_cast<size_t>(c.GetInt("min_targets"));
  ModelSamplingOptions& m = d.model_sampling;
  m.surface_samples = static_cast<int>(c.GetInt("model_sampling.surface_samples"));
  m.approach_angles = static_cast<int>(c.GetInt("model_sampling.approach_angles"));
  m.depths = static_cast<int>(c.GetInt("model_sampling.depths"));
  m.min_antipodality = c.GetDouble("model_sampling.min_antipodality");
  m.max_grasps = static_cast<int>(c.GetInt("model_sampling.max_grasps"));
  m.seed = static_cast<uint64_t>(c.GetInt("model_sampling.seed"));
  SceneSamplingOptions& f = d.scene_sampling;
  f.samples = static_cast<int>(c.GetInt("scene_sampling.samples"));
  f.normal_radius = c.GetDouble("scene_sampling.normal_radius");
  f.min_antipodality = c.GetDouble("scene_sampling.min_antipodality");
  f.max_approach_tilt = c.GetDouble("scene_sampling.max_approach_tilt");
  f.approach_angles = static_cast<int>(c.GetInt("scene_sampling.approach_angles"));
  f.seed = static_cast<uint64_t>(c.GetInt("scene_sampling.seed"));
  WorldOptions& o = d.world;
  o.octree_resolution = c.GetDouble("world.octree_resolution");
  o.points_as_motion_sees_them = c.GetBool("world.points_as_motion_sees_them");
  o.bin_point_margin = c.GetDouble("world.bin_point_margin");
  o.part_point_margin = c.GetDouble("world.part_point_margin");
  o.rim_band = c.GetDouble("world.rim_band");
  o.clearance_full = c.GetDouble("world.clearance_full");
  PlacementConfig& p = d.placement;
  p.approach_distance = c.GetDouble("placement.approach_distance");
  p.retreat_distance = c.GetDouble("placement.retreat_distance");
  p.release_margin = c.GetDouble("placement.release_margin");
  p.max_insertion_force = c.GetDouble("placement.max_insertion_force");
  p.conveyor_release_height = c.GetDouble("placement.conveyor_release_height");
  return d;
}

/// The robot's gripper from its URDF plus the grippers file's.
absl::Status AddGrippers(const common::Config& c, const model::RobotModel& robot,
                         GraspPlannerConfig* config) {
  GripperFromRobotOptions o;
  o.name = c.GetString("gripper_name");
  o.flange_link = c.GetString("gripper_flange_link");
  o.tcp_link = c.GetString("gripper_tcp_link");
  o.finger_joint = c.GetString("gripper_finger_joint");
  o.housing_links.clear();
  for (absl::string_view link :
       absl::StrSplit(c.GetString("gripper_housing_links"), ',', absl::SkipWhitespace())) {
    o.housing_links.emplace_back(absl::StripAsciiWhitespace(link));
  }
  o.friction_coefficient = c.GetDouble("gripper_friction");
  absl::StatusOr<Gripper> own = GripperFromRobot(robot, o);
  if (!own.ok()) return KeyError("urdf", own.status());
  config->grippers[own->name] = *own;
  if (const std::string& path = c.GetString("grippers_file"); !path.empty()) {
    absl::StatusOr<std::vector<Gripper>> more = LoadGrippersFile(path);
    if (!more.ok()) return KeyError("grippers_file", more.status());
    for (Gripper& g : *more) {
      if (config->grippers.count(g.name) > 0) {
        return absl::InvalidArgumentError(absl::StrCat("grippers_file: gripper '", g.name,
                                                       "' is already the robot's (gripper_name)"));
      }
      config->grippers[g.name] = std::move(g);
    }
  }
  return absl::OkStatus();
}

absl::StatusOr<std::string> CacheDir(const common::Config& c) {
  if (!c.GetBool("model_cache")) return std::string();
  std::string dir = c.GetString("model_cache_dir");
  if (dir.empty()) dir = DefaultCacheDir();
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec || !std::filesystem::is_directory(dir)) {
    return absl::InvalidArgumentError(absl::StrCat("model_cache_dir: cannot create '", dir,
                                                   "': ", ec ? ec.message() : "not a directory"));
  }
  return dir;
}

GraspServiceOptions ServiceOptionsFrom(const common::Config& c) {
  GraspServiceOptions s;
  MotionReachabilityOptions& r = s.reachability;
  r.motion_address = c.GetString("motion_address");
  r.group = c.GetString("ik_group");
  r.tip_link = c.GetString("ik_tip_link");
  r.max_solutions = static_cast<uint32_t>(c.GetInt("ik_max_solutions"));
  r.restarts = static_cast<uint32_t>(c.GetInt("ik_restarts"));
  r.max_branch_distance = c.GetDouble("ik_max_branch_distance");
  r.max_reseed_calls = static_cast<int>(c.GetInt("ik_max_reseed_calls"));
  r.occupancy_resolution = c.GetDouble("occupancy_resolution");
  s.motion_timeout = std::chrono::milliseconds(
      static_cast<int64_t>(std::max(1.0, 1e3 * c.GetDouble("motion_timeout_s"))));
  s.tcp_link = c.GetString("gripper_tcp_link");
  return s;
}

class GraspServiceImpl final : public common::ServiceImpl {
 public:
  /// Reads the configuration, the robot's gripper and the cell (fast; errors name the key);
  /// the planner itself is built in Load().
  static absl::StatusOr<std::unique_ptr<common::ServiceImpl>> Create(
      const common::Config& config, std::shared_ptr<prometheus::Registry> registry) {
    auto impl = std::unique_ptr<GraspServiceImpl>(new GraspServiceImpl);
    impl->registry_ = std::move(registry);
    CELL_ASSIGN_OR_RETURN(impl->config_, PlannerConfigFrom(config));
    CELL_ASSIGN_OR_RETURN(impl->config_.model_cache_dir, CacheDir(config));
    absl::StatusOr<model::RobotModel> robot =
        model::RobotModel::Load(config.GetString("urdf"), config.GetString("limits"));
    if (!robot.ok()) return KeyError("urdf", robot.status());
    CELL_RETURN_IF_ERROR(AddGrippers(config, *robot, &impl->config_));
    // The carry posture the slip check follows (a named pose of the limits file; without one,
    // a request's carry_posture over its start state).
    const std::string carry = config.GetString("carry_pose");
    if (!carry.empty() && !config.GetString("limits").empty()) {
      const auto pose = robot->named_poses().find(carry);
      if (pose == robot->named_poses().end()) {
        return absl::InvalidArgumentError(absl::StrCat(
            "carry_pose: '", carry, "' is not a named pose of ", config.GetString("limits")));
      }
      const std::string tcp = config.GetString("gripper_tcp_link");
      if (absl::Status fk = robot->ForwardKinematics(pose->second, tcp).status(); !fk.ok()) {
        return KeyError("gripper_tcp_link", fk);
      }
      impl->carry_default_ = pose->second;
    }
    impl->robot_ = std::make_unique<model::RobotModel>(std::move(*robot));
    absl::StatusOr<model::CellDescription> cell =
        model::LoadCellDescription(config.GetString("cell"));
    if (!cell.ok()) return KeyError("cell", cell.status());
    impl->cell_ = std::make_unique<model::CellDescription>(std::move(*cell));
    impl->service_ = std::make_unique<GraspService>(*impl->registry_, ServiceOptionsFrom(config));
    return std::unique_ptr<common::ServiceImpl>(std::move(impl));
  }

  std::vector<common::RegisteredService> Services() override {
    return {common::Registered<v1::GraspPlanner>(service_.get())};
  }

  /// Loads the part library and analyses (or reads from the cache) the model grasps for every
  /// gripper; SERVING comes after.
  absl::Status Load() override {
    const auto start = std::chrono::steady_clock::now();
    absl::StatusOr<std::unique_ptr<GraspPlanner>> planner = GraspPlanner::Create(config_, *cell_);
    if (!planner.ok()) {
      return absl::Status(planner.status().code(),
                          absl::StrCat("grasp planner: ", planner.status().message()));
    }
    size_t grasps = 0;
    for (const model::PartType& part : (*planner)->parts().parts()) {
      for (const auto& [name, gripper] : config_.grippers) {
        if (const auto* g = (*planner)->ModelGrasps(part.name, name); g != nullptr) {
          grasps += g->size();
        }
      }
    }
    spdlog::info(
        "grasp planner loaded in {:.2f} s: {} part types, {} grippers, {} model grasps, "
        "cache {}",
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count(),
        (*planner)->parts().parts().size(), config_.grippers.size(), grasps,
        config_.model_cache_dir.empty() ? "off" : config_.model_cache_dir);
    service_->Attach(std::move(*planner), std::move(cell_), std::move(robot_), carry_default_);
    return absl::OkStatus();
  }

 private:
  GraspServiceImpl() = default;

  std::shared_ptr<prometheus::Registry> registry_;  // the metrics' registry, kept alive
  GraspPlannerConfig config_;
  std::unique_ptr<model::CellDescription> cell_;
  std::unique_ptr<model::RobotModel> robot_;
  std::optional<Eigen::VectorXd> carry_default_;
  std::unique_ptr<GraspService> service_;
};

}  // namespace
}  // namespace cell::grasp

int main(int argc, char** argv) {
  return cell::common::RunService(
      argc, argv,
      {.id = "grasp",
       .description = "cell-grasp: plans collision-free, reachable grasps and placements",
       .default_grpc_port = 50053,
       .default_metrics_port = 9103,
       .add_options = cell::grasp::AddOptions,
       .create = cell::grasp::GraspServiceImpl::Create});
}
