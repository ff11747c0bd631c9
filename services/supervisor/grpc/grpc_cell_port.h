#pragma once
// GrpcCellPort: the machine-tending cycle's steps (core/cell_port.h) over the cell's services:
// cell.robot.v1.Robot (the robot or cell-robot-sim), perception, grasp and motion planning.
// The port keeps what flows from step to step: the localized base pose of the station it stands
// at, the last RGB-D frame with its detections and scene cloud, the ranked grasps, the planned
// pick, the held part (type, X_tcp_part, width) and the measured fixture pose.
//
// Frames as in protos/cell/common/v1/geometry.proto: W world (cell.yaml), B robot base, T tcp,
// P part, F fixture. Every planning call carries X_W_B: the odometry's after a walk, replaced
// by the measured one (Perception.LocateStation at the bin station, Perception.LocateFixture at
// the cnc station).
//
// Status codes (cell_port.h): UNAVAILABLE naming the service ("perception unavailable: ...",
// also as the status payload kServicePayloadUrl = service id) when perception, grasp or motion
// answer UNAVAILABLE, DEADLINE_EXCEEDED or FAILED_PRECONDITION (perception's "models loading"),
// and when the robot answers UNAVAILABLE or DEADLINE_EXCEEDED; FAILED_PRECONDITION from the
// robot (safety stop, watchdog retreat, a refused IO), also when a trajectory or a walk ends by
// a safety stop or the watchdog; CANCELLED when `stop` turned true during a call; anything else
// (INVALID_ARGUMENT from a service, a missing model file) as the service said it, prefixed with
// the service and the call. Expected outcomes (no part, no grasp, no motion, nothing held) are
// OK reports with ok=false or an outcome.
//
// Deadlines: every call carries one (GrpcCellPortOptions); a motion's deadline is derived from
// its duration. `stop` is polled every 20 ms from a helper thread while a long call runs; when
// it turns true the call is cancelled (the robot decelerates the arm, stops the base).
//
// Thread safety: one thread at a time calls the steps; Safety(), Healthy(), RobotTime() and
// StopMotion() may be called concurrently with them (they touch no step state).
//
// HeartbeatSender keeps the robot's heartbeat stream fed from its own thread.

#include <atomic>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "Eigen/Geometry"
#include "absl/base/thread_annotations.h"
#include "absl/status/statusor.h"
#include "services/supervisor/core/cell_port.h"

namespace grpc {
class ClientContext;
}  // namespace grpc

namespace cell::supervisor {

/// Type URL of the absl::Status payload naming the service of an UNAVAILABLE error
/// ("robot", "perception", "grasp", "motion").
inline constexpr char kServicePayloadUrl[] = "type.cell/supervisor.service";

/// The service an error names (kServicePayloadUrl), "" when it names none.
std::string ServiceOf(const absl::Status& status);

/// How the fixture insertion is executed.
enum class InsertionMode {
  kCompliant,  ///< the insert segment with Robot compliance; refused compliance fails the Load
  kStiff,      ///< stiff tracking to `stiff_release_height` above the seat, released there
  kAuto,       ///< compliant; when the robot answers UNIMPLEMENTED for compliance, stiff from
               ///< then on (re-planned from where the arm stopped, nothing else moved)
};

/// Where PlanPick checks that the held part can be put down.
enum class PickPlacementCheck { kNone, kFixture, kConveyor };

/// A camera view the port moves the wrist camera to (LocateStation, LocateFixture): the
/// optical centre at `eye` looking at `target`, both offsets in world axes from the origin of
/// the reference frame (the bin frame for the bin station, the fixture frame for the fixture),
/// m; the image turned by `roll` about the optical axis from keeping its x axis horizontal.
struct CameraView {
  Eigen::Vector3d eye = Eigen::Vector3d::Zero();
  Eigen::Vector3d target = Eigen::Vector3d::Zero();
  double roll = 0.0;  ///< rad about the optical axis from the horizontal image x
};

struct GrpcCellPortOptions {
  // ---- Services (host:port) ------------------------------------------------------------
  std::string robot_address = "127.0.0.1:50060";       ///< cell.robot.v1.Robot
  std::string perception_address = "127.0.0.1:50052";  ///< cell.perception.v1.Perception
  std::string grasp_address = "127.0.0.1:50053";       ///< cell.grasp.v1.GraspPlanner
  std::string motion_address = "127.0.0.1:50054";      ///< cell.motion.v1.MotionPlanner

