#pragma once
// Plain value types of the supervisor core: time stamps on the cell's two clocks, stop reasons,
// cycle steps, alarms, pick and cycle results, recoveries and the events that carry them. They
// mirror cell.supervisor.v1 (protos/cell/supervisor/v1/), with the same enum numbers; the gRPC
// adapter converts one to one.
//
// Thread safety: value types.

#include <cstdint>
#include <map>
#include <string>
#include <variant>

#include "absl/time/time.h"
#include "services/supervisor/core/packml.h"

namespace cell::supervisor {

/// A moment on both clocks (robot time: sim time in simulation; wall: UTC).
struct Stamp {
  double robot_time_s = 0.0;
  absl::Time wall = absl::UnixEpoch();
};

/// Why the cell stopped, held, suspended or aborted (StopReasonCode numbers).
enum class StopCode : int {
  kUnspecified = 0,
  kOperatorCommand = 1,
  kEmergencyStop = 2,
  kLightCurtain = 3,
  kDoorInterlock = 4,
  kPickFailures = 5,
  kServiceUnavailable = 6,
  kStarved = 7,
  kBlocked = 8,
  kRobotFault = 9,
  kMachineFault = 10,
  kPartUnaccounted = 11,
  kStepFailed = 12,
};

struct StopReason {
  StopCode code = StopCode::kUnspecified;
  std::string message;
  Stamp stamp;
};

/// A step of the machine-tending cycle (CycleStep numbers).
enum class Step : int {
  kNone = 0,
  kWalkToBin = 1,
  kMoveToView = 2,
  kCapture = 3,
  kDetect = 4,
  kPlanGrasp = 5,
  kPlanPick = 6,
  kPick = 7,
  kShakeBin = 8,
  kWalkToCnc = 9,
  kLocateFixture = 10,
  kOpenDoor = 11,
  kUnload = 12,
  kPlaceOnConveyor = 13,
  kLoad = 14,
  kClamp = 15,
  kCloseDoor = 16,
  kCycleStart = 17,
  kWalkBack = 18,
  kWaitMachine = 19,
  kRecover = 20,
};
const char* StepName(Step s);  ///< "WALK_TO_BIN", ... ("NONE" for kNone)

enum class AlarmSeverity : int {
  kUnspecified = 0,
  kInfo = 1,
  kWarning = 2,
  kError = 3,
  kCritical = 4
};

struct Alarm {
  std::string alarm_id;  ///< "a-000001"
  uint32_t code = 0;     ///< StopCode number when it stopped the cell, else >= 1000
  AlarmSeverity severity = AlarmSeverity::kUnspecified;
  std::string message;
  std::string source;  ///< service id or step name
  bool active = true;
  bool acknowledged = false;
  Stamp raised;
  absl::Time cleared_at = absl::InfinitePast();       ///< InfinitePast while active
  absl::Time acknowledged_at = absl::InfinitePast();  ///< InfinitePast until acknowledged
  std::string acknowledged_by;
  std::string acknowledgement_comment;
};

/// Supervisor-specific alarm codes (>= 1000); stop alarms use their StopCode.
inline constexpr uint32_t kAlarmRecoveryRepeated = 1001;
inline constexpr uint32_t kAlarmPartAccounting = 1002;

enum class PickKind : int {
  kUnspecified = 0,
  kSucceeded = 1,
  kNoPartFound = 2,
  kNoGrasp = 3,
  kNoMotion = 4,
  kNothingHeld = 5,
  kSlipped = 6,
  kExecutionFailed = 7,
};
const char* PickKindName(PickKind k);  ///< "SUCCEEDED", "NOTHING_HELD", ...

enum class CycleKind : int { kUnspecified = 0, kSucceeded = 1, kFailed = 2, kInterrupted = 3 };

enum class RecoveryTier : int { kUnspecified = 0, kRobot = 1, kService = 2, kTask = 3 };
enum class RecoveryPhase : int { kUnspecified = 0, kStarted = 1, kSucceeded = 2, kFailed = 3 };
const char* RecoveryTierName(RecoveryTier t);  ///< "robot", "service", "task" (metric labels)

// ---- Events (WatchEvents) -------------------------------------------------------------------

enum class EventKind : int {
  kUnspecified = 0,
  kStateChanged = 1,
  kModeChanged = 2,
  kStepChanged = 3,
  kPickResult = 4,
  kCycleResult = 5,
  kAlarm = 6,
  kRecovery = 7,
  kStatus = 8,
};

struct StateChanged {
  State previous = State::kUndefined;
  State state = State::kUndefined;
  Command command = Command::kUndefined;  ///< kUndefined for internal transitions
  std::string user;
  StopReason stop_reason;  ///< into Stopping, Holding, Suspending, Aborting
};

struct ModeChanged {
  Mode previous = Mode::kInvalid;
  Mode mode = Mode::kInvalid;
  std::string user;
};

struct StepChanged {
  uint64_t cycle_id = 0;
  Step step = Step::kNone;
  double previous_step_duration_s = 0.0;  ///< robot time
};

struct PickResult {
  uint64_t cycle_id = 0;
  uint32_t attempt = 0;
  PickKind result = PickKind::kUnspecified;
  std::string reason;
  std::string part_type;
  std::string recording_id;
};

struct CycleResult {
  uint64_t cycle_id = 0;
  CycleKind result = CycleKind::kUnspecified;
  std::string part_type;
  Step failed_step = Step::kNone;
  std::string reason;
  double duration_s = 0.0;                 ///< robot time, cycle start to cycle start pressed
  double compute_s = 0.0;                  ///< wall
  std::map<Step, double> compute_by_step;  ///< wall, the planning calls of each step
  uint32_t pick_attempts = 0;
  uint32_t recoveries = 0;
  Stamp started;
  std::string recording_id;
};

enum class AlarmTransition : int { kUnspecified = 0, kRaised = 1, kAcknowledged = 2, kCleared = 3 };

struct AlarmEvent {
  AlarmTransition transition = AlarmTransition::kUnspecified;
  Alarm alarm;
};

struct RecoveryEvent {
  std::string recovery_id;  ///< "r-000001"
  RecoveryTier tier = RecoveryTier::kUnspecified;
  RecoveryPhase phase = RecoveryPhase::kUnspecified;
  std::string cause;        ///< metric label: "perception_unavailable", "nothing_held", "no_grasp"
  std::string action;       ///< "retry next candidate", "shake bin", "hold and wait for health"
  double duration_s = 0.0;  ///< wall, 0 in the STARTED event
  uint64_t cycle_id = 0;
};

/// A status snapshot is assembled by the adapter from Supervisor::Status(); in the log it is a
/// marker only.
struct StatusMarker {};

using EventBody = std::variant<StateChanged, ModeChanged, StepChanged, PickResult, CycleResult,
                               AlarmEvent, RecoveryEvent, StatusMarker>;

/// The kind of an event body.
EventKind KindOf(const EventBody& body);

struct Event {
  uint64_t sequence = 0;
  Stamp stamp;
  bool gap = false;  ///< events before this one were dropped for this reader
  EventBody body;
};

}  // namespace cell::supervisor
