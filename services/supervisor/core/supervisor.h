#pragma once
// The cell supervisor's core: the PackML unit (packml.h) driving the machine-tending cycle
// (cycle.h) over a CellPort, with the layered recovery of architecture.md §7, part accounting,
// alarms and the event log. The gRPC adapter only converts.
//
// Who moves the state: commands (SendCommand, from a person, MES or the supervisor itself) take
// the command transitions; a worker thread does each acting state's work and completes it
// (Resetting: arm to its safe pose; Starting: services healthy; Execute: cycles until the run
// is done; Completing: the last finished part to the conveyor; Holding/Suspending: the step in
// progress ends; Stopping/Aborting: motion stopped, the open cycle abandoned). A safety thread
// polls the robot's safety state: e-stop, light curtain, door, protective stop → ABORT, which
// only CLEAR (the robot's safety reset, a named person) and RESET leave. The cell's own
// conditions use the same commands: a service unavailable → HOLD, then UNHOLD by itself when
// its health returns (tier 2); three failed picks or a step that failed beyond its retries →
// HOLD and an alarm until a person UNHOLDs (tier 3); the bin empty → SUSPEND (starved) or, with
// stop_when_bin_empty, the run completes.
//
// Thread safety: thread-safe. The port is called from the worker thread, and Safety()/
// Healthy() also from the safety thread.

#include <atomic>
#include <deque>
#include <map>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include "absl/base/thread_annotations.h"
#include "absl/status/statusor.h"
#include "absl/synchronization/mutex.h"
#include "absl/time/time.h"
#include "services/supervisor/core/alarms.h"
#include "services/supervisor/core/cell_port.h"
#include "services/supervisor/core/cycle.h"
#include "services/supervisor/core/event_log.h"
#include "services/supervisor/core/packml.h"
#include "services/supervisor/core/part_ledger.h"
#include "services/supervisor/core/supervisor_types.h"

namespace cell::supervisor {

struct SupervisorConfig {
  std::string cell_id = "cell-01";
  CycleConfig cycle;  ///< cycle.bin_parts: what a full bin is believed to hold
  Mode initial_mode = Mode::kProduce;
  size_t event_capacity = 4096;
  absl::Duration safety_poll = absl::Milliseconds(50);
  absl::Duration health_poll = absl::Milliseconds(250);
};

struct Counters {
  uint64_t cycles_started = 0, cycles_succeeded = 0, cycles_failed = 0;
  uint64_t parts_processed = 0, parts_defective = 0;
  std::map<std::string, uint64_t> processed_by_part_type, defective_by_part_type;
  uint64_t picks_attempted = 0, picks_succeeded = 0, bin_shakes = 0, recoveries = 0;
};

struct CycleTimes {
  double last_s = 0, mean_s = 0, p50_s = 0, p95_s = 0, last_compute_s = 0;
};

struct RunProgress {
  std::string run_id;
  uint32_t cycles_requested = 0, cycles_done = 0, cycles_succeeded = 0;
  bool stop_when_bin_empty = false;
};

struct StatusSnapshot {
  std::string cell_id;
  State state = State::kUndefined;
  Mode mode = Mode::kInvalid;
  Stamp state_entered;
  std::vector<Command> available_commands;
  StopReason stop_reason;
  bool equipment_blocked = false, equipment_starved = false;
  uint64_t cycle_id = 0;  ///< 0: no cycle open
  Step step = Step::kNone;
  uint32_t pick_attempt = 0;
  std::string part_type;
  double cycle_elapsed_s = 0.0;
  Counters counters;
  CycleTimes cycle_times;
  std::vector<PartRecord> parts;
  std::map<Location, int> part_counts;  ///< bin estimate included
  int parts_lost = 0;
  std::vector<Alarm> alarms;  ///< newest first
  RunProgress run;
  std::vector<std::string> services_down;
  SafetyReport robot_safety;
  Stamp stamp;
};

class Supervisor {
 public:
  /// `port` must outlive the supervisor. The worker and safety threads start here.
  Supervisor(const SupervisorConfig& config, CellPort* port);
  ~Supervisor();  ///< stops the threads (the robot keeps whatever it is doing safe)
  Supervisor(const Supervisor&) = delete;
  Supervisor& operator=(const Supervisor&) = delete;

  /// A PackML command from `user`. INVALID_ARGUMENT for kUndefined or an empty user on CLEAR
  /// and RESET; FAILED_PRECONDITION when not allowed now (the message names the state and the
  /// allowed commands) or when the robot refuses CLEAR's safety reset. START runs cycles until
  /// stopped (RunCycles sets a count). Returns {previous, new} state.
  absl::StatusOr<std::pair<State, State>> SendCommand(Command command, const std::string& user,
                                                      const std::string& reason);
  /// INVALID_ARGUMENT for kInvalid; FAILED_PRECONDITION unless Stopped, Idle or Aborted.
  absl::StatusOr<std::pair<Mode, Mode>> SetMode(Mode mode, const std::string& user);
  /// From IDLE in PRODUCE: START with `cycles` (0: until stopped or the bin is empty).
  /// FAILED_PRECONDITION otherwise. Returns the run id and the state after START.
  absl::StatusOr<std::pair<std::string, State>> RunCycles(uint32_t cycles, bool stop_when_bin_empty,
                                                          const std::string& user);
  absl::StatusOr<Alarm> AcknowledgeAlarm(const std::string& alarm_id, const std::string& user,
                                         const std::string& comment);

