#pragma once
// The machine-tending cycle as a resumable sequence of steps over a CellPort, with the
// task-level recovery (architecture.md §7, tier 3). One arm and one gripper: a finished part
// must leave the fixture before the next blank can be carried to it, so a cycle is
//
//   [finished part in the fixture]  WAIT_MACHINE, OPEN_DOOR, LOCATE_FIXTURE, UNLOAD,
//                                   PLACE_ON_CONVEYOR
//   the pick (cycle time from here)  WALK_TO_BIN, MOVE_TO_VIEW, CAPTURE, DETECT, PLAN_GRASP,
//                                   PLAN_PICK, PICK  (with recovery, below)
//   the load                         WALK_TO_CNC, LOCATE_FIXTURE, OPEN_DOOR, LOAD, CLAMP,
//                                   CLOSE_DOOR, CYCLE_START  (cycle time to here)
//
// and the robot waits at the machine while it machines (the next cycle's WAIT_MACHINE). The
// cycle time is robot time from the start of the pick to cycle start pressed (targets.md).
// A cycle starts from what the part accounting believes: a blank already in the gripper goes
// straight to the load, a finished part in the gripper to the conveyor.
//
// Recovery of a pick: a pick that fails (nothing held, slipped, execution failed) → look again
// and take the next candidate, never one within `avoid_radius_m` of a grasp that failed in this
// cycle; no motion for any of the first `plan_attempts` options, NO_GRASP or nothing pickable →
// shake the bin and look again (at most `max_shakes` per pick; no motion after them: look
// again); `max_failed_picks` failed
// picks in a row → the arm to its safe pose and the runner returns kPickFailures (the
// supervisor holds and raises an alarm). A step whose service is unavailable returns
// kServiceUnavailable with the step kept: Run() after the service is back repeats it.
//
// Thread safety: not thread-safe; the supervisor's worker thread owns it.

#include <cstdint>
#include <functional>
#include <map>
#include <string>
#include <vector>

#include "Eigen/Core"
#include "services/supervisor/core/cell_port.h"
#include "services/supervisor/core/part_ledger.h"
#include "services/supervisor/core/supervisor_types.h"

namespace cell::supervisor {

struct CycleConfig {
  std::string part_type = "bracket";  ///< what the bin holds
  int bin_parts = 20;                 ///< a full bin (a look into a bin believed empty that
                                      ///< finds parts: the operator brought a new one)
  int plan_attempts = 3;              ///< options tried by PlanPick per look
  int max_failed_picks = 3;           ///< consecutive, then hold and alarm
  int max_shakes = 6;                 ///< per pick, then it counts as a failed pick
  double avoid_radius_m = 0.01;       ///< a failed grasp's neighbourhood, not tried again
  int step_retries = 1;               ///< a failed robot step (walk, door, load) is retried once
  double machine_poll_s = 0.5;        ///< robot time between machine-state polls while waiting
};

/// What the runner reports to, and asks of, the supervisor.
class CycleHost {
 public:
  virtual ~CycleHost() = default;
  /// A hold, suspend, stop or abort is pending: return at the next step boundary.
  virtual bool PauseRequested() = 0;
  /// A stop or abort: cancel the motion in progress (passed to the port as `stop`).
  virtual bool StopRequested() = 0;
  virtual void OnStep(uint64_t cycle_id, Step step, double previous_step_s) = 0;
  virtual void OnPick(const PickResult& result) = 0;
  virtual void OnCycle(const CycleResult& result) = 0;
  /// A finished part was put on the conveyor.
  virtual void OnPartDelivered(const PartRecord& part) = 0;
  /// A task-level recovery started (returns its id) or ended.
  virtual std::string OnRecoveryStarted(const std::string& cause, const std::string& action,
                                        uint64_t cycle_id) = 0;
  virtual void OnRecoveryEnded(const std::string& id, bool succeeded) = 0;
  /// Waits `robot_s` of robot time (or less when a pause is requested).
  virtual void Wait(double robot_s) = 0;
};

enum class RunExit {
  kCycleDone,           ///< the cycle ended (result reported by OnCycle)
  kPaused,              ///< a pause was requested; Run() resumes at the same step
  kServiceUnavailable,  ///< `service` down; Run() repeats the step
  kSafety,              ///< the robot refused: safety stop (read the safety state)
  kPickFailures,        ///< max_failed_picks in a row; robot at its safe pose
  kStarved,             ///< nothing in the bin
  kStepFailed,          ///< a step failed beyond its retries (`step`, `reason`)
  kStopped,             ///< stop or abort: the cycle was abandoned
};
const char* RunExitName(RunExit e);

struct RunResult {
  RunExit exit = RunExit::kCycleDone;
  Step step = Step::kNone;
  std::string reason;
  std::string service;  ///< for kServiceUnavailable
};

class CycleRunner {
 public:
  CycleRunner(CellPort& port, PartLedger& ledger, const CycleConfig& config);

