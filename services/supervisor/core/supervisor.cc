// The supervisor's commands and status (supervisor.h); the worker and safety threads are in
// supervisor_worker.cc.
#include "services/supervisor/core/supervisor.h"

#include <algorithm>
#include <atomic>
#include <cmath>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"

namespace cell::supervisor {
namespace {

bool IntoStopState(State s) {
  return s == State::kStopping || s == State::kHolding || s == State::kSuspending ||
         s == State::kAborting;
}

}  // namespace

Stamp Supervisor::NowStamp() const {
  Stamp s;
  s.wall = absl::Now();
  s.robot_time_s = robot_time_.load(std::memory_order_relaxed);
  return s;
}

StopReason Supervisor::Reason(StopCode code, const std::string& message) const {
  StopReason r;
  r.code = code;
  r.message = message;
  r.stamp = NowStamp();
  return r;
}

void Supervisor::PublishStateLocked(State previous, Command command, const std::string& user,
                                    const StopReason& stop) {
  StateChanged e;
  e.previous = previous;
  e.state = packml_.state();
  e.command = command;
  e.user = user;
  if (IntoStopState(e.state)) {
    e.stop_reason = stop;
    stop_reason_ = stop;
  }
  state_entered_ = NowStamp();
  ++state_version_;
  events_.Publish(e, state_entered_);
}

absl::StatusOr<State> Supervisor::ApplyLocked(Command command, const std::string& user,
                                              const StopReason& stop) {
  const State previous = packml_.state();
  const absl::StatusOr<State> to = packml_.Apply(command);
  if (!to.ok()) return to.status();
  PublishStateLocked(previous, command, user, stop);
  return *to;
}

void Supervisor::CompleteLocked(State expected) {
  const State previous = packml_.state();
  if (!packml_.Complete(expected).ok()) return;  // overtaken by a command
  PublishStateLocked(previous, Command::kUndefined, "", StopReason{});
}

Alarm Supervisor::RaiseLocked(uint32_t code, AlarmSeverity severity, const std::string& message,
                              const std::string& source) {
  bool raised = false;
  const Alarm a = alarms_.Raise(code, severity, message, source, NowStamp(), &raised);
  if (raised) events_.Publish(AlarmEvent{AlarmTransition::kRaised, a}, a.raised);
  return a;
}

void Supervisor::ClearAlarmsLocked(uint32_t code) {
  for (const Alarm& a : alarms_.Clear(code, "", absl::Now())) {
    events_.Publish(AlarmEvent{AlarmTransition::kCleared, a}, NowStamp());
  }
}

absl::StatusOr<std::pair<State, State>> Supervisor::SendCommand(Command command,
                                                                const std::string& user,
                                                                const std::string& reason) {
  if (command == Command::kUndefined || static_cast<int>(command) < 0 ||
      static_cast<int>(command) > 9) {
    return absl::InvalidArgumentError(
        absl::StrCat("command: ", static_cast<int>(command), " is not a PackML command"));
  }
  if ((command == Command::kClear || command == Command::kReset) && user.empty()) {
    return absl::InvalidArgumentError(absl::StrCat(
        "user: empty; ", CommandName(command), " after a stop must name the person who sends it"));
  }
  if (command == Command::kClear) {
    {
      absl::MutexLock lock(&mu_);
      if (!CommandTarget(packml_.state(), packml_.mode(), command)) {
        return packml_.Apply(command).status();  // the refusal with the allowed commands
      }
    }
    // The robot's safety reset first: it refuses while the cause is still present.
    if (const absl::Status st = port_.ResetSafety(user); !st.ok()) {
      if (st.code() == absl::StatusCode::kUnavailable) return st;
      return absl::FailedPreconditionError(
          absl::StrCat("CLEAR refused: the robot did not reset its safety stop: ", st.message()));
    }
  }
  absl::MutexLock lock(&mu_);
  const State previous = packml_.state();
  if (command == Command::kStart && CommandTarget(previous, packml_.mode(), command)) {
    run_ = RunProgress{};
    run_.run_id = absl::StrFormat("run-%04d", next_run_++);
  }
  const StopReason stop =
      Reason(StopCode::kOperatorCommand,
             reason.empty() ? absl::StrCat(CommandName(command), " by ", user)
                            : absl::StrCat(reason, " (", CommandName(command), " by ", user, ")"));
  const absl::StatusOr<State> to = ApplyLocked(command, user, stop);
  if (!to.ok()) return to.status();
  if (command == Command::kHold || command == Command::kSuspend) {
    hold_cause_ = StopCode::kOperatorCommand;
  }
  return std::make_pair(previous, *to);
}

absl::StatusOr<std::pair<Mode, Mode>> Supervisor::SetMode(Mode mode, const std::string& user) {
  absl::MutexLock lock(&mu_);
  const Mode previous = packml_.mode();
  if (const absl::Status st = packml_.SetMode(mode); !st.ok()) return st;
  if (mode != previous) events_.Publish(ModeChanged{previous, mode, user}, NowStamp());
  return std::make_pair(previous, mode);
}

absl::StatusOr<std::pair<std::string, State>> Supervisor::RunCycles(uint32_t cycles,
                                                                    bool stop_when_bin_empty,
                                                                    const std::string& user) {
  absl::MutexLock lock(&mu_);
  if (packml_.mode() != Mode::kProduce) {
    return absl::FailedPreconditionError(
        absl::StrCat("RunCycles needs mode PRODUCE; the mode is ", ModeName(packml_.mode())));
  }
  if (packml_.state() != State::kIdle) {
    return absl::FailedPreconditionError(
        absl::StrCat("RunCycles needs state IDLE; the state is ", StateName(packml_.state()),
                     packml_.state() == State::kExecute ? " (a run is active)" : ""));
  }
  RunProgress run;
  run.run_id = absl::StrFormat("run-%04d", next_run_++);
  run.cycles_requested = cycles;
  run.stop_when_bin_empty = stop_when_bin_empty;
  const absl::StatusOr<State> to =
      ApplyLocked(Command::kStart, user.empty() ? "supervisor" : user, StopReason{});
  if (!to.ok()) return to.status();
  run_ = run;
  return std::make_pair(run.run_id, *to);
}

absl::StatusOr<Alarm> Supervisor::AcknowledgeAlarm(const std::string& alarm_id,
                                                   const std::string& user,
                                                   const std::string& comment) {
  absl::MutexLock lock(&mu_);
  bool changed = false;
  absl::StatusOr<Alarm> a = alarms_.Acknowledge(alarm_id, user, comment, absl::Now(), &changed);
  if (a.ok() && changed)
    events_.Publish(AlarmEvent{AlarmTransition::kAcknowledged, *a}, NowStamp());
  return a;
}

std::vector<PartRecord> Supervisor::Parts() const {
  absl::MutexLock lock(&mu_);
  return ledger_view_.parts();
}

StatusSnapshot Supervisor::Status() const {
  const Stamp now = NowStamp();
  absl::MutexLock lock(&mu_);
  StatusSnapshot s;
  s.cell_id = config_.cell_id;
  s.state = packml_.state();
  s.mode = packml_.mode();
  s.state_entered = state_entered_;
  s.available_commands = packml_.AvailableCommands();
  s.stop_reason = stop_reason_;
  s.equipment_starved = starved_;
  s.cycle_id = cycle_id_view_;
  s.step = step_view_;
  s.pick_attempt = attempt_view_;
  s.part_type = config_.cycle.part_type;
  if (s.cycle_id != 0) s.cycle_elapsed_s = std::max(0.0, now.robot_time_s - cycle_started_view_);
  s.counters = counters_;
  s.cycle_times = times_;
  s.parts = ledger_view_.parts();
  for (Location l : {Location::kBin, Location::kGripper, Location::kFixture, Location::kConveyor,
                     Location::kDelivered, Location::kFloor, Location::kUnknown}) {
    s.part_counts[l] = ledger_view_.Count(l);
  }
  s.parts_lost = ledger_view_.lost();
  s.alarms = alarms_.Listed();
  s.run = run_;
  s.services_down = services_down_;
  s.robot_safety = safety_;
  s.stamp = now;
  return s;
}

}  // namespace cell::supervisor
