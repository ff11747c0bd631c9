#pragma once
// A scripted CellPort for the supervisor's tests: a small model of the cell (parts in the bin,
// the gripper, the fixture, the machine's door, clamp and machining timer, the conveyor, a
// robot clock) whose steps succeed unless a test scripts an outcome, takes a service down or
// presses the e-stop. Every call is logged. Thread-safe (one mutex).

#include <atomic>
#include <deque>
#include <set>
#include <string>
#include <vector>

#include "absl/synchronization/mutex.h"
#include "services/supervisor/core/cell_port.h"

namespace cell::supervisor::testing {

class ScriptedPort : public CellPort {
 public:
  // ---- Scripting (lock-free setup before the supervisor runs, or through Set*) -------------
  /// Outcomes of the next ExecutePick calls (then kHeld).
  void ScriptPicks(std::vector<HoldOutcome> outcomes);
  /// Number of grasp options of the next PlanGrasps calls (then 3).
  void ScriptGraspCounts(std::vector<int> counts);
  /// The next `n` Load calls fail ("insertion blocked") with the part kept in the gripper.
  void ScriptLoadFailures(int n);
  /// The next `n` PlanPick calls find no motion ("no path").
  void ScriptPlanFailures(int n);
  /// A service goes down (its steps answer UNAVAILABLE) or comes back.
  void SetDown(const std::string& service, bool down);
  void SetEmergencyStop(bool pressed);
  /// Parts really in the bin.
  void SetBinParts(int n);
  /// `service` goes down right after the next `call` (e.g. "ExecutePick").
  void TakeDownAfter(const std::string& call, const std::string& service);
  /// The next `call` blocks until OpenGate(); WaitAtGate() returns once a call is blocked there.
  void CloseGate(const std::string& call);
  void WaitAtGate();
  void OpenGate();

  // ---- Observation ---------------------------------------------------------------------
  std::vector<std::string> Calls() const;
  int Count(const std::string& call) const;
  std::vector<int> PlannedOptions() const;  ///< option indices given to PlanPick
  int bin_parts() const;
  int conveyor_parts() const;
  bool holding() const;
  bool fixture_part() const;
  int cycles_started() const;

  // ---- CellPort ------------------------------------------------------------------------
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

  static constexpr double kMachiningS = 1.0;

 private:
  // Logs the call, advances the clock by `robot_s`; UNAVAILABLE when `service` is down,
  // FAILED_PRECONDITION during a safety stop when the robot must move.
  absl::Status Begin(const std::string& call, const std::string& service, double robot_s,
                     bool moves) ABSL_EXCLUSIVE_LOCKS_REQUIRED(mu_);

  mutable absl::Mutex mu_;
  std::vector<std::string> calls_ ABSL_GUARDED_BY(mu_);
  std::deque<HoldOutcome> picks_ ABSL_GUARDED_BY(mu_);
  std::deque<int> grasp_counts_ ABSL_GUARDED_BY(mu_);
  int load_failures_ ABSL_GUARDED_BY(mu_) = 0;
  int plan_failures_ ABSL_GUARDED_BY(mu_) = 0;
  std::set<std::string> down_ ABSL_GUARDED_BY(mu_);
  std::vector<int> planned_ ABSL_GUARDED_BY(mu_);
  std::string down_after_call_ ABSL_GUARDED_BY(mu_), down_after_service_ ABSL_GUARDED_BY(mu_);
  std::string gate_ ABSL_GUARDED_BY(mu_);
  bool at_gate_ ABSL_GUARDED_BY(mu_) = false;
  bool estop_ ABSL_GUARDED_BY(mu_) = false;
  bool reset_required_ ABSL_GUARDED_BY(mu_) = false;
  int bin_ ABSL_GUARDED_BY(mu_) = 20;
  int conveyor_ ABSL_GUARDED_BY(mu_) = 0;
  bool holding_ ABSL_GUARDED_BY(mu_) = false;
  bool fixture_ ABSL_GUARDED_BY(mu_) = false;
  bool door_open_ ABSL_GUARDED_BY(mu_) = false;
  bool clamp_ ABSL_GUARDED_BY(mu_) = false;
  double machining_end_ ABSL_GUARDED_BY(mu_) = -1.0;  // < 0: not machining
  bool machined_ ABSL_GUARDED_BY(mu_) = false;
  int cycles_started_ ABSL_GUARDED_BY(mu_) = 0;
  double time_ ABSL_GUARDED_BY(mu_) = 0.0;
};

}  // namespace cell::supervisor::testing
