#pragma once
// Private parts of GrpcCellPort shared by its .cc files: the state kept between steps, calls
// with deadlines and stop polling, the status mapping, conversions, and the robot's execution
// of planned segments (grpc_cell_port_robot.cc).
//
// Thread safety: Impl's step state is used by the one thread that calls the steps; stubs are
// thread-safe.

#include <atomic>
#include <chrono>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "Eigen/Geometry"
#include "absl/status/statusor.h"
#include "absl/strings/str_cat.h"
#include "cell/grasp/v1/grasp.grpc.pb.h"
#include "cell/motion/v1/motion.grpc.pb.h"
#include "cell/perception/v1/perception.grpc.pb.h"
#include "cell/robot/v1/robot.grpc.pb.h"
#include "grpc/health/v1/health.grpc.pb.h"
#include "grpcpp/grpcpp.h"
#include "services/common/model/cell_description.h"
#include "services/common/model/part_library.h"
#include "services/common/model/robot_model.h"
#include "services/supervisor/grpc/grpc_cell_port.h"

namespace cell::supervisor {

namespace cpb = ::cell::common::v1;
namespace rpb = ::cell::robot::v1;
namespace ppb = ::cell::perception::v1;
namespace gpb = ::cell::grasp::v1;
namespace mpb = ::cell::motion::v1;

namespace internal {

inline constexpr char kRobot[] = "robot";
inline constexpr char kPerception[] = "perception";
inline constexpr char kGrasp[] = "grasp";
inline constexpr char kMotion[] = "motion";
inline constexpr char kHeldPartId[] = "held_part";

/// A failed call of `service`.`call` as cell_port.h wants it (see grpc_cell_port.h).
absl::Status MapError(const char* service, const char* call, const grpc::Status& status);
/// UNAVAILABLE naming `service` (message "<service> unavailable: <detail>", payload set).
absl::Status Unavailable(const char* service, const std::string& detail);

/// Cancels `context` when `stop` turns true (polled every 20 ms from its own thread) while it
/// lives. No thread when `stop` is empty.
class StopWatch {
 public:
  StopWatch(grpc::ClientContext& context, const StopFn& stop);
  ~StopWatch();
  StopWatch(const StopWatch&) = delete;
  StopWatch& operator=(const StopWatch&) = delete;
  bool fired() const { return fired_.load(); }

