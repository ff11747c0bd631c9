#include "services/supervisor/core/supervisor_types.h"

#include "services/supervisor/core/cell_port.h"

namespace cell::supervisor {

const char* StepName(Step s) {
  switch (s) {
    case Step::kNone:
      return "NONE";
    case Step::kWalkToBin:
      return "WALK_TO_BIN";
    case Step::kMoveToView:
      return "MOVE_TO_VIEW";
    case Step::kCapture:
      return "CAPTURE";
    case Step::kDetect:
      return "DETECT";
    case Step::kPlanGrasp:
      return "PLAN_GRASP";
    case Step::kPlanPick:
      return "PLAN_PICK";
    case Step::kPick:
      return "PICK";
    case Step::kShakeBin:
      return "SHAKE_BIN";
    case Step::kWalkToCnc:
      return "WALK_TO_CNC";
    case Step::kLocateFixture:
      return "LOCATE_FIXTURE";
    case Step::kOpenDoor:
      return "OPEN_DOOR";
    case Step::kUnload:
      return "UNLOAD";
    case Step::kPlaceOnConveyor:
      return "PLACE_ON_CONVEYOR";
    case Step::kLoad:
      return "LOAD";
    case Step::kClamp:
      return "CLAMP";
    case Step::kCloseDoor:
      return "CLOSE_DOOR";
    case Step::kCycleStart:
      return "CYCLE_START";
    case Step::kWalkBack:
      return "WALK_BACK";
    case Step::kWaitMachine:
      return "WAIT_MACHINE";
    case Step::kRecover:
      return "RECOVER";
  }
  return "?";
}

const char* PickKindName(PickKind k) {
  switch (k) {
    case PickKind::kUnspecified:
      return "UNSPECIFIED";
    case PickKind::kSucceeded:
      return "SUCCEEDED";
    case PickKind::kNoPartFound:
      return "NO_PART_FOUND";
    case PickKind::kNoGrasp:
      return "NO_GRASP";
    case PickKind::kNoMotion:
      return "NO_MOTION";
    case PickKind::kNothingHeld:
      return "NOTHING_HELD";
    case PickKind::kSlipped:
      return "SLIPPED";
    case PickKind::kExecutionFailed:
      return "EXECUTION_FAILED";
  }
  return "?";
}

const char* RecoveryTierName(RecoveryTier t) {
  switch (t) {
    case RecoveryTier::kRobot:
      return "robot";
    case RecoveryTier::kService:
      return "service";
    case RecoveryTier::kTask:
      return "task";
    case RecoveryTier::kUnspecified:
      return "unspecified";
  }
  return "?";
}

const char* StationName(Station s) { return s == Station::kBin ? "bin" : "cnc"; }

EventKind KindOf(const EventBody& body) {
  struct V {
    EventKind operator()(const StateChanged&) const { return EventKind::kStateChanged; }
    EventKind operator()(const ModeChanged&) const { return EventKind::kModeChanged; }
    EventKind operator()(const StepChanged&) const { return EventKind::kStepChanged; }
    EventKind operator()(const PickResult&) const { return EventKind::kPickResult; }
    EventKind operator()(const CycleResult&) const { return EventKind::kCycleResult; }
    EventKind operator()(const AlarmEvent&) const { return EventKind::kAlarm; }
    EventKind operator()(const RecoveryEvent&) const { return EventKind::kRecovery; }
    EventKind operator()(const StatusMarker&) const { return EventKind::kStatus; }
  };
  return std::visit(V{}, body);
}

}  // namespace cell::supervisor
