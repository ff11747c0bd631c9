// The supervisor's worker thread (each acting state's work, the cycle, the recovery tiers) and
// its safety thread (supervisor.h).
#include <algorithm>
#include <numeric>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "absl/strings/str_join.h"
#include "services/supervisor/core/supervisor.h"

namespace cell::supervisor {

// The cycle's view of the supervisor (cycle.h), called on the worker thread.
class Supervisor::Host : public CycleHost {
 public:
  Host(Supervisor& s, State working) : s_(s), working_(working) {}

  bool PauseRequested() override {
    absl::MutexLock lock(&s_.mu_);
    return s_.shutdown_ || s_.packml_.state() != working_;
  }
  bool StopRequested() override {
    absl::MutexLock lock(&s_.mu_);
    const State st = s_.packml_.state();
    return s_.shutdown_ || st == State::kStopping || st == State::kAborting;
  }
  void OnStep(uint64_t cycle_id, Step step, double previous_step_s) override {
    absl::MutexLock lock(&s_.mu_);
    if (s_.cycle_id_view_ != cycle_id) {
      s_.cycle_id_view_ = cycle_id;
      s_.cycle_started_view_ = s_.robot_time_.load();
      ++s_.counters_.cycles_started;
    }
    s_.step_view_ = step;
    if (step == Step::kShakeBin) ++s_.counters_.bin_shakes;
    s_.ledger_view_ = s_.worker_ledger_;
    s_.events_.Publish(StepChanged{cycle_id, step, previous_step_s}, s_.NowStamp());
  }
  void OnPick(const PickResult& result) override {
    absl::MutexLock lock(&s_.mu_);
    s_.attempt_view_ = result.attempt;
    if (result.result != PickKind::kNoGrasp && result.result != PickKind::kNoPartFound) {
      ++s_.counters_.picks_attempted;
    }
    if (result.result == PickKind::kSucceeded) ++s_.counters_.picks_succeeded;
    s_.ledger_view_ = s_.worker_ledger_;
    s_.events_.Publish(result, s_.NowStamp());
  }
  void OnCycle(const CycleResult& result) override {
    absl::MutexLock lock(&s_.mu_);
    Counters& c = s_.counters_;
    if (result.result == CycleKind::kSucceeded) {
      ++c.cycles_succeeded;
      std::deque<double>& recent = s_.recent_cycle_s_;
      recent.push_back(result.duration_s);
      if (recent.size() > 100) recent.pop_front();
      s_.cycle_s_sum_ += result.duration_s;
      CycleTimes& t = s_.times_;
      t.last_s = result.duration_s;
      t.mean_s = s_.cycle_s_sum_ / static_cast<double>(c.cycles_succeeded);
      std::vector<double> sorted(recent.begin(), recent.end());
      std::sort(sorted.begin(), sorted.end());
      auto quantile = [&sorted](double q) {
        const size_t i = static_cast<size_t>(std::ceil(q * static_cast<double>(sorted.size()))) - 1;
        return sorted[std::min(i, sorted.size() - 1)];
      };
      t.p50_s = quantile(0.5);
      t.p95_s = quantile(0.95);
      t.last_compute_s = result.compute_s;
    } else {
      ++c.cycles_failed;
    }
    ++s_.run_.cycles_done;
    if (result.result == CycleKind::kSucceeded) ++s_.run_.cycles_succeeded;
    s_.cycle_id_view_ = 0;
    s_.step_view_ = Step::kNone;
    s_.attempt_view_ = 0;
    s_.ledger_view_ = s_.worker_ledger_;
    s_.events_.Publish(result, s_.NowStamp());
  }
  void OnPartDelivered(const PartRecord& part) override {
    absl::MutexLock lock(&s_.mu_);
    ++s_.counters_.parts_processed;
    ++s_.counters_.processed_by_part_type[part.part_type];
    s_.ledger_view_ = s_.worker_ledger_;
  }
  std::string OnRecoveryStarted(const std::string& cause, const std::string& action,
                                uint64_t cycle_id) override {
    absl::MutexLock lock(&s_.mu_);
    return s_.StartRecoveryLocked(RecoveryTier::kTask, cause, action, cycle_id);
  }
  void OnRecoveryEnded(const std::string& id, bool succeeded) override {
    absl::MutexLock lock(&s_.mu_);
    s_.EndRecoveryLocked(id, succeeded);
  }
  void Wait(double robot_s) override {
    const absl::StatusOr<double> t0 = s_.port_.RobotTime();
    const absl::Time wall_end = absl::Now() + absl::Seconds(robot_s) + absl::Seconds(1);
    while (!PauseRequested() && absl::Now() < wall_end) {
      absl::SleepFor(absl::Milliseconds(5));
      const absl::StatusOr<double> t = s_.port_.RobotTime();
      if (t0.ok() && t.ok() && *t - *t0 >= robot_s) return;
    }
  }