 private:
  std::atomic<bool> fired_{false};
  std::atomic<bool> done_{false};
  std::thread thread_;
};

void SetDeadline(grpc::ClientContext& context, double seconds);

/// A unary call with a deadline (s) and stop polling; adds the wall time to `*wall_s` when
/// given. CANCELLED when `stop` ended it.
template <typename Stub, typename Request, typename Response>
absl::StatusOr<Response> Unary(const char* service, const char* call, Stub& stub,
                               grpc::Status (Stub::*method)(grpc::ClientContext*, const Request&,
                                                            Response*),
                               const Request& request, double deadline_s,
                               const StopFn& stop = nullptr, double* wall_s = nullptr) {
  grpc::ClientContext context;
  SetDeadline(context, deadline_s);
  const auto t0 = std::chrono::steady_clock::now();
  Response response;
  grpc::Status status;
  bool fired = false;
  {
    StopWatch watch(context, stop);
    status = (stub.*method)(&context, request, &response);
    fired = watch.fired();
  }
  if (wall_s != nullptr) {
    *wall_s += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  }
  if (fired) return absl::CancelledError(absl::StrCat(service, " ", call, ": stopped"));
  if (!status.ok()) return MapError(service, call, status);
  return response;
}

// ---- Conversions ----------------------------------------------------------------------------
void PoseToProto(const Eigen::Isometry3d& X, cpb::Pose* out);
cpb::Pose ToProto(const Eigen::Isometry3d& X);
/// INVALID_ARGUMENT naming `field` for an unset or non-unit pose.
absl::StatusOr<Eigen::Isometry3d> PoseFromProto(const cpb::Pose& pose, bool has,
                                                const std::string& field);
/// The camera frame at `eye` looking at `target` (world), image x horizontal.
Eigen::Isometry3d LookAt(const Eigen::Vector3d& eye, const Eigen::Vector3d& target);
/// The yaw about the belt's z that brings the tcp at the place, R_B_belt Rz(yaw) R_P_T, nearest
/// R_B_hold (largest trace of R_hold^T R_place): the part turns least on its way to the belt.
double YawClosestTo(const Eigen::Matrix3d& R_B_belt, const Eigen::Matrix3d& R_P_T,
                    const Eigen::Matrix3d& R_B_hold);
/// The trajectory run backwards (same path, times mirrored, velocities negated).
cpb::JointTrajectory Reversed(const cpb::JointTrajectory& t);
double Duration(const cpb::JointTrajectory& t);
std::string OutcomeName(mpb::PlanOutcome o);       ///< "NO_PATH"
std::string OutcomeName(rpb::ExecutionOutcome o);  ///< "TRACKING_ERROR"

/// What the gripper holds, as the port believes it (the plan's X_tcp_part, the measured width).
struct Held {
  std::string part_type;
  Eigen::Isometry3d X_T_P = Eigen::Isometry3d::Identity();
  double width = 0.0;  ///< m, the jaws' opening on the part
  double force = 0.0;  ///< N, grip force
};

/// How a trajectory ended (non-safety outcomes; safety stops are errors).
struct RunResult {
  rpb::ExecutionOutcome outcome = rpb::EXECUTION_OUTCOME_UNSPECIFIED;
  std::string message;
  bool object_held = false;  ///< in the last progress message
};

/// How a plan's execution ended.
struct ExecResult {
  HoldOutcome outcome = HoldOutcome::kHeld;  ///< for picks; places use `ok`
  bool ok = true;
  std::string reason;
  bool compliance_refused = false;  ///< the robot answered UNIMPLEMENTED for compliance
  std::string stopped_at;           ///< segment where it ended when not ok
};

}  // namespace internal

struct GrpcCellPort::Impl {
  GrpcCellPortOptions o;
  model::CellDescription cell;
  model::PartLibrary parts;
  model::RobotModel robot;
  std::unique_ptr<rpb::Robot::Stub> robot_stub;
  std::unique_ptr<ppb::Perception::Stub> perception;
  std::unique_ptr<gpb::GraspPlanner::Stub> grasp;
  std::unique_ptr<mpb::MotionPlanner::Stub> motion;
  struct HealthClient {
    std::string service;
    std::unique_ptr<grpc::health::v1::Health::Stub> stub;
  };
  std::vector<HealthClient> health;

  // ---- Step state -------------------------------------------------------------------------
  std::string station;  ///< where the port walked the robot ("" before the first walk)
  Eigen::Isometry3d X_W_B = Eigen::Isometry3d::Identity();
  bool base_known = false;  ///< X_W_B set (odometry or measured)
  bool localized = false;   ///< X_W_B measured at this stop
  std::optional<cpb::RgbdFrame> frame;
  std::optional<ppb::DetectPartsResponse> detection;
  std::vector<gpb::Grasp> grasps;
  std::optional<mpb::MotionPlan> pick_plan;
  gpb::Grasp pick_grasp;
  std::optional<internal::Held> held;
  std::optional<Eigen::Isometry3d> X_B_fixture;
  /// The part put into the fixture and how it was held (Unload grasps it the same way).
  std::optional<internal::Held> loaded;
  bool compliance_supported = true;
  std::optional<rpb::GripperInfo> gripper_info;
  double compute_s = 0.0;  ///< wall time of the planning calls of the running step

  // ---- Calls (grpc_cell_port.cc) --------------------------------------------------------------
  absl::StatusOr<rpb::RobotState> State();
  absl::StatusOr<double> Now();  ///< robot time
  absl::StatusOr<rpb::GetMachineStateResponse> MachineState();
  absl::StatusOr<rpb::GripperInfo> GripperLimits();
  /// The start state of a plan: arm joints and the finger at half the jaw opening.
  cpb::JointState StartOf(const rpb::RobotState& state) const;
  /// The group's joints at a named pose; INVALID_ARGUMENT for an unknown pose.
  absl::StatusOr<cpb::JointState> NamedPose(const std::string& name) const;
  bool AtPose(const rpb::RobotState& state, const cpb::JointState& pose) const;
  /// The scene as the robot stands now: X_W_B, the door as it is, the held part attached.
  absl::StatusOr<mpb::PlanningScene> Scene();
  absl::StatusOr<Eigen::Isometry3d> BaseOrOdometry();
  mpb::PlanningOptions Planning(double budget_s) const;
  double PlanDeadline(double budget_s) const { return budget_s + o.plan_deadline_margin_s; }
  absl::Status PingPerception(bool need_models);

