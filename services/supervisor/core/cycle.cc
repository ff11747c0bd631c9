#include "services/supervisor/core/cycle.h"

#include <algorithm>
#include <cctype>

#include "absl/strings/ascii.h"
#include "absl/strings/str_cat.h"

namespace cell::supervisor {

const char* RunExitName(RunExit e) {
  switch (e) {
    case RunExit::kCycleDone:
      return "cycle done";
    case RunExit::kPaused:
      return "paused";
    case RunExit::kServiceUnavailable:
      return "service unavailable";
    case RunExit::kSafety:
      return "safety stop";
    case RunExit::kPickFailures:
      return "pick failures";
    case RunExit::kStarved:
      return "starved";
    case RunExit::kStepFailed:
      return "step failed";
    case RunExit::kStopped:
      return "stopped";
  }
  return "?";
}

CycleRunner::CycleRunner(CellPort& port, PartLedger& ledger, const CycleConfig& config)
    : port_(port), ledger_(ledger), config_(config) {}

double CycleRunner::Now() const {
  const absl::StatusOr<double> t = port_.RobotTime();
  return t.ok() ? *t : step_started_;
}

StopFn CycleRunner::Stop(CycleHost& host) const {
  return [&host] { return host.StopRequested(); };
}

double CycleRunner::cycle_elapsed_s(double robot_now) const {
  return in_cycle() ? std::max(0.0, robot_now - cycle_started_) : 0.0;
}

void CycleRunner::Enter(CycleHost& host, Step step) {
  const double now = Now();
  const double previous = step_ == Step::kNone ? 0.0 : std::max(0.0, now - step_started_);
  step_ = step;
  step_started_ = now;
  host.OnStep(cycle_id_, step, previous);
}

std::optional<RunResult> CycleRunner::FromStatus(const absl::Status& status, Step step) {
  if (status.ok()) return std::nullopt;
  RunResult r;
  r.step = step;
  r.reason = std::string(status.message());
  switch (status.code()) {
    case absl::StatusCode::kUnavailable:
    case absl::StatusCode::kDeadlineExceeded: {
      r.exit = RunExit::kServiceUnavailable;
      // The port names the service first: "perception unavailable: ...".
      const std::string& m = r.reason;
      size_t end = 0;
      while (end < m.size() && (std::isalnum(static_cast<unsigned char>(m[end])) || m[end] == '-'))
        ++end;
      r.service = end > 0 ? m.substr(0, end) : "unknown";
      break;
    }
    case absl::StatusCode::kFailedPrecondition:
      r.exit = RunExit::kSafety;
      break;
    case absl::StatusCode::kCancelled:
      r.exit = RunExit::kStopped;
      break;
    default:
      r.exit = RunExit::kStepFailed;
      break;
  }
  return r;
}

RunResult CycleRunner::Run(CycleHost& host) {
  if (phase_ == Phase::kIdle) {
    ++cycle_id_;
    phase_ = Phase::kBegin;
    step_ = Step::kNone;
    cycle_started_ = Now();
    step_started_ = cycle_started_;
    pick_started_ = -1.0;
    compute_s_ = 0.0;
    compute_by_step_.clear();
    attempt_ = 0;
    recoveries_ = 0;
    shakes_ = 0;
    retries_ = 0;
    retry_step_ = Step::kNone;
    avoid_.clear();
    options_.clear();
  }
  finishing_ = false;
  while (true) {
    if (host.PauseRequested()) {
      RunResult r;
      r.exit = host.StopRequested() ? RunExit::kStopped : RunExit::kPaused;
      r.step = step_;
      return r;
    }
    host_ = &host;
    if (std::optional<RunResult> r = Advance(host)) {
      if (r->exit != RunExit::kPaused) EndStepRecovery(false);
      return *r;
    }
    if (phase_ == Phase::kDone) {
      phase_ = Phase::kIdle;
      return RunResult{};
    }
  }
}

RunResult CycleRunner::Finish(CycleHost& host) {
  const std::optional<PartRecord> fixture = ledger_.At(Location::kFixture);
  const std::optional<PartRecord> held = ledger_.At(Location::kGripper);
  if (!fixture && !(held && held->stage == Stage::kMachined)) return RunResult{};
  if (phase_ == Phase::kIdle)
    phase_ = fixture ? Phase::kUnloadWaitMachine : Phase::kPlaceOnConveyor;
  finishing_ = true;
  while (true) {
    if (host.PauseRequested()) {
      RunResult r;
      r.exit = host.StopRequested() ? RunExit::kStopped : RunExit::kPaused;
      r.step = step_;
      return r;
    }
    host_ = &host;
    if (std::optional<RunResult> r = Advance(host)) {
      if (r->exit != RunExit::kPaused) EndStepRecovery(false);
      return *r;
    }
    if (phase_ == Phase::kIdle) return RunResult{};
  }
}

void CycleRunner::Abandon(CycleHost& host, const std::string& reason) {
  if (phase_ == Phase::kIdle) return;
  if (!finishing_) {
    EndCycle(host, CycleKind::kInterrupted, reason);
  }
  phase_ = Phase::kIdle;
  finishing_ = false;
}

void CycleRunner::EndCycle(CycleHost& host, CycleKind kind, const std::string& reason) {
  const double now = Now();
  CycleResult c;
  c.cycle_id = cycle_id_;
  c.result = kind;
  c.part_type = config_.part_type;
  c.failed_step = kind == CycleKind::kSucceeded ? Step::kNone : step_;
  c.reason = reason;
  c.duration_s = std::max(0.0, now - (pick_started_ >= 0 ? pick_started_ : cycle_started_));
  c.compute_s = compute_s_;
  c.compute_by_step = compute_by_step_;
  c.pick_attempts = attempt_;
  c.recoveries = recoveries_;
  c.started.robot_time_s = cycle_started_;
  host.OnCycle(c);
  phase_ = Phase::kDone;
}

std::optional<RunResult> CycleRunner::Advance(CycleHost& host) {
  switch (phase_) {
    case Phase::kBegin: {
      const std::optional<PartRecord> held = ledger_.At(Location::kGripper);
      const std::optional<PartRecord> fixture = ledger_.At(Location::kFixture);
      if (held && held->stage == Stage::kBlank) {
        pick_started_ = Now();  // the pick was done before an interruption
        phase_ = Phase::kWalkToCnc;
      } else if (held) {
        phase_ = Phase::kPlaceOnConveyor;
      } else if (fixture) {
        phase_ = Phase::kUnloadWaitMachine;
      } else {
        phase_ = Phase::kWalkToBin;
      }
      return std::nullopt;
    }
    case Phase::kWalkToBin:
    case Phase::kLook:
    case Phase::kPlanGrasp:
    case Phase::kPlanPick:
    case Phase::kPick:
    case Phase::kShake:
      return AdvancePick(host);
    default:
      return AdvanceMachine(host);
  }
}

}  // namespace cell::supervisor