  StatusSnapshot Status() const;
  const EventLog& events() const { return events_; }
  /// The part accounting (belief only), for status and for evaluation tools.
  std::vector<PartRecord> Parts() const;

 private:
  class Host;
  friend class Host;

  // Applies a command (the lock held); publishes the state change. `stop` for the transitions
  // into Stopping, Holding, Suspending, Aborting.
  absl::StatusOr<State> ApplyLocked(Command command, const std::string& user,
                                    const StopReason& stop) ABSL_EXCLUSIVE_LOCKS_REQUIRED(mu_);
  void CompleteLocked(State expected) ABSL_EXCLUSIVE_LOCKS_REQUIRED(mu_);
  void PublishStateLocked(State previous, Command command, const std::string& user,
                          const StopReason& stop) ABSL_EXCLUSIVE_LOCKS_REQUIRED(mu_);
  Alarm RaiseLocked(uint32_t code, AlarmSeverity severity, const std::string& message,
                    const std::string& source) ABSL_EXCLUSIVE_LOCKS_REQUIRED(mu_);
  void ClearAlarmsLocked(uint32_t code) ABSL_EXCLUSIVE_LOCKS_REQUIRED(mu_);
  Stamp NowStamp() const;
  StopReason Reason(StopCode code, const std::string& message) const;

  // Recoveries: STARTED (returns the id) and SUCCEEDED/FAILED events with the duration.
  std::string StartRecoveryLocked(RecoveryTier tier, const std::string& cause,
                                  const std::string& action, uint64_t cycle_id)
      ABSL_EXCLUSIVE_LOCKS_REQUIRED(mu_);
  void EndRecoveryLocked(const std::string& id, bool succeeded) ABSL_EXCLUSIVE_LOCKS_REQUIRED(mu_);
  // The cell's own HOLD with its cause, stop reason and alarm (nothing when HOLD is not allowed).
  void HoldLocked(StopCode code, AlarmSeverity severity, const std::string& message,
                  const std::string& source) ABSL_EXCLUSIVE_LOCKS_REQUIRED(mu_);

  void WorkerLoop();
  void SafetyLoop();
  // What the cycle's exit means for the PackML state (the tiers of architecture.md §7).
  void HandleRunExit(const RunResult& r, Host& host);

  const SupervisorConfig config_;
  CellPort& port_;
  EventLog events_;

  mutable absl::Mutex mu_;
  PackmlMachine packml_ ABSL_GUARDED_BY(mu_);
  Stamp state_entered_ ABSL_GUARDED_BY(mu_);
  StopReason stop_reason_ ABSL_GUARDED_BY(mu_);
  AlarmTable alarms_ ABSL_GUARDED_BY(mu_);
  PartLedger ledger_view_ ABSL_GUARDED_BY(mu_);  // copy of worker_ledger_ after every step
  uint64_t cycle_id_view_ ABSL_GUARDED_BY(mu_) = 0;
  Step step_view_ ABSL_GUARDED_BY(mu_) = Step::kNone;
  uint32_t attempt_view_ ABSL_GUARDED_BY(mu_) = 0;
  double cycle_started_view_ ABSL_GUARDED_BY(mu_) = 0.0;
  Counters counters_ ABSL_GUARDED_BY(mu_);
  std::deque<double> recent_cycle_s_ ABSL_GUARDED_BY(mu_);
  double cycle_s_sum_ ABSL_GUARDED_BY(mu_) = 0.0;
  CycleTimes times_ ABSL_GUARDED_BY(mu_);
  RunProgress run_ ABSL_GUARDED_BY(mu_);
  uint32_t next_run_ ABSL_GUARDED_BY(mu_) = 1;
  bool starved_ ABSL_GUARDED_BY(mu_) = false;
  /// Why the cell is held: kServiceUnavailable holds end by themselves when health returns.
  StopCode hold_cause_ ABSL_GUARDED_BY(mu_) = StopCode::kUnspecified;
  std::string service_recovery_id_ ABSL_GUARDED_BY(mu_);
  std::vector<std::string> services_down_ ABSL_GUARDED_BY(mu_);
  SafetyReport safety_ ABSL_GUARDED_BY(mu_);
  uint64_t next_recovery_ ABSL_GUARDED_BY(mu_) = 1;
  std::map<std::string, std::pair<absl::Time, RecoveryEvent>> recoveries_open_ ABSL_GUARDED_BY(mu_);
  bool shutdown_ ABSL_GUARDED_BY(mu_) = false;
  std::atomic<double> robot_time_{0.0};  // from the safety thread's readings and the worker
  uint64_t state_version_ ABSL_GUARDED_BY(mu_) = 0;  // bumps on every state change

  // The runner and its ledger belong to the worker thread (called with mu_ released); the
  // host's callbacks copy what the status shows into the *_view_ fields above.
  PartLedger worker_ledger_;
  std::unique_ptr<CycleRunner> runner_;
  std::thread worker_;
  std::thread safety_thread_;
};

}  // namespace cell::supervisor
