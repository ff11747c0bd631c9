// The machine part of the cycle (cycle.h): the finished part out to the conveyor, the blank
// into the fixture, the machine started.
#include <algorithm>

#include "absl/strings/str_cat.h"
#include "services/supervisor/core/cycle.h"

namespace cell::supervisor {

std::optional<RunResult> CycleRunner::AdvanceMachine(CycleHost& host) {
  switch (phase_) {
    case Phase::kUnloadWaitMachine: {
      if (auto r = EnsureAt(host, Station::kCnc)) return r;
      if (station_ != Station::kCnc) return std::nullopt;
      if (step_ != Step::kWaitMachine) Enter(host, Step::kWaitMachine);
      const absl::StatusOr<MachineReport> m = port_.Machine();
      if (!m.ok()) return FromStatus(m.status(), Step::kWaitMachine);
      if (m->machining && !m->done) {
        host.Wait(std::clamp(m->remaining_s, 0.05, config_.machine_poll_s));
        return std::nullopt;  // the loop checks for a pause, then polls again
      }
      const std::optional<PartRecord> part = ledger_.At(Location::kFixture);
      if (part && part->stage == Stage::kBlank && !m->done) {
        phase_ = Phase::kClamp;  // loaded before an interruption, never started
        return std::nullopt;
      }
      if (part) (void)ledger_.SetStage(Location::kFixture, Stage::kMachined);
      phase_ = Phase::kUnloadOpenDoor;
      return std::nullopt;
    }
    case Phase::kUnloadOpenDoor:
    case Phase::kOpenDoor: {
      const absl::StatusOr<MachineReport> m = port_.Machine();
      if (!m.ok()) return FromStatus(m.status(), Step::kOpenDoor);
      if (!m->door_open) {
        Enter(host, Step::kOpenDoor);
        const absl::StatusOr<StepReport> d = port_.SetDoor(true, Stop(host));
        if (!d.ok()) return FromStatus(d.status(), Step::kOpenDoor);
        if (!d->ok) return StepFailed(Step::kOpenDoor, d->reason);
        StepDone(Step::kOpenDoor);
      }
      phase_ = phase_ == Phase::kUnloadOpenDoor ? Phase::kUnloadLocate : Phase::kLoad;
      return std::nullopt;
    }
    case Phase::kUnloadLocate:
    case Phase::kLocate: {
      if (phase_ == Phase::kLocate) {
        if (auto r = EnsureAt(host, Station::kCnc)) return r;
        if (station_ != Station::kCnc) return std::nullopt;
      }
      Enter(host, Step::kLocateFixture);
      const absl::StatusOr<StepReport> l = port_.LocateFixture(Stop(host));
      if (!l.ok()) return FromStatus(l.status(), Step::kLocateFixture);
      AddCompute(Step::kLocateFixture, l->compute_s);
      if (!l->ok) return StepFailed(Step::kLocateFixture, l->reason);
      StepDone(Step::kLocateFixture);
      phase_ = phase_ == Phase::kUnloadLocate ? Phase::kUnload : Phase::kOpenDoor;
      return std::nullopt;
    }
    case Phase::kUnload: {
      Enter(host, Step::kUnload);
      const absl::StatusOr<MachineReport> m = port_.Machine();
      if (!m.ok()) return FromStatus(m.status(), Step::kUnload);
      if (m->clamp_closed) {
        const absl::StatusOr<StepReport> c = port_.SetClamp(false);
        if (!c.ok()) return FromStatus(c.status(), Step::kUnload);
        if (!c->ok) return StepFailed(Step::kUnload, c->reason);
      }
      const absl::StatusOr<PickReport> u = port_.Unload(Stop(host));
      if (!u.ok()) return FromStatus(u.status(), Step::kUnload);
      AddCompute(Step::kUnload, u->compute_s);
      if (u->outcome != HoldOutcome::kHeld) {
        return StepFailed(Step::kUnload, absl::StrCat("unload: ", u->reason));
      }
      StepDone(Step::kUnload);
      (void)ledger_.Move(Location::kFixture, Location::kGripper, Stage::kMachined);
      phase_ = Phase::kPlaceOnConveyor;
      return std::nullopt;
    }
    case Phase::kPlaceOnConveyor: {
      if (auto r = EnsureAt(host, Station::kCnc)) return r;
      if (station_ != Station::kCnc) return std::nullopt;
      Enter(host, Step::kPlaceOnConveyor);
      const absl::StatusOr<StepReport> p = port_.PlaceOnConveyor(Stop(host));
      if (!p.ok()) return FromStatus(p.status(), Step::kPlaceOnConveyor);
      AddCompute(Step::kPlaceOnConveyor, p->compute_s);
      if (!p->ok) return StepFailed(Step::kPlaceOnConveyor, p->reason);
      StepDone(Step::kPlaceOnConveyor);
      const std::optional<PartRecord> part = ledger_.At(Location::kGripper);
      (void)ledger_.Move(Location::kGripper, Location::kConveyor, Stage::kMachined);
      if (part) {
        PartRecord delivered = *part;
        delivered.location = Location::kConveyor;
        delivered.stage = Stage::kMachined;
        host.OnPartDelivered(delivered);
      }
      if (finishing_) {
        phase_ = Phase::kIdle;
        finishing_ = false;
      } else {
        phase_ = Phase::kWalkToBin;
      }
      return std::nullopt;
    }
    case Phase::kWalkToCnc: {
      if (auto r = EnsureAt(host, Station::kCnc)) return r;
      if (station_ == Station::kCnc) phase_ = Phase::kLocate;
      return std::nullopt;
    }
    case Phase::kLoad: {
      Enter(host, Step::kLoad);
      const absl::StatusOr<StepReport> l = port_.Load(Stop(host));
      if (!l.ok()) return FromStatus(l.status(), Step::kLoad);
      AddCompute(Step::kLoad, l->compute_s);
      if (!l->ok) {
        const absl::StatusOr<bool> h = port_.Holding();
        if (h.ok() && !*h) {
          // Released but not seated: the part is in the machine somewhere; a person looks.
          (void)ledger_.Move(Location::kGripper, Location::kUnknown);
          RunResult r;
          r.exit = RunExit::kStepFailed;
          r.step = Step::kLoad;
          r.reason = absl::StrCat("load: ", l->reason, "; the part left the gripper");
          return r;
        }
        phase_ = Phase::kLocate;  // re-localize and insert again
        return StepFailed(Step::kLoad, absl::StrCat("load: ", l->reason));
      }
      StepDone(Step::kLoad);
      (void)ledger_.Move(Location::kGripper, Location::kFixture, Stage::kBlank);
      phase_ = Phase::kClamp;
      return std::nullopt;
    }
    case Phase::kClamp: {
      Enter(host, Step::kClamp);
      const absl::StatusOr<StepReport> c = port_.SetClamp(true);
      if (!c.ok()) return FromStatus(c.status(), Step::kClamp);
      if (!c->ok) return StepFailed(Step::kClamp, c->reason);
      StepDone(Step::kClamp);
      phase_ = Phase::kCloseDoor;
      return std::nullopt;
    }
    case Phase::kCloseDoor: {
      Enter(host, Step::kCloseDoor);
      const absl::StatusOr<StepReport> d = port_.SetDoor(false, Stop(host));
      if (!d.ok()) return FromStatus(d.status(), Step::kCloseDoor);
      if (!d->ok) return StepFailed(Step::kCloseDoor, d->reason);
      StepDone(Step::kCloseDoor);
      phase_ = Phase::kCycleStart;
      return std::nullopt;
    }
    case Phase::kCycleStart: {
      Enter(host, Step::kCycleStart);
      const absl::StatusOr<StepReport> s = port_.PressCycleStart(Stop(host));
      if (!s.ok()) return FromStatus(s.status(), Step::kCycleStart);
      if (!s->ok) return StepFailed(Step::kCycleStart, s->reason);
      StepDone(Step::kCycleStart);
      (void)ledger_.SetStage(Location::kFixture, Stage::kMachining);
      EndCycle(host, CycleKind::kSucceeded, "");
      return std::nullopt;
    }
    default:
      return std::nullopt;
  }
}

}  // namespace cell::supervisor
