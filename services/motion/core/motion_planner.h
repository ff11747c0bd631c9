#pragma once
// The motion planner core: IK, collision-free joint-space paths (OMPL), Cartesian segments with
// singularity checks, pick and place sequences, time parameterization, and exact validation of
// every returned trajectory. Robot-agnostic: built from a URDF, an optional SRDF and limits file,
// and an optional cell description (the static world) and part library (attached parts).
//
// Request and result types mirror protos/cell/motion/v1 (the gRPC adapter converts); field
// paths in INVALID_ARGUMENT messages are the proto's ("start.name[2]", "scene.objects[1].id").
// Frames: everything in the robot base frame unless a field says otherwise; scene.X_world_base
// places the cell description around the robot. Units SI, rad.
//
// Thread safety: MotionPlanner is immutable after Create; every method is const and may be
// called from several threads at once (each call builds its own scene and scratch space).
#include <cstdint>
#include <functional>
#include <limits>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "Eigen/Core"
#include "Eigen/Geometry"
#include "absl/status/statusor.h"
#include "services/motion/core/scene_geometry.h"
#include "services/motion/core/time_parameterization.h"

namespace cell::motion {

enum class Outcome {
  kSuccess,
  kNoIk,
  kStartInCollision,
  kGoalInCollision,
  kNoPath,
  kSingular,
  kCartesianCollision,
  kTimeout,
  kValidationFailed,
  kTimeParameterizationFailed,
};
const char* OutcomeName(Outcome outcome);

enum class SegmentKind { kFree, kCartesian, kCompliant, kGripper };
enum class PlannerKind { kDefault, kRrtConnect, kRrtStar, kPrm, kBitStar };

/// Joint positions (and optional velocities) by name, as a request gives them.
struct JointStateIn {
  std::vector<std::string> name;
  std::vector<double> position;  ///< rad or m, parallel to name
  std::vector<double> velocity;  ///< empty (at rest) or parallel to name
};

struct GripperAction {
  bool close = false;
  double width = 0.0;  ///< m
  double speed = 0.0;  ///< m/s
  double force = 0.0;  ///< N
};

/// One named step of a plan: a time-parameterized trajectory (joint_names = the group's joints)
/// or a gripper action.
struct Segment {
  std::string name;
  SegmentKind kind = SegmentKind::kFree;
  std::vector<std::string> joint_names;
  TimedTrajectory trajectory;  ///< empty for kGripper
  GripperAction gripper;
  double max_contact_force = 0.0;  ///< N, kCompliant only
  double duration_s = 0.0;
  double lower_bound_s = 0.0;  ///< rest-to-rest bound of the segment's end points
  /// Smallest exact clearance to the scene at states spread along the trajectory, m.
  double min_clearance = std::numeric_limits<double>::infinity();
};

/// Wall time spent per stage, s.
struct PlanTiming {
  double setup_s = 0.0;     ///< scene building, request checks
  double ik_s = 0.0;        ///< inverse kinematics
  double search_s = 0.0;    ///< sampling-based search
  double simplify_s = 0.0;  ///< shortcutting and smoothing
  double timing_s = 0.0;    ///< time parameterization
  double validate_s = 0.0;  ///< exact validation of the final trajectories
};

struct Plan {
  Outcome outcome = Outcome::kNoPath;
  std::string reason;
  std::vector<Segment> segments;  ///< empty unless kSuccess
  std::string failed_segment;
  Contact contact;
  double min_clearance = 0.0;       ///< m, along the validated plan
  double min_manipulability = 0.0;  ///< m^3, along the plan (0 when not computed)
  double duration_s = 0.0;
  double lower_bound_s = 0.0;
  double planning_time_s = 0.0;  ///< wall, whole request
  PlanTiming timing;
  /// The geometric path of the last free segment (before time parameterization), for benches.
  std::vector<Eigen::VectorXd> free_path;
};

struct PlanningOptions {
  PlannerKind planner = PlannerKind::kDefault;
  double timeout_s = 0.0;  ///< 0: configured
  double velocity_scaling = 0.0;
  double acceleration_scaling = 0.0;
  double jerk_scaling = 0.0;
  double validation_step = 0.0;  ///< m, (0, 0.005]; 0: 0.005
  bool skip_smoothing = false;
  uint64_t seed = 0;  ///< 0: configured
  /// Deadline or cancellation of the call: planning stops when it returns true.
  std::function<bool()> stop;
};

struct CartesianOptions {
  double max_step = 0.0;            ///< m; 0: configured (0.002)
  double max_rotation_step = 0.0;   ///< rad; 0: configured (0.02)
  double min_manipulability = 0.0;  ///< m^3; 0: configured
  double max_joint_step = 0.0;      ///< rad; 0: configured (0.05)
};

struct ObjectIn {
  std::string id;
  std::string frame;  ///< "world" or "base"
  Eigen::Isometry3d X_frame_object = Eigen::Isometry3d::Identity();
  std::vector<model::PlacedShape> shapes;
};

struct AttachedIn {
  std::string id;
  std::string link;
  std::string part_type;                   ///< part library id, or empty for `shapes`
  std::vector<model::PlacedShape> shapes;  ///< X_object_shape
  Eigen::Isometry3d X_link_object = Eigen::Isometry3d::Identity();
  std::vector<std::string> touch_links;
};

struct OccupancyIn {
  std::string frame = "base";           ///< "base" or "world"
  std::vector<Eigen::Vector3d> points;  ///< in frame
  std::vector<uint32_t> labels;         ///< empty or parallel to points
  double resolution = 0.0;              ///< m; 0: configured
  std::vector<uint32_t> ignore_labels;
};

struct SceneIn {
  std::optional<Eigen::Isometry3d> X_world_base;  ///< required
  std::map<std::string, double> articulations;    ///< e.g. "cnc_door" -> opening, m
  std::vector<ObjectIn> objects;
  OccupancyIn occupancy;
  std::vector<AttachedIn> attached;
  std::vector<std::pair<std::string, std::string>> allowed_collisions;
  double padding = 0.0;       ///< m; 0: configured
  double gripper_width = -1;  ///< m; < 0: from the start state
  std::string moveit_scene_yaml;
};

struct PlanToJointsRequest {
  std::string group;
  JointStateIn start;
  JointStateIn goal;
  SceneIn scene;
  PlanningOptions options;
};

struct PlanToPoseRequest {
  std::string group;
  JointStateIn start;
  std::string tip_link;  ///< empty: "tcp"
  Eigen::Isometry3d X_base_tip = Eigen::Isometry3d::Identity();
  double position_tolerance = 0.0;
  double rotation_tolerance = 0.0;
  SceneIn scene;
  PlanningOptions options;
};

struct PlanCartesianRequest {
  std::string group;
  JointStateIn start;
  std::string tip_link;
  std::vector<Eigen::Isometry3d> waypoints;  ///< X_base_tip
  CartesianOptions cartesian;
  double max_contact_force = 0.0;
  SceneIn scene;
  PlanningOptions options;
};

struct PickGoal {
  Eigen::Isometry3d X_base_tcp_pregrasp = Eigen::Isometry3d::Identity();
  Eigen::Isometry3d X_base_tcp_grasp = Eigen::Isometry3d::Identity();
  Eigen::Isometry3d X_base_tcp_lift = Eigen::Isometry3d::Identity();
  JointStateIn transfer_goal;
  double open_width = 0.0;
  GripperAction close;
  AttachedIn part;
  std::vector<uint32_t> part_cloud_labels;
};

struct PlanPickRequest {
  std::string group;
  JointStateIn start;
  PickGoal goal;
  CartesianOptions cartesian;
  SceneIn scene;
  PlanningOptions options;
};

struct PlaceGoal {
  Eigen::Isometry3d X_base_tcp_preplace = Eigen::Isometry3d::Identity();
  Eigen::Isometry3d X_base_tcp_place = Eigen::Isometry3d::Identity();
  Eigen::Isometry3d X_base_tcp_retreat = Eigen::Isometry3d::Identity();
  GripperAction release;
  double max_insertion_force = 0.0;
  std::string attached_object_id;
  JointStateIn depart_goal;
};

struct PlanPlaceRequest {
  std::string group;
  JointStateIn start;
  PlaceGoal goal;
  CartesianOptions cartesian;
  SceneIn scene;
  PlanningOptions options;
};

struct IkTargetIn {
  Eigen::Isometry3d X_base_tip = Eigen::Isometry3d::Identity();
  double position_tolerance = 0.0;
  double rotation_tolerance = 0.0;
  /// This target's seed, the group's joints in group order (empty: the request's seed): the
  /// search starts there and the solutions are sorted by distance from it, so a batch can
  /// continue several IK branches at once (pre-grasp, grasp and lift of many candidates).
  std::vector<double> seed_positions;
  /// Jaw opening for this target's collision check, m; <= 0: the scene's (SceneIn::
  /// gripper_width, else the seed's finger positions).
  double gripper_width = 0.0;
};

struct ComputeIkRequest {
  std::string group;
  std::string tip_link;
  JointStateIn seed;
  std::vector<IkTargetIn> targets;
  uint32_t max_solutions = 0;
  uint32_t restarts = 0;
  std::optional<SceneIn> scene;  ///< collision-check solutions when set
};

struct IkSolutionOut {
  std::vector<double> positions;  ///< group joints
  double manipulability = 0.0;
  double distance_from_seed = 0.0;
  double position_error = 0.0;
  double rotation_error = 0.0;
};

struct IkResultOut {
  Outcome outcome = Outcome::kNoIk;
  std::vector<IkSolutionOut> solutions;
  Contact contact;
};

struct ComputeIkResult {
  std::vector<std::string> joint_names;
  std::vector<IkResultOut> results;
  double compute_time_s = 0.0;
};

/// A trajectory to check, as the robot would receive it.
struct TrajectoryIn {
  std::vector<std::string> joint_names;
  std::vector<double> time_from_start;
  std::vector<std::vector<double>> positions;      ///< per point
  std::vector<std::vector<double>> velocities;     ///< per point, each empty or full
  std::vector<std::vector<double>> accelerations;  ///< per point, each empty or full
};

enum class ViolationKind {
  kCollision,
  kPositionLimit,
  kVelocityLimit,
  kAccelerationLimit,
  kJerkLimit
};

struct Violation {
  ViolationKind kind = ViolationKind::kCollision;
  double time_s = 0.0;
  Contact contact;
  std::string joint;
  double value = 0.0;
  double limit = 0.0;
};

struct CheckTrajectoryRequest {
  TrajectoryIn trajectory;
  JointStateIn fixed_joints;
  SceneIn scene;
  double validation_step = 0.0;
  bool check_dynamics_limits = false;
};

struct CheckTrajectoryResult {
  bool valid = false;
  std::vector<Violation> violations;
  double min_clearance = 0.0;
  uint32_t states_checked = 0;
  double check_time_s = 0.0;
};

struct MotionPlannerConfig {
  std::string urdf_path;
  std::string limits_path;  ///< "" for none (acceleration/jerk then default from velocity)
  std::string srdf_path;    ///< "" for none
  std::string cell_path;    ///< "" for none: scenes must carry moveit_scene_yaml or objects
  std::string parts_path;   ///< part library folder; "" for none
  double default_timeout_s = 2.0;
  double default_padding = 0.0;  ///< m
  double occupancy_resolution = 0.005;
  uint64_t seed = 1;
  PlannerKind default_planner = PlannerKind::kRrtConnect;
  CartesianOptions cartesian{0.002, 0.02, 1e-3, 0.05};
  double sample_dt = 0.008;  ///< s between trajectory points
  uint32_t ik_restarts = 16;
  /// Extra searches (other seeds) for free segments whose path has corners; the fastest
  /// time-parameterized one is kept. Cycle time against planning time; 0 = first path.
  int path_restarts = 0;
  /// PlanPick's lift and transfer carry a part held by friction: their joint velocity limits
  /// are scaled by this, acceleration and jerk limits by carry_acceleration_scaling (1: as the
  /// other segments). At full limits the transfer swung the hand at 7 m/s² and 23 rad/s², and
  /// parts twisted out of the jaws; grasp planning's slip check assumes 2 m/s².
  double carry_velocity_scaling = 1.0;
  double carry_acceleration_scaling = 1.0;
  /// A start state this far outside a joint's limits (rad, or m for prismatic joints) is taken
  /// as on the limit, as MoveIt's start_state_max_bounds_error: a measured joint state settles
  /// a little beyond the limit a motion ended on. Further out: INVALID_ARGUMENT.
  double start_bounds_tolerance = 0.05;
};

class MotionPlanner {
 public:
  /// Loads the robot, SRDF, cell description and part library. INVALID_ARGUMENT / NOT_FOUND
  /// naming the file for anything missing or malformed.
  static absl::StatusOr<std::unique_ptr<MotionPlanner>> Create(const MotionPlannerConfig& config);
  ~MotionPlanner();

  absl::StatusOr<Plan> PlanToJoints(const PlanToJointsRequest& request) const;
  absl::StatusOr<Plan> PlanToPose(const PlanToPoseRequest& request) const;
  absl::StatusOr<Plan> PlanCartesian(const PlanCartesianRequest& request, double* fraction) const;
  absl::StatusOr<Plan> PlanPick(const PlanPickRequest& request) const;
  absl::StatusOr<Plan> PlanPlace(const PlanPlaceRequest& request) const;
  absl::StatusOr<ComputeIkResult> ComputeIk(const ComputeIkRequest& request) const;
  absl::StatusOr<CheckTrajectoryResult> CheckTrajectory(
      const CheckTrajectoryRequest& request) const;

  /// Actuated joint names of the robot (the order of every q vector).
  const std::vector<std::string>& joint_names() const;
  const MotionPlannerConfig& config() const;

  struct Impl;

 private:
  explicit MotionPlanner(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

}  // namespace cell::motion
