// The pick part of the cycle (cycle.h): look, plan grasps, plan and execute the pick, with the
// task-level recovery.
#include <algorithm>

#include "absl/strings/ascii.h"
#include "absl/strings/str_cat.h"
#include "services/supervisor/core/cycle.h"

namespace cell::supervisor {
namespace {

std::string Cause(PickKind kind) { return absl::AsciiStrToLower(PickKindName(kind)); }

}  // namespace

std::optional<RunResult> CycleRunner::EnsureAt(CycleHost& host, Station station) {
  if (station_ && *station_ == station) return std::nullopt;
  const Step step = station == Station::kBin ? Step::kWalkToBin : Step::kWalkToCnc;
  Enter(host, step);
  station_.reset();  // somewhere between the stations until the walk reports
  const absl::StatusOr<StepReport> r = port_.Walk(station, Stop(host));
  if (!r.ok()) return FromStatus(r.status(), step);
  if (!r->ok) return StepFailed(step, r->reason);
  StepDone(step);
  station_ = station;
  return std::nullopt;
}

std::optional<RunResult> CycleRunner::StepFailed(Step step, const std::string& reason) {
  if (step != retry_step_) {  // another step's retries are over (its recovery ends below)
    retries_ = 0;
    retry_step_ = step;
  }
  if (retries_ < config_.step_retries) {
    ++retries_;
    EndStepRecovery(false);  // the previous retry did not help
    if (host_ != nullptr) {
      std::string cause = absl::AsciiStrToLower(StepName(step));
      step_recovery_id_ =
          host_->OnRecoveryStarted("step_failed_" + cause,
                                   absl::StrCat("retry ", StepName(step), " (", retries_, " of ",
                                                config_.step_retries, ") after: ", reason),
                                   cycle_id_);
      ++recoveries_;
    }
    return std::nullopt;  // the phase is unchanged: the step runs again
  }
  EndStepRecovery(false);
  retries_ = 0;
  retry_step_ = Step::kNone;
  RunResult r;
  r.exit = RunExit::kStepFailed;
  r.step = step;
  r.reason = reason;
  return r;
}

void CycleRunner::StepDone(Step step) {
  // A step that a failed one needs first (LOAD re-localizes) does not end LOAD's retries.
  if (step != retry_step_) return;
  retries_ = 0;
  retry_step_ = Step::kNone;
  EndStepRecovery(true);
}

void CycleRunner::EndStepRecovery(bool succeeded) {
  if (step_recovery_id_.empty() || host_ == nullptr) return;
  host_->OnRecoveryEnded(step_recovery_id_, succeeded);
  step_recovery_id_.clear();
}

std::optional<RunResult> CycleRunner::PickFailed(CycleHost& host, PickKind kind,
                                                 const std::string& reason) {
  PickResult p;
  p.cycle_id = cycle_id_;
  p.attempt = attempt_;
  p.result = kind;
  p.reason = reason;
  p.part_type = config_.part_type;
  host.OnPick(p);
  ++failed_picks_;
  if (!recovery_id_.empty()) {
    host.OnRecoveryEnded(recovery_id_, false);
    recovery_id_.clear();
  }
  if (failed_picks_ >= config_.max_failed_picks) {
    // Tier 3 gives up: the arm to its safe pose, the supervisor holds and calls a person.
    (void)port_.MoveToSafePose(Stop(host));
    phase_ = Phase::kLook;  // after the operator's UNHOLD: a fresh look
    shakes_ = 0;
    RunResult r;
    r.exit = RunExit::kPickFailures;
    r.step = step_;
    r.reason = absl::StrCat(failed_picks_, " consecutive failed picks; last: ", PickKindName(kind),
                            ": ", reason);
    return r;
  }
  ++recoveries_;
  // No motion for any grasp tried: the same pile would give the same grasps (the ones that
  // failed are avoided, the next ones are worse), so the pile is changed first.
  const bool shake = kind == PickKind::kNoMotion && shakes_ < config_.max_shakes;
  recovery_id_ = host.OnRecoveryStarted(
      Cause(kind), shake ? "shake the bin, look again" : "look again, next candidate", cycle_id_);
  phase_ = shake ? Phase::kShake : Phase::kLook;
  return std::nullopt;
}

std::optional<RunResult> CycleRunner::AdvancePick(CycleHost& host) {
  switch (phase_) {
    case Phase::kWalkToBin: {
      if (pick_started_ < 0) pick_started_ = Now();
      if (auto r = EnsureAt(host, Station::kBin)) return r;
      if (station_ == Station::kBin) phase_ = Phase::kLook;
      return std::nullopt;
    }
    case Phase::kLook: {
      if (pick_started_ < 0) pick_started_ = Now();
      if (auto r = EnsureAt(host, Station::kBin)) return r;
      if (station_ != Station::kBin) return std::nullopt;
      const absl::StatusOr<LookReport> look = port_.LookIntoBin(
          [this, &host](int step) { Enter(host, static_cast<Step>(step)); }, Stop(host));
      if (!look.ok()) return FromStatus(look.status(), step_);
      AddCompute(Step::kDetect, look->compute_s);
      if (!look->ok) return StepFailed(step_, look->reason);
      StepDone(step_);
      if (look->parts_found > 0 && ledger_.bin_remaining() == 0) {
        ledger_.NewBin(config_.bin_parts);  // a bin believed empty holds parts: a new one
      }
      if (look->parts_found == 0) {
        if (shakes_ == 0 && ledger_.bin_remaining() > 0) {
          phase_ = Phase::kShake;  // parts hidden in a pile the camera cannot see into
          return std::nullopt;
        }
        RunResult r;
        r.exit = RunExit::kStarved;
        r.step = Step::kDetect;
        r.reason = "no part found in the bin";
        return r;
      }
      if (look->parts_pickable == 0) {
        if (shakes_ < config_.max_shakes) {
          phase_ = Phase::kShake;
          return std::nullopt;
        }
        return PickFailed(host, PickKind::kNoGrasp,
                          absl::StrCat(look->parts_found, " parts found, none pickable after ",
                                       shakes_, " shakes"));
      }
      phase_ = Phase::kPlanGrasp;
      return std::nullopt;
    }
    case Phase::kPlanGrasp: {
      Enter(host, Step::kPlanGrasp);
      const absl::StatusOr<GraspReport> g = port_.PlanGrasps(Stop(host));
      if (!g.ok()) return FromStatus(g.status(), Step::kPlanGrasp);
      AddCompute(Step::kPlanGrasp, g->compute_s);
      options_.clear();
      for (const GraspOption& o : g->options) {
        const bool failed_before =
            std::any_of(avoid_.begin(), avoid_.end(), [&](const Eigen::Vector3d& p) {
              return (p - o.p_base_tcp).norm() < config_.avoid_radius_m;
            });
        if (!failed_before) options_.push_back(o);
      }
      if (options_.empty()) {
        const std::string why = g->options.empty()
                                    ? g->reason
                                    : absl::StrCat("every grasp (", g->options.size(),
                                                   ") is where a pick failed in this cycle");
        if (shakes_ < config_.max_shakes) {
          phase_ = Phase::kShake;
          return std::nullopt;
        }
        return PickFailed(host, PickKind::kNoGrasp,
                          absl::StrCat(why, "; after ", shakes_, " shakes"));
      }
      option_cursor_ = 0;
      plans_tried_ = 0;
      phase_ = Phase::kPlanPick;
      return std::nullopt;
    }
    case Phase::kPlanPick: {
      Enter(host, Step::kPlanPick);
      std::string reasons;
      while (option_cursor_ < options_.size() && plans_tried_ < config_.plan_attempts) {
        const GraspOption& o = options_[option_cursor_];
        const absl::StatusOr<StepReport> p = port_.PlanPick(o.index, Stop(host));
        if (!p.ok()) return FromStatus(p.status(), Step::kPlanPick);
        AddCompute(Step::kPlanPick, p->compute_s);
        ++plans_tried_;
        ++option_cursor_;
        if (p->ok) {
          chosen_ = o;
          phase_ = Phase::kPick;
          return std::nullopt;
        }
        avoid_.push_back(o.p_base_tcp);
        absl::StrAppend(&reasons, reasons.empty() ? "" : "; ", p->reason);
      }
      ++attempt_;
      return PickFailed(host, PickKind::kNoMotion,
                        absl::StrCat("no motion for ", plans_tried_, " grasps: ", reasons));
    }
    case Phase::kPick: {
      Enter(host, Step::kPick);
      ++attempt_;
      const absl::StatusOr<PickReport> e = port_.ExecutePick(Stop(host));
      if (!e.ok()) return FromStatus(e.status(), Step::kPick);
      bool held = e->outcome == HoldOutcome::kHeld;
      if (e->outcome == HoldOutcome::kExecutionFailed) {
        // A motion that stopped with the part in the jaws still carries it.
        const absl::StatusOr<bool> h = port_.Holding();
        held = h.ok() && *h;
      }
      if (!held) {
        avoid_.push_back(chosen_.p_base_tcp);
        const PickKind kind = e->outcome == HoldOutcome::kNothingHeld ? PickKind::kNothingHeld
                              : e->outcome == HoldOutcome::kSlipped   ? PickKind::kSlipped
                                                                      : PickKind::kExecutionFailed;
        return PickFailed(host, kind, e->reason);
      }
      const absl::StatusOr<std::string> id =
          ledger_.TakeFromBin(chosen_.part_type.empty() ? config_.part_type : chosen_.part_type);
      PickResult p;
      p.cycle_id = cycle_id_;
      p.attempt = attempt_;
      p.result = PickKind::kSucceeded;
      p.reason = id.ok() ? absl::StrCat(*id, " held") : std::string(id.status().message());
      p.part_type = config_.part_type;
      host.OnPick(p);
      failed_picks_ = 0;
      shakes_ = 0;
      if (!recovery_id_.empty()) {
        host.OnRecoveryEnded(recovery_id_, true);
        recovery_id_.clear();
      }
      phase_ = Phase::kWalkToCnc;
      return std::nullopt;
    }
    case Phase::kShake: {
      Enter(host, Step::kShakeBin);
      if (recovery_id_.empty()) {
        ++recoveries_;
        recovery_id_ = host.OnRecoveryStarted("no_grasp", "shake bin", cycle_id_);
      }
      const absl::StatusOr<StepReport> s = port_.ShakeBin(Stop(host));
      if (!s.ok()) return FromStatus(s.status(), Step::kShakeBin);
      if (!s->ok) return StepFailed(Step::kShakeBin, s->reason);
      ++shakes_;
      avoid_.clear();  // the parts moved: a failed grasp's place says nothing any more
      phase_ = Phase::kLook;
      return std::nullopt;
    }
    default:
      return std::nullopt;
  }
}

}  // namespace cell::supervisor
