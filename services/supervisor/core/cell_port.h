#pragma once
// What the machine-tending cycle asks of the robot and of the planning services, one method per
// cycle step. The gRPC adapter implements it over cell.robot.v1, perception, grasp and motion
// (services/supervisor/grpc/grpc_cell_port.h), keeping the data that flows from step to step
// (the RGB-D frame, the detections and scene cloud, the ranked grasps, the planned segments,
// the localized base and fixture) inside itself; tests use a scripted port. The core decides
// only on what each step reports.
//
// Status codes of every method: OK with an outcome in the report for everything the cell
// expects to happen (nothing found, no grasp, nothing held); UNAVAILABLE or DEADLINE_EXCEEDED
// when a service (named in the message, and in `service` of PortError) is down or does not
// answer: the supervisor holds, waits for its health and retries the step; FAILED_PRECONDITION
// when the robot refuses because of its safety state: the supervisor reads Safety(); anything
// else fails the step. `stop` is polled by long calls (a motion in progress is cancelled when
// it turns true: the cell was stopped or aborted).
//
// Times: robot_s robot time (sim time), compute_s wall time of the planning calls.
//
// Thread safety: the supervisor calls a port from one thread at a time, except Safety(),
// Healthy() and RobotTime(), which must be callable concurrently with the others.

#include <functional>
#include <string>
#include <vector>

#include "Eigen/Core"
#include "absl/status/statusor.h"

namespace cell::supervisor {

using StopFn = std::function<bool()>;

/// Common part of every step report.
struct StepReport {
  bool ok = true;          ///< the step did what it should (else `reason` says why)
  std::string reason;      ///< for a person, naming values
  double robot_s = 0.0;    ///< robot time the step took
  double compute_s = 0.0;  ///< wall time spent in planning services
};

enum class Station { kBin, kCnc };
const char* StationName(Station s);  ///< "bin", "cnc"

/// A grasp the grasp planner proposes, as much as the supervisor needs to choose.
struct GraspOption {
  int index = 0;  ///< the port's handle for PlanPick
  std::string part_type;
  Eigen::Vector3d p_base_tcp = Eigen::Vector3d::Zero();  ///< grasp position, robot base frame
  double score = 0.0;
};

struct LookReport : StepReport {
  int parts_found = 0;
  int parts_pickable = 0;
};

struct GraspReport : StepReport {
  std::vector<GraspOption> options;  ///< ranked, best first; empty: NO_GRASP (reason says why)
};

/// How an executed pick (or unload) ended.
enum class HoldOutcome { kHeld, kNothingHeld, kSlipped, kExecutionFailed };

struct PickReport : StepReport {
  HoldOutcome outcome = HoldOutcome::kHeld;
};

/// The CNC machine as the robot reports it.
struct MachineReport {
  bool door_open = false;
  bool clamp_closed = false;
  bool machining = false;
  bool done = false;  ///< a finished cycle not yet unloaded
  double remaining_s = 0.0;
  int cycles_started = 0;
};

/// The robot's safety state.
struct SafetyReport {
  bool emergency_stop = false;
  bool light_curtain = false;  ///< interrupted
  bool door_open = false;      ///< fence door interlock open
  bool protective_stop = false;
  bool reset_required = false;
  std::string message;
  double robot_time_s = 0.0;  ///< robot time of the reading
};

class CellPort {
 public:
  virtual ~CellPort() = default;

  // ---- The bin station --------------------------------------------------------------------
  virtual absl::StatusOr<StepReport> Walk(Station to, const StopFn& stop) = 0;
  /// Arm to the bin view pose, capture and detect the parts (steps MOVE_TO_VIEW, CAPTURE,
  /// DETECT: `on_step` is called as each starts).
  virtual absl::StatusOr<LookReport> LookIntoBin(const std::function<void(int step)>& on_step,
                                                 const StopFn& stop) = 0;
  /// Ranked grasps for the last look (PLAN_GRASP).
  virtual absl::StatusOr<GraspReport> PlanGrasps(const StopFn& stop) = 0;
  /// Plans the pick of one option (PLAN_PICK); ok false: no motion for it.
  virtual absl::StatusOr<StepReport> PlanPick(int option_index, const StopFn& stop) = 0;
  /// Executes the last planned pick (PICK): open, approach, descend, close, lift, transfer.
  virtual absl::StatusOr<PickReport> ExecutePick(const StopFn& stop) = 0;
  /// Shakes the bin (SHAKE_BIN).
  virtual absl::StatusOr<StepReport> ShakeBin(const StopFn& stop) = 0;

  // ---- The CNC station ------------------------------------------------------------------
  virtual absl::StatusOr<MachineReport> Machine() = 0;
  /// Re-localizes the base on the fixture (LOCATE_FIXTURE).
  virtual absl::StatusOr<StepReport> LocateFixture(const StopFn& stop) = 0;
  virtual absl::StatusOr<StepReport> SetDoor(bool open, const StopFn& stop) = 0;
  virtual absl::StatusOr<StepReport> SetClamp(bool closed) = 0;
  /// Takes the finished part out of the fixture (UNLOAD).
  virtual absl::StatusOr<PickReport> Unload(const StopFn& stop) = 0;
  /// Puts the held part on the conveyor and releases it (PLACE_ON_CONVEYOR).
  virtual absl::StatusOr<StepReport> PlaceOnConveyor(const StopFn& stop) = 0;
  /// Inserts the held blank into the fixture compliantly and releases it (LOAD).
  virtual absl::StatusOr<StepReport> Load(const StopFn& stop) = 0;
  virtual absl::StatusOr<StepReport> PressCycleStart(const StopFn& stop) = 0;

  // ---- Anywhere -------------------------------------------------------------------------
  /// The arm to its safe pose (part kept if held).
  virtual absl::StatusOr<StepReport> MoveToSafePose(const StopFn& stop) = 0;
  /// Stops any motion now (brakes hold, part kept).
  virtual absl::Status StopMotion() = 0;
  /// Whether the gripper holds an object now.
  virtual absl::StatusOr<bool> Holding() = 0;
  /// Robot time now, s.
  virtual absl::StatusOr<double> RobotTime() = 0;
  virtual absl::StatusOr<SafetyReport> Safety() = 0;
  /// Resets the robot's safety stop on behalf of a person; FAILED_PRECONDITION while the cause
  /// is still present.
  virtual absl::Status ResetSafety(const std::string& user) = 0;
  /// Whether every service the cycle needs is SERVING; `down` names those that are not.
  virtual bool Healthy(std::vector<std::string>* down) = 0;
};

}  // namespace cell::supervisor