  // ---- Models (the same files the services load) ------------------------------------------
  std::string cell_path = "sim/assets/cell/cell.yaml";       ///< bin, fixture, door, conveyor
  std::string parts_dir = "sim/assets/parts";                ///< masses, grasps, fixture seats
  std::string urdf_path = "sim/assets/robot/humanoid.urdf";  ///< named poses, groups
  std::string limits_path = "sim/assets/robot/limits.yaml";
  std::vector<std::string> part_types = {"bracket"};  ///< what DetectParts looks for

  // ---- Robot and planning names ---------------------------------------------------------
  std::string group = "arm";               ///< planning group of every motion
  std::string camera_id = "wrist";         ///< Robot.CaptureRgbd camera
  std::string gripper_id = "parallel_90";  ///< the grasp service's gripper (config gripper_name)
  std::string bin_view_pose = "bin_view";  ///< named pose (limits.yaml) of LookIntoBin
  std::string safe_pose = "safe";          ///< named pose for walking, MoveToSafePose, departs
  /// PlanPick's transfer goal after the lift, and the carry posture PlanGrasps checks slip in
  /// (the grasp service's carry_pose). Walk then moves the arm on to safe_pose. (With "safe"
  /// here the part is carried to the walking posture directly; in three tries each, parts
  /// slipped out of the jaws both ways.)
  std::string transfer_pose = "bin_view";
  std::string bin_station = "bin";  ///< station ids of the cell description
  std::string cnc_station = "cnc";
  std::vector<std::string> finger_links = {"finger_left_link", "finger_right_link"};
  std::string finger_joint = "finger_left";  ///< prismatic, jaw gap = 2 q

  // ---- Localization -----------------------------------------------------------------------
  /// After a walk to the bin station: the camera view for Perception.LocateStation (AUTO: the
  /// table tags when decoded, else the bin's floor and two walls), relative to the bin frame.
  /// false: the odometry is kept (Walk reports it).
  bool localize_at_bin = true;
  CameraView bin_station_view = {{-0.17, 0.16, 0.476}, {0.0, 0.27, 0.0}};
  /// The camera views for Perception.LocateFixture, relative to the fixture frame (through the
  /// door opening; LocateFixture opens the door when it is closed and the machine idle), tried
  /// in turn until one localizes: the held part hides a region of the image, so the fixture
  /// is put into other parts of the image (the camera aimed beside it, or turned about its
  /// axis).
  std::vector<CameraView> fixture_views = {{{-0.34, 0.01, 0.43}, {0.0, 0.0, 0.0}, 0.0},
                                           {{-0.34, 0.01, 0.43}, {0.0, 0.10, 0.0}, 0.0},
                                           {{-0.34, 0.01, 0.43}, {0.0, -0.10, 0.0}, 0.0},
                                           {{-0.34, 0.01, 0.43}, {0.0, 0.0, 0.10}, 0.0},
                                           {{-0.34, 0.01, 0.43}, {0.0, 0.0, -0.08}, 0.0},
                                           {{-0.34, 0.01, 0.43}, {0.0, 0.0, 0.0}, -M_PI / 2}};
  /// Also the fixture's geometry (ICP of plate and pins) when no view decodes a tag. Off: with
  /// the held part hiding most of the plate, ICP reported OK 23 mm off the true base.
  bool fixture_geometry_fallback = false;
  double view_position_tolerance = 0.01;  ///< m, PlanToPose of a camera view
  double view_rotation_tolerance = 0.05;  ///< rad