  /// Runs the current cycle (a new one when none is open) until it ends or must pause.
  RunResult Run(CycleHost& host);
  /// Completing: the last finished part from the fixture to the conveyor (nothing when the
  /// fixture is believed empty). kCycleDone when done.
  RunResult Finish(CycleHost& host);
  /// Ends the open cycle as interrupted (stop, abort); the next Run starts a new one.
  void Abandon(CycleHost& host, const std::string& reason);

  bool in_cycle() const { return phase_ != Phase::kIdle; }
  uint64_t cycle_id() const { return cycle_id_; }
  Step step() const { return step_; }
  uint32_t pick_attempt() const { return attempt_; }
  double cycle_elapsed_s(double robot_now) const;
  /// Resets the consecutive-failure count (an operator unheld the cell after the alarm).
  void AcknowledgeFailures() {
    failed_picks_ = 0;
    avoid_.clear();
  }
  int consecutive_failed_picks() const { return failed_picks_; }
  /// Forgets where the robot stands (a reset: the next step walks to where it needs to be).
  void ForgetStation() { station_.reset(); }

 private:
  enum class Phase {
    kIdle,
    kBegin,
    kUnloadWaitMachine,
    kUnloadOpenDoor,
    kUnloadLocate,
    kUnload,
    kPlaceOnConveyor,
    kWalkToBin,
    kLook,
    kPlanGrasp,
    kPlanPick,
    kPick,
    kShake,
    kWalkToCnc,
    kLocate,
    kOpenDoor,
    kLoad,
    kClamp,
    kCloseDoor,
    kCycleStart,
    kDone,
  };

  // One step of the current phase: advances phase_ or returns an exit.
  std::optional<RunResult> Advance(CycleHost& host);
  std::optional<RunResult> AdvancePick(CycleHost& host);
  std::optional<RunResult> AdvanceMachine(CycleHost& host);
  // Walks to `station` unless the robot is believed there (WALK_TO_BIN / WALK_TO_CNC).
  std::optional<RunResult> EnsureAt(CycleHost& host, Station station);
  // A robot step that reported ok=false: retried step_retries times (each retry a task-tier
  // recovery "step_failed_<step>", so the reason is in the events and the log), then
  // kStepFailed.
  std::optional<RunResult> StepFailed(Step step, const std::string& reason);
  // A robot step succeeded: when it is the step being retried, its retries end (the pending
  // retry recovery succeeded). Steps run in between (LOAD re-localizes before it inserts
  // again) leave the count alone, so a LOAD that keeps failing gives up after step_retries.
  void StepDone(Step step);
  // Ends a pending retry recovery (when the step gave up or the run left the cycle).
  void EndStepRecovery(bool succeeded);
  // Enters `step` (reports the previous step's duration).
  void Enter(CycleHost& host, Step step);
  // Maps a port status to an exit (nullopt for OK).
  std::optional<RunResult> FromStatus(const absl::Status& status, Step step);
  // A pick attempt failed: recover (look again) or give up after max_failed_picks.
  std::optional<RunResult> PickFailed(CycleHost& host, PickKind kind, const std::string& reason);
  void EndCycle(CycleHost& host, CycleKind kind, const std::string& reason);
  StopFn Stop(CycleHost& host) const;
  double Now() const;

  CellPort& port_;
  PartLedger& ledger_;
  CycleConfig config_;

  Phase phase_ = Phase::kIdle;
  bool finishing_ = false;  // Finish(): the unload phases end the run
  uint64_t cycle_id_ = 0;
  Step step_ = Step::kNone;
  double step_started_ = 0.0;
  double cycle_started_ = 0.0;  // robot time, first step of the cycle
  double pick_started_ = -1.0;  // robot time, start of the pick (cycle time from here)
  double compute_s_ = 0.0;
  std::map<Step, double> compute_by_step_;
  void AddCompute(Step step, double s) {
    compute_s_ += s;
    compute_by_step_[step] += s;
  }
  uint32_t attempt_ = 0;
  uint32_t recoveries_ = 0;
  int failed_picks_ = 0;  // consecutive, across cycles
  int shakes_ = 0;
  int retries_ = 0;                // of retry_step_
  Step retry_step_ = Step::kNone;  // the robot step that failed last and is being retried
  std::string recovery_id_;
  std::string step_recovery_id_;  // the retry of a failed robot step in progress
  CycleHost* host_ = nullptr;     // of the Run / Finish in progress (StepFailed reports to it)
  std::vector<GraspOption> options_;
  size_t option_cursor_ = 0;
  int plans_tried_ = 0;
  std::vector<Eigen::Vector3d> avoid_;  // failed grasps of this cycle
  GraspOption chosen_;
  std::optional<Station> station_;  // where the robot is believed to stand
};

}  // namespace cell::supervisor