 private:
  Supervisor& s_;
  const State working_;
};

std::string Supervisor::StartRecoveryLocked(RecoveryTier tier, const std::string& cause,
                                            const std::string& action, uint64_t cycle_id) {
  RecoveryEvent e;
  e.recovery_id = absl::StrFormat("r-%06d", next_recovery_++);
  e.tier = tier;
  e.phase = RecoveryPhase::kStarted;
  e.cause = cause;
  e.action = action;
  e.cycle_id = cycle_id;
  ++counters_.recoveries;
  recoveries_open_[e.recovery_id] = {absl::Now(), e};
  events_.Publish(e, NowStamp());
  return e.recovery_id;
}

void Supervisor::EndRecoveryLocked(const std::string& id, bool succeeded) {
  const auto it = recoveries_open_.find(id);
  if (it == recoveries_open_.end()) return;
  RecoveryEvent e = it->second.second;
  e.phase = succeeded ? RecoveryPhase::kSucceeded : RecoveryPhase::kFailed;
  e.duration_s = absl::ToDoubleSeconds(absl::Now() - it->second.first);
  recoveries_open_.erase(it);
  events_.Publish(e, NowStamp());
}

Supervisor::Supervisor(const SupervisorConfig& config, CellPort* port)
    : config_(config),
      port_(*port),
      events_(config.event_capacity),
      packml_(config.initial_mode),
      ledger_view_(config.cycle.bin_parts),
      worker_ledger_(config.cycle.bin_parts),
      runner_(std::make_unique<CycleRunner>(*port, worker_ledger_, config.cycle)) {
  {
    absl::MutexLock lock(&mu_);
    state_entered_ = NowStamp();
  }
  worker_ = std::thread([this] { WorkerLoop(); });
  safety_thread_ = std::thread([this] { SafetyLoop(); });
}

Supervisor::~Supervisor() {
  {
    absl::MutexLock lock(&mu_);
    shutdown_ = true;
  }
  worker_.join();
  safety_thread_.join();
}

void Supervisor::HoldLocked(StopCode code, AlarmSeverity severity, const std::string& message,
                            const std::string& source) {
  if (!CommandTarget(packml_.state(), packml_.mode(), Command::kHold)) return;
  hold_cause_ = code;
  RaiseLocked(static_cast<uint32_t>(code), severity, message, source);
  (void)ApplyLocked(Command::kHold, "supervisor", Reason(code, message));
}

void Supervisor::HandleRunExit(const RunResult& r, Host& host) {
  if (r.exit == RunExit::kStarved) {
    bool complete = false;
    {
      absl::MutexLock lock(&mu_);
      complete = packml_.state() == State::kExecute && run_.stop_when_bin_empty;
    }
    // The run ends with the bin: the cycle that found it empty ends as interrupted.
    if (complete) runner_->Abandon(host, absl::StrCat("bin empty: ", r.reason));
  }
  absl::MutexLock lock(&mu_);
  if (packml_.state() != State::kExecute) return;  // a command or the safety thread moved it
  switch (r.exit) {
    case RunExit::kCycleDone:
      if (run_.cycles_requested > 0 && run_.cycles_done >= run_.cycles_requested) {
        CompleteLocked(State::kExecute);
      }
      return;
    case RunExit::kPaused:
    case RunExit::kStopped:
      return;
    case RunExit::kServiceUnavailable: {
      const std::string message =
          absl::StrCat(r.service, " unavailable at ", StepName(r.step), ": ", r.reason);
      service_recovery_id_ =
          StartRecoveryLocked(RecoveryTier::kService, absl::StrCat(r.service, "_unavailable"),
                              "hold and wait for health", cycle_id_view_);
      HoldLocked(StopCode::kServiceUnavailable, AlarmSeverity::kWarning, message, r.service);
      return;
    }
    case RunExit::kSafety: {
      // The safety thread aborts when the robot reports a stop; a refusal without one is a
      // robot fault a person looks at.
      if (safety_.emergency_stop || safety_.light_curtain || safety_.door_open ||
          safety_.protective_stop) {
        return;
      }
      HoldLocked(StopCode::kRobotFault, AlarmSeverity::kError,
                 absl::StrCat("the robot refused ", StepName(r.step), ": ", r.reason), "robot");
      return;
    }
    case RunExit::kPickFailures:
      HoldLocked(StopCode::kPickFailures, AlarmSeverity::kError,
                 absl::StrCat(r.reason, "; robot at its safe pose"), StepName(r.step));
      return;
    case RunExit::kStarved:
      if (run_.stop_when_bin_empty) {
        CompleteLocked(State::kExecute);
        return;
      }
      starved_ = true;
      RaiseLocked(static_cast<uint32_t>(StopCode::kStarved), AlarmSeverity::kWarning,
                  absl::StrCat("bin empty: ", r.reason), "bin");
      hold_cause_ = StopCode::kStarved;
      (void)ApplyLocked(Command::kSuspend, "supervisor", Reason(StopCode::kStarved, r.reason));
      return;
    case RunExit::kStepFailed:
      HoldLocked(StopCode::kStepFailed, AlarmSeverity::kError,
                 absl::StrCat(StepName(r.step), " failed: ", r.reason), StepName(r.step));
      return;
  }
}

void Supervisor::WorkerLoop() {
  while (true) {
    State state;
    StopCode hold_cause;
    {
      absl::MutexLock lock(&mu_);
      auto has_work = [this]() ABSL_EXCLUSIVE_LOCKS_REQUIRED(mu_) {
        const State st = packml_.state();
        return shutdown_ || IsActingState(st) ||
               (st == State::kHeld && hold_cause_ == StopCode::kServiceUnavailable);
      };
      mu_.AwaitWithTimeout(absl::Condition(&has_work), absl::Milliseconds(200));
      if (shutdown_) return;
      state = packml_.state();
      hold_cause = hold_cause_;
    }
    Host host(*this, state);
    switch (state) {
      case State::kResetting: {
        runner_->AcknowledgeFailures();
        runner_->ForgetStation();
        const absl::StatusOr<StepReport> safe =
            port_.MoveToSafePose([&host] { return host.PauseRequested(); });
        absl::MutexLock lock(&mu_);
        if (packml_.state() != State::kResetting) break;
        if (!safe.ok() || !safe->ok) {
          const std::string why = safe.ok() ? safe->reason : std::string(safe.status().message());
          RaiseLocked(static_cast<uint32_t>(StopCode::kRobotFault), AlarmSeverity::kError,
                      absl::StrCat("reset: the arm did not reach its safe pose: ", why), "robot");
          (void)ApplyLocked(Command::kStop, "supervisor", Reason(StopCode::kRobotFault, why));
          break;
        }
        for (StopCode c : {StopCode::kPickFailures, StopCode::kStepFailed, StopCode::kRobotFault,
                           StopCode::kServiceUnavailable}) {
          ClearAlarmsLocked(static_cast<uint32_t>(c));
        }
        hold_cause_ = StopCode::kUnspecified;
        CompleteLocked(State::kResetting);
        break;
      }
      case State::kStarting: {
        std::vector<std::string> down;
        const bool healthy = port_.Healthy(&down);
        absl::MutexLock lock(&mu_);
        if (packml_.state() != State::kStarting) break;
        if (!healthy) {
          const std::string why = absl::StrCat("not serving: ", absl::StrJoin(down, ", "));
          RaiseLocked(static_cast<uint32_t>(StopCode::kServiceUnavailable), AlarmSeverity::kError,
                      absl::StrCat("start refused: ", why), absl::StrJoin(down, ","));
          (void)ApplyLocked(Command::kStop, "supervisor",
                            Reason(StopCode::kServiceUnavailable, why));
          break;
        }
        CompleteLocked(State::kStarting);
        break;
      }
      case State::kExecute: {
        bool run_done = false;
        {
          absl::MutexLock lock(&mu_);
          run_done = run_.cycles_requested > 0 && run_.cycles_done >= run_.cycles_requested;
          if (run_done) CompleteLocked(State::kExecute);
        }
        if (!run_done) HandleRunExit(runner_->Run(host), host);
        break;
      }
      case State::kCompleting: {
        const RunResult r = runner_->Finish(host);
        if (r.exit == RunExit::kCycleDone) {
          absl::MutexLock lock(&mu_);
          CompleteLocked(State::kCompleting);
        } else if (r.exit == RunExit::kServiceUnavailable || r.exit == RunExit::kSafety) {
          absl::SleepFor(config_.health_poll);  // retried; a stop or abort ends it
        } else if (r.exit == RunExit::kStepFailed) {
          absl::MutexLock lock(&mu_);
          RaiseLocked(static_cast<uint32_t>(StopCode::kStepFailed), AlarmSeverity::kError,
                      absl::StrCat("completing: ", StepName(r.step), " failed: ", r.reason),
                      StepName(r.step));
          (void)ApplyLocked(Command::kStop, "supervisor", Reason(StopCode::kStepFailed, r.reason));
        }
        break;
      }
      case State::kHolding:
      case State::kSuspending:
      case State::kClearing: {
        absl::MutexLock lock(&mu_);
        CompleteLocked(state);
        break;
      }
      case State::kHeld: {
        if (hold_cause != StopCode::kServiceUnavailable) break;
        std::vector<std::string> down;
        if (!port_.Healthy(&down)) {
          absl::SleepFor(config_.health_poll);
          break;
        }
        absl::MutexLock lock(&mu_);
        if (packml_.state() != State::kHeld || hold_cause_ != StopCode::kServiceUnavailable) break;
        ClearAlarmsLocked(static_cast<uint32_t>(StopCode::kServiceUnavailable));
        (void)ApplyLocked(Command::kUnhold, "supervisor", StopReason{});
        EndRecoveryLocked(service_recovery_id_, true);
        service_recovery_id_.clear();
        hold_cause_ = StopCode::kUnspecified;
        break;
      }
      case State::kUnholding:
      case State::kUnsuspending: {
        absl::MutexLock lock(&mu_);
        if (hold_cause_ == StopCode::kPickFailures || hold_cause_ == StopCode::kStepFailed ||
            hold_cause_ == StopCode::kRobotFault) {
          runner_->AcknowledgeFailures();  // a person looked and let it go on
          ClearAlarmsLocked(static_cast<uint32_t>(hold_cause_));
        }
        if (state == State::kUnsuspending && starved_) {
          worker_ledger_.NewBin(config_.cycle.bin_parts);  // the operator brought a full bin
          ledger_view_ = worker_ledger_;
          starved_ = false;
          ClearAlarmsLocked(static_cast<uint32_t>(StopCode::kStarved));
        }
        if (!service_recovery_id_.empty()) {
          EndRecoveryLocked(service_recovery_id_, true);
          service_recovery_id_.clear();
        }
        hold_cause_ = StopCode::kUnspecified;
        CompleteLocked(state);
        break;
      }
      case State::kStopping:
      case State::kAborting: {
        (void)port_.StopMotion();
        std::string why;
        {
          absl::MutexLock lock(&mu_);
          why = stop_reason_.message;
        }
        runner_->Abandon(host, why);
        absl::MutexLock lock(&mu_);
        ledger_view_ = worker_ledger_;
        if (!service_recovery_id_.empty()) {
          EndRecoveryLocked(service_recovery_id_, false);
          service_recovery_id_.clear();
        }
        hold_cause_ = StopCode::kUnspecified;
        CompleteLocked(state);
        break;
      }
      default:
        break;
    }
  }
}

void Supervisor::SafetyLoop() {
  absl::Time next_health = absl::InfinitePast();
  while (true) {
    {
      absl::MutexLock lock(&mu_);
      if (shutdown_) return;
    }
    const absl::StatusOr<SafetyReport> r = port_.Safety();
    std::vector<std::string> down;
    const bool poll_health = absl::Now() >= next_health;
    if (poll_health) {
      port_.Healthy(&down);
      next_health = absl::Now() + config_.health_poll;
    }
    {
      absl::MutexLock lock(&mu_);
      if (poll_health) services_down_ = down;
      if (r.ok()) {
        robot_time_.store(r->robot_time_s, std::memory_order_relaxed);
        safety_ = *r;
        StopCode code = StopCode::kUnspecified;
        if (r->emergency_stop) {
          code = StopCode::kEmergencyStop;
        } else if (r->light_curtain) {
          code = StopCode::kLightCurtain;
        } else if (r->door_open) {
          code = StopCode::kDoorInterlock;
        } else if (r->protective_stop) {
          code = StopCode::kRobotFault;
        }
        if (code != StopCode::kUnspecified) {
          const std::string message =
              r->message.empty() ? "the robot reports a safety stop" : r->message;
          RaiseLocked(static_cast<uint32_t>(code), AlarmSeverity::kCritical, message, "robot");
          if (CommandTarget(packml_.state(), packml_.mode(), Command::kAbort)) {
            (void)ApplyLocked(Command::kAbort, "robot", Reason(code, message));
          }
        } else {
          for (StopCode c :
               {StopCode::kEmergencyStop, StopCode::kLightCurtain, StopCode::kDoorInterlock}) {
            ClearAlarmsLocked(static_cast<uint32_t>(c));
          }
          if (!safety_.reset_required) {
            if (const std::optional<Alarm> a =
                    alarms_.Active(static_cast<uint32_t>(StopCode::kRobotFault));
                a && a->source == "robot" && packml_.state() == State::kAborted) {
              ClearAlarmsLocked(static_cast<uint32_t>(StopCode::kRobotFault));
            }
          }
        }
      }
      mu_.AwaitWithTimeout(absl::Condition(&shutdown_), config_.safety_poll);
      if (shutdown_) return;
    }
  }
}

}  // namespace cell::supervisor