  // ---- Robot execution (grpc_cell_port_robot.cc) ----------------------------------------------
  /// Runs one trajectory to its end, following the progress stream (`goal_tolerance` 0: the
  /// robot's).
  absl::StatusOr<internal::RunResult> RunTrajectory(const cpb::JointTrajectory& t,
                                                    const std::string& name, bool compliant,
                                                    double max_force, bool stop_on_object_lost,
                                                    const StopFn& stop,
                                                    double goal_tolerance = 0.0);
  absl::StatusOr<rpb::GripperResponse> Gripper(bool close, double width, double speed, double force,
                                               const StopFn& stop);
  absl::Status DeclarePayload(const internal::Held& held);
  absl::Status ClearPayload();
  /// Executes a PlanPick (`part` is what the grip will hold) or a PlanPlace (the held part is
  /// released at "release") segment by segment.
  absl::StatusOr<internal::ExecResult> ExecutePlan(const mpb::MotionPlan& plan,
                                                   const internal::Held* part, const StopFn& stop);
  /// Plans (PlanCartesian) and runs a straight tcp line to X_B_T, the held part allowed to touch
  /// the cell solids `part_may_touch`; "" when done, else why not.
  absl::StatusOr<std::string> CartesianTo(const absl::StatusOr<Eigen::Isometry3d>& X_B_T,
                                          const std::vector<std::string>& part_may_touch,
                                          const StopFn& stop);
  /// X_B_T at the first point of a segment's trajectory (forward kinematics).
  absl::StatusOr<Eigen::Isometry3d> FirstPointTcp(const mpb::Segment& s) const;
  /// X_W of the conveyor's place frame: on the belt, conveyor_place_from_end from its start.
  Eigen::Isometry3d ConveyorPlaceFrame() const;
  /// The cell solids a part rests on in the fixture (plate, pins).
  std::vector<std::string> FixtureSolids() const;
  /// Plans (PlanToJoints) and runs a free motion to `goal`; "" when done, else why not.
  absl::StatusOr<std::string> MoveToJoints(const cpb::JointState& goal, const StopFn& stop);
  /// Plans (PlanToPose of camera_optical) and runs the camera to `view` around `origin_W`.
  absl::StatusOr<std::string> MoveCameraTo(const CameraView& view, const Eigen::Vector3d& origin_W,
                                           const StopFn& stop);
  absl::StatusOr<cpb::RgbdFrame> Capture(const StopFn& stop);

  // ---- Placing (grpc_cell_port_place.cc) ----------------------------------------------------
  /// Whether the part held as `g` holds it can be put where it goes next (`check`):
  /// PlanPlacement at the nominal cnc stop, from the safe pose, the door open. "" when it can,
  /// else why not.
  absl::StatusOr<std::string> PlacementCheck(const gpb::Grasp& g, PickPlacementCheck check,
                                             const StopFn& stop);
  /// PlanPlacement of the held part at the request's target (fixture or conveyor, set by the
  /// caller), from the current state and scene.
  absl::StatusOr<gpb::PlanPlacementResponse> Placement(gpb::PlanPlacementRequest request,
                                                       const StopFn& stop);
  /// PlanPlace of the held part at `placement`, the release raised by `raise` (m) against the
  /// insertion direction, departing to the safe pose; empty with *why when there is no motion.
  absl::StatusOr<std::optional<mpb::MotionPlan>> PlanPlace(const gpb::Placement& placement,
                                                           double raise, const StopFn& stop,
                                                           std::string* why);
};

}  // namespace cell::supervisor
