#pragma once
// Value types of the simulated robot's API (RobotSim), mirroring cell.robot.v1 and cell.sim.v1
// without protobuf. Units SI; times in sim seconds unless named wall.

#include <chrono>
#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "Eigen/Core"
#include "Eigen/Geometry"
#include "sim/core/controller.h"
#include "sim/core/machine.h"
#include "sim/core/randomization.h"
#include "sim/core/render/camera_model.h"
#include "sim/core/render/renderer.h"
#include "sim/core/safety.h"

namespace cell::sim {

enum class TimeMode { kRealTime, kFast };

struct PartCountSpec {
  std::string type;
  int count = 0;
};

struct RobotSimOptions {
  std::string urdf_path;           ///< sim/assets/robot/humanoid.urdf
  std::string limits_path;         ///< sim/assets/robot/limits.yaml
  std::string cell_path;           ///< sim/assets/cell/cell.yaml
  std::string parts_dir;           ///< sim/assets/parts
  std::string randomization_path;  ///< sim/config/randomization.yaml; "" = built-in defaults
  double control_rate_hz = 500.0;
  std::string start_station = "bin";
  std::vector<PartCountSpec> default_parts = {{"bracket", 20}};
  uint64_t seed = 1;
  TimeMode time_mode = TimeMode::kRealTime;
  double fast_max_real_time_factor = 200.0;  ///< cap of the fast mode
  MachineParams machine;
  double walk_speed = 0.6;              ///< m/s, nominal gait
  double retreat_speed_scaling = 0.25;  ///< watchdog retreat, fraction of joint limits
  std::chrono::milliseconds heartbeat_timeout{500};
  int render_threads = 2;
  bool start_thread = true;  ///< false: tests step with AdvanceForTest()
  /// Wall clock of the heartbeat watchdog; tests substitute their own.
  std::function<std::chrono::steady_clock::time_point()> wall_clock = [] {
    return std::chrono::steady_clock::now();
  };
  bool randomize = true;          ///< first episode: config preset (else NONE)
  double start_tolerance = 0.05;  ///< rad, default ExecutionOptions.start_tolerance
};

enum class ExecutionOutcome {
  kRunning,
  kSucceeded,
  kCancelled,
  kSafetyStop,
  kWatchdogRetreat,
  kTrackingError,
  kContactForceLimit,
  kObjectLost,
  kGoalNotReached
};

struct ExecutionOptions {
  std::string id;                      ///< "" → the robot assigns one
  double speed_scaling = 1.0;          ///< (0, 1]
  double start_tolerance = 0.0;        ///< rad; 0 → RobotSimOptions.start_tolerance
  double path_tolerance = 0.0;         ///< m TCP; 0 → no tracking-error stop
  double goal_tolerance = 0.0;         ///< rad; 0 → 0.01
  double goal_time_tolerance_s = 0.0;  ///< 0 → 1 s
  bool feedforward = false;
  bool stop_on_object_lost = false;
  double progress_rate_hz = 50.0;
};

struct ExecutionProgress {
  std::string id;
  uint64_t sequence = 0;
  double time_from_start = 0.0;
  double duration = 0.0;
  std::vector<std::string> joint_names;
  std::vector<double> positions, velocities, efforts;
  std::vector<double> joint_error;
  double max_joint_error = 0.0;
  double tcp_error = 0.0, max_tcp_error = 0.0, tcp_rotation_error = 0.0;
  bool object_held = false;
  bool done = false;
  ExecutionOutcome outcome = ExecutionOutcome::kRunning;
  std::string message;
  double sim_time = 0.0;
};

enum class GripperAction { kOpen, kClose };
enum class GripperOutcome { kWidthReached, kObjectGripped, kNoObject, kObstructed };

struct GripperCommand {
  GripperAction action = GripperAction::kOpen;
  double width = 0.09;  ///< m
  double speed = 0.1;   ///< m/s
  double force = 100;   ///< N
};

struct GripperResult {
  GripperOutcome outcome = GripperOutcome::kWidthReached;
  bool object_held = false;
  double width = 0.0, force = 0.0, duration = 0.0, sim_time = 0.0;
};

enum class WalkOutcome { kArrived, kSafetyStop, kWatchdogRetreat };

struct WalkResult {
  WalkOutcome outcome = WalkOutcome::kArrived;
  std::string station;
  Eigen::Isometry3d X_W_base_odometry = Eigen::Isometry3d::Identity();
  double duration = 0.0;
};

struct RgbdCapture {
  RgbdImage image;
  CameraModel nominal_camera;  ///< what the robot reports (not the true camera)
  Eigen::Isometry3d X_base_C_nominal = Eigen::Isometry3d::Identity();
  Eigen::VectorXd q;  ///< joint positions at capture
  double sim_time = 0.0;
};

struct MachineSnapshot {
  DoorMotion door = DoorMotion::kClosed;
  double door_opening = 0.0;
  bool clamp_closed = false;
  Machining machining = Machining::kIdle;
  double machining_remaining_s = 0.0;
  bool conveyor_running = false;
  int parts_on_conveyor = 0;
  int parts_delivered = 0;
  int cycles_started = 0;
};

struct SafetySnapshot {
  bool stopped = false;
  SafetyCause cause = SafetyCause::kNone;
  SafetyInputs inputs;
  double stopped_at = 0.0;
  bool watchdog_armed = false;
  bool watchdog_tripped = false;
  bool retreating = false;
  std::string reason;
};

struct RobotSnapshot {
  double sim_time = 0.0;
  std::vector<std::string> joint_names;  ///< actuated joints
  Eigen::VectorXd q, qd, tau, temperature;
  double gripper_width = 0.0, gripper_force = 0.0;
  bool object_held = false;
  Eigen::Isometry3d X_W_base_odometry = Eigen::Isometry3d::Identity();
  Eigen::Isometry3d X_base_tcp = Eigen::Isometry3d::Identity();
  std::string station;
  SafetySnapshot safety;
  bool moving = false;
  bool walking = false;
  std::string trajectory_id;  ///< running trajectory, "" when none
  bool dynamics_model = false;
  std::optional<Payload> payload;  ///< as declared by SetPayload; nullopt when none
};

enum class PartLocationKind { kBin, kGripper, kFixture, kConveyor, kDelivered, kFloor, kOther };
const char* PartLocationName(PartLocationKind kind);

struct PartRecord {
  std::string id;  ///< "part-07"
  std::string type;
  int body = -1;  ///< PhysicsWorld part id; -1 after delivery
  bool machined = false;
  bool delivered = false;
};

struct PartTruthValue {
  std::string id, type;
  PartLocationKind location = PartLocationKind::kBin;
  bool machined = false;
  Eigen::Isometry3d X_W_part = Eigen::Isometry3d::Identity();
  bool seated = false;
  double seat_position_error = 0.0, seat_rotation_error = 0.0;
  Eigen::Isometry3d X_tcp_part = Eigen::Isometry3d::Identity();
};

struct GroundTruth {
  std::vector<PartTruthValue> parts;
  Eigen::Isometry3d X_W_base = Eigen::Isometry3d::Identity();
  Eigen::Isometry3d X_W_base_odometry = Eigen::Isometry3d::Identity();
  CameraModel true_camera;
  Eigen::Isometry3d X_base_C_true = Eigen::Isometry3d::Identity();
  uint32_t robot_collisions = 0;
  double max_penetration = 0.0;
  /// "link:<name> ~ solid:<name>" for each robot-workstation contact pair ever seen.
  std::vector<std::string> collision_pairs;
  double sim_time = 0.0;
};

enum class FaultType {
  kCameraDropout,
  kDepthHoleBurst,
  kPartSlip,
  kBaseOffset,
  kJointOverheat,
  kLightCurtainBreach,
  kEmergencyStop,
  kDroppedHeartbeats,
  kDoorInterlock
};

struct FaultCommand {
  FaultType type = FaultType::kCameraDropout;
  double delay_s = 0.0;     ///< sim seconds from now until it starts
  double duration_s = 0.0;  ///< sim seconds (wall for kDroppedHeartbeats); 0 = until cleared
  int frames = 0;           ///< camera faults: captures affected; 0 = for the duration
  bool drop = false;        ///< kPartSlip: the part falls out
  double magnitude = 0.0;   ///< hole fraction, slip force (N), offset (m), temperature (°C)
  int joint = -1;           ///< kJointOverheat: actuated joint index, -1 = all
  Eigen::Vector3d offset = Eigen::Vector3d::Zero();  ///< kBaseOffset: x, y (m), yaw (rad)
};

struct ActiveFault {
  std::string id;  ///< "fault-3"
  FaultCommand command;
  double starts = 0.0;  ///< sim time
  std::chrono::steady_clock::time_point wall_start{};
  int frames_used = 0;
};

struct ResetCommand {
  uint64_t seed = 1;
  bool randomize = true;                         ///< preset CONFIG (true) or NONE (false)
  std::optional<RandomizationConfig> overrides;  ///< full config to use instead, if set
  std::vector<PartCountSpec> parts;              ///< empty → options default
  std::string start_station;                     ///< empty → options default
};

struct ResetResult {
  uint64_t digest = 0;  ///< FNV-1a over every part pose's bytes
  int parts = 0;
  double settle_time = 0.0;  ///< sim seconds the bin took to settle
};

}  // namespace cell::sim