  // ---- Grasping -------------------------------------------------------------------------
  double bin_wall_clearance = 0.005;  ///< m, BinModel.wall_clearance of PlanGrasps
  bool model_free_fallback = true;
  /// GraspOptions.max_grasps (0: the grasp service's, 4): more options for the supervisor to
  /// fall back on, PlanPick refusing those that cannot be placed (pick_placement_check).
  uint32_t max_grasps = 12;  ///< GraspOptions.model_free_fallback
  /// PlanPick refuses (ok=false) a grasp whose part cannot be put, as held, where it goes next
  /// (GraspPlanner.PlanPlacement at the nominal cnc station from the safe pose, reachability
  /// included): there is no regrasp, so such a pick could not be placed. kFixture for the
  /// cycle (the blank is loaded), kConveyor when picked parts go to the outfeed.
  PickPlacementCheck pick_placement_check = PickPlacementCheck::kFixture;
  double close_speed = 0.05;  ///< m/s, jaw speed when a plan's gripper command has none
  double grip_force = 120.0;  ///< N, when a plan's close command has none
  double open_force = 40.0;   ///< N, force limit of opening moves
  // Unload (the part at the fixture seat, grasps from the part library's annotations).
  double unload_approach = 0.08;      ///< m, pre-grasp back along the tcp's z
  double unload_lift = 0.08;          ///< m, lift along the base's z
  double unload_open_margin = 0.012;  ///< m, opening beyond the annotated width
  double max_unload_tilt = 0.8;  ///< rad, largest tilt of an unload approach from straight down

  // ---- Placing ----------------------------------------------------------------------------
  InsertionMode insertion = InsertionMode::kAuto;
  /// Goal tolerance of free motions while a part is held, rad (0: the robot's): the declared
  /// payload assumes the part where the grasp put it, and a part turned in the jaws sags the arm
  /// by more than the robot's default goal tolerance (0.017 rad seen against 0.01).
  double carry_goal_tolerance = 0.03;
  double stiff_release_height = 0.003;  ///< m above the seat where a stiff insertion releases
  Eigen::Vector3d compliance_stiffness_translation = {600, 600, 400};  ///< N/m, tcp axes
  Eigen::Vector3d compliance_stiffness_rotation = {30, 30, 30};        ///< N·m/rad
  /// Where on the belt the part is put: distance from the belt's upstream end, m.
  double conveyor_place_from_end = 0.35;
  /// Height above the belt where the part is released, m (0: the grasp service's 5 mm): the part
  /// may sit a few mm off its assumed place in the jaws, so it is dropped from higher up.
  double conveyor_release_height = 0.03;

  // ---- Execution ------------------------------------------------------------------------
  double speed_scaling = 1.0;       ///< of every trajectory and walk, (0, 1]
  double at_pose_tolerance = 0.01;  ///< rad: the arm counts as at a named pose within this
  /// Scaling of the joint velocity, and of the acceleration and jerk limits, of every motion
  /// planned while a part is held (PlanToJoints, PlanToPose, PlanPlace; PlanPick's lift and
  /// transfer use the motion service's own carry_* scaling, config/motion.yaml): at full limits
  /// the part slipped out of the jaws on the way to the conveyor. In (0, 1].
  double carry_velocity_scaling = 0.6;
  double carry_acceleration_scaling = 0.25;
  double plan_budget_s = 8.0;         ///< PlanningOptions.timeout_s of PlanToJoints/Pose/Pick, s
  double place_plan_budget_s = 15.0;  ///< of PlanPlace (conveyor places take longest), s
  uint64_t plan_seed = 0;             ///< PlanningOptions.seed; 0: the service's

  // ---- Deadlines (every client call sets one), s ------------------------------------------
  double plan_deadline_margin_s = 3.0;  ///< a planning call's deadline: its budget + this
  double perception_deadline_s = 10.0;  ///< DetectParts, LocateStation, LocateFixture
  double grasp_deadline_s = 10.0;       ///< PlanGrasps, PlanPlacement
  double robot_deadline_s = 5.0;        ///< state, IO and other short robot calls
  double capture_deadline_s = 10.0;     ///< CaptureRgbd
  double gripper_deadline_s = 15.0;     ///< Robot.Gripper
  double walk_deadline_s = 60.0;        ///< Robot.Walk
  double door_deadline_s = 30.0;        ///< Robot.SetDoor
  double shake_deadline_s = 30.0;       ///< Robot.ShakeBin
  /// A trajectory's deadline: duration / speed_scaling · this + motion_deadline_margin_s.
  double motion_deadline_factor = 2.0;
  double motion_deadline_margin_s = 15.0;
  double health_deadline_s = 1.0;  ///< grpc.health.v1 Check of Healthy()
};

/// The cycle's steps over gRPC (see the file comment).
class GrpcCellPort final : public CellPort {
 public:
  /// Loads the cell description, the part library and the robot model and creates the
  /// channels (no call is made). INVALID_ARGUMENT naming the option for a bad value, the
  /// model loaders' errors for the files.
  static absl::StatusOr<std::unique_ptr<GrpcCellPort>> Create(const GrpcCellPortOptions& options);
  ~GrpcCellPort() override;
  GrpcCellPort(const GrpcCellPort&) = delete;
  GrpcCellPort& operator=(const GrpcCellPort&) = delete;

  absl::StatusOr<StepReport> Walk(Station to, const StopFn& stop) override;
  absl::StatusOr<LookReport> LookIntoBin(const std::function<void(int step)>& on_step,
                                         const StopFn& stop) override;
  absl::StatusOr<GraspReport> PlanGrasps(const StopFn& stop) override;
  absl::StatusOr<StepReport> PlanPick(int option_index, const StopFn& stop) override;
  absl::StatusOr<PickReport> ExecutePick(const StopFn& stop) override;
  absl::StatusOr<StepReport> ShakeBin(const StopFn& stop) override;

  absl::StatusOr<MachineReport> Machine() override;
  absl::StatusOr<StepReport> LocateFixture(const StopFn& stop) override;
  absl::StatusOr<StepReport> SetDoor(bool open, const StopFn& stop) override;
  absl::StatusOr<StepReport> SetClamp(bool closed) override;
  absl::StatusOr<PickReport> Unload(const StopFn& stop) override;
  absl::StatusOr<StepReport> PlaceOnConveyor(const StopFn& stop) override;
  absl::StatusOr<StepReport> Load(const StopFn& stop) override;
  absl::StatusOr<StepReport> PressCycleStart(const StopFn& stop) override;

  absl::StatusOr<StepReport> MoveToSafePose(const StopFn& stop) override;
  absl::Status StopMotion() override;
  absl::StatusOr<bool> Holding() override;
  absl::StatusOr<double> RobotTime() override;
  absl::StatusOr<SafetyReport> Safety() override;
  absl::Status ResetSafety(const std::string& user) override;
  bool Healthy(std::vector<std::string>* down) override;

  /// X_W_B the port plans with now (odometry or measured), and whether it was measured.
  Eigen::Isometry3d X_world_base() const;
  bool base_localized() const;

  struct Impl;

 private:
  explicit GrpcCellPort(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

struct HeartbeatOptions {
  std::string robot_address = "127.0.0.1:50060";
  std::string client_id = "supervisor";
  std::chrono::milliseconds period{100};            ///< between heartbeats (watchdog: 500 ms)
  std::chrono::milliseconds reconnect_period{500};  ///< after a broken stream
};

/// Feeds Robot.Heartbeat from its own thread while running: one request every `period`, the
/// stream reopened after it breaks. Stop() sends a `disarm` request and closes the stream, so
/// the robot does not retreat. Thread-safe.
class HeartbeatSender {
 public:
  explicit HeartbeatSender(HeartbeatOptions options);
  ~HeartbeatSender();  ///< Stop()
  HeartbeatSender(const HeartbeatSender&) = delete;
  HeartbeatSender& operator=(const HeartbeatSender&) = delete;

  /// Starts the thread (no-op when running).
  void Start();
  /// Disarms the watchdog and ends the stream; returns when the thread has ended (at most
  /// about a second when the robot does not answer).
  void Stop();
  bool running() const;
  /// Heartbeats the robot answered since Start().
  uint64_t acknowledged() const;
  /// The last stream error ("" while the stream is healthy).
  std::string last_error() const;

 private:
  void Run();

  HeartbeatOptions options_;
  mutable std::mutex mu_;
  std::condition_variable cv_;
  bool stopping_ ABSL_GUARDED_BY(mu_) = false;
  bool finished_ ABSL_GUARDED_BY(mu_) = false;  ///< Run() has returned
  std::string last_error_ ABSL_GUARDED_BY(mu_);
  grpc::ClientContext* context_ ABSL_GUARDED_BY(mu_) = nullptr;  ///< of the open stream
  std::atomic<uint64_t> acknowledged_{0};
  std::thread thread_;
};

}  // namespace cell::supervisor
