// The supervisor over a scripted cell (scripted_port.h): runs of cycles, the recovery tiers
// (task: failed picks, shakes; service: a service down and back; robot: the e-stop), the part
// accounting, alarms and events, and the refusals of bad commands.
#include "services/supervisor/core/supervisor.h"

#include <functional>
#include <memory>

#include "gmock/gmock.h"
#include "gtest/gtest.h"
#include "services/supervisor/core/test/scripted_port.h"

namespace cell::supervisor {
namespace {

using ::testing::HasSubstr;
using testing::ScriptedPort;

class SupervisorTest : public ::testing::Test {
 protected:
  void SetUp() override { Make(SupervisorConfig{}); }
  void Make(SupervisorConfig config) {
    config.safety_poll = absl::Milliseconds(5);
    config.health_poll = absl::Milliseconds(20);
    sup_.reset();
    sup_ = std::make_unique<Supervisor>(config, &port_);
  }

  // Waits, event by event, until `done(status)` holds (at most 30 s of wall time).
  bool WaitFor(const std::function<bool(const StatusSnapshot&)>& done) {
    const absl::Time end = absl::Now() + absl::Seconds(30);
    uint64_t seen = 0;
    while (absl::Now() < end) {
      if (done(sup_->Status())) return true;
      const std::vector<Event> e = sup_->events().Read(seen, 1000, absl::Milliseconds(100));
      if (!e.empty()) seen = e.back().sequence;
    }
    return done(sup_->Status());
  }
  bool WaitForState(State s) {
    return WaitFor([s](const StatusSnapshot& st) { return st.state == s; });
  }
  void ToIdle() {
    ASSERT_TRUE(sup_->SendCommand(Command::kReset, "test:alice", "").ok());
    ASSERT_TRUE(WaitForState(State::kIdle)) << StateName(sup_->Status().state);
  }
  std::vector<Event> AllEvents() { return sup_->events().Read(0, 100000, absl::ZeroDuration()); }
  template <typename T>
  std::vector<T> EventsOf() {
    std::vector<T> out;
    for (const Event& e : AllEvents()) {
      if (const T* t = std::get_if<T>(&e.body)) out.push_back(*t);
    }
    return out;
  }

  ScriptedPort port_;
  std::unique_ptr<Supervisor> sup_;
};

TEST_F(SupervisorTest, StartsStoppedAndRunsCyclesToComplete) {
  EXPECT_EQ(sup_->Status().state, State::kStopped);
  ToIdle();
  const auto run = sup_->RunCycles(3, false, "test:alice");
  ASSERT_TRUE(run.ok()) << run.status();
  EXPECT_EQ(run->first, "run-0001");
  ASSERT_TRUE(WaitForState(State::kComplete)) << StateName(sup_->Status().state);

  const StatusSnapshot s = sup_->Status();
  EXPECT_EQ(s.counters.cycles_succeeded, 3u);
  EXPECT_EQ(s.counters.cycles_failed, 0u);
  EXPECT_EQ(s.run.cycles_done, 3u);
  // Three blanks loaded and machined; the first two left the fixture in the next cycles, the
  // last one in COMPLETING: all three on the conveyor, in belief and in the scripted cell.
  EXPECT_EQ(s.counters.parts_processed, 3u);
  EXPECT_EQ(port_.conveyor_parts(), 3);
  EXPECT_EQ(port_.cycles_started(), 3);
  EXPECT_EQ(s.part_counts.at(Location::kBin), 17);
  EXPECT_EQ(port_.bin_parts(), 17);
  EXPECT_EQ(s.part_counts.at(Location::kConveyor), 3);
  EXPECT_EQ(s.parts_lost, 0);
  EXPECT_FALSE(port_.fixture_part());
  EXPECT_GT(s.cycle_times.p50_s, 0.0);

  // The PackML path the run took.
  std::vector<State> path;
  for (const StateChanged& e : EventsOf<StateChanged>()) path.push_back(e.state);
  EXPECT_EQ(path, (std::vector<State>{State::kResetting, State::kIdle, State::kStarting,
                                      State::kExecute, State::kCompleting, State::kComplete}));
  // A cycle's steps in order: the unload (from the second cycle on), the pick, the load.
  std::vector<Step> steps;
  for (const StepChanged& e : EventsOf<StepChanged>()) {
    if (e.cycle_id == 2) steps.push_back(e.step);
  }
  EXPECT_EQ(steps,
            (std::vector<Step>{Step::kWaitMachine, Step::kOpenDoor, Step::kLocateFixture,
                               Step::kUnload, Step::kPlaceOnConveyor, Step::kWalkToBin,
                               Step::kMoveToView, Step::kCapture, Step::kDetect, Step::kPlanGrasp,
                               Step::kPlanPick, Step::kPick, Step::kWalkToCnc, Step::kLocateFixture,
                               Step::kLoad, Step::kClamp, Step::kCloseDoor, Step::kCycleStart}));
}

TEST_F(SupervisorTest, ThreeFailedPicksHoldAtTheSafePoseWithAnAlarm) {
  port_.ScriptPicks({HoldOutcome::kNothingHeld, HoldOutcome::kSlipped, HoldOutcome::kNothingHeld});
  ToIdle();
  ASSERT_TRUE(sup_->RunCycles(1, false, "test:alice").ok());
  ASSERT_TRUE(WaitForState(State::kHeld)) << StateName(sup_->Status().state);

  const StatusSnapshot s = sup_->Status();
  EXPECT_EQ(s.stop_reason.code, StopCode::kPickFailures);
  EXPECT_THAT(s.stop_reason.message, HasSubstr("3 consecutive failed picks"));
  ASSERT_EQ(s.alarms.size(), 1u);
  EXPECT_EQ(s.alarms[0].severity, AlarmSeverity::kError);
  EXPECT_EQ(s.alarms[0].code, static_cast<uint32_t>(StopCode::kPickFailures));
  EXPECT_TRUE(s.alarms[0].active);
  EXPECT_EQ(port_.Count("MoveToSafePose"), 2) << "once at RESET, once after the third failure";
  EXPECT_EQ(port_.Count("ExecutePick"), 3);
  EXPECT_FALSE(port_.holding());
  EXPECT_EQ(s.part_counts.at(Location::kBin), 20) << "nothing left the bin";

  std::vector<PickKind> picks;
  for (const PickResult& p : EventsOf<PickResult>()) picks.push_back(p.result);
  EXPECT_EQ(picks, (std::vector<PickKind>{PickKind::kNothingHeld, PickKind::kSlipped,
                                          PickKind::kNothingHeld}));
  // Each failure but the last started a task-level recovery (look again, next candidate).
  int started = 0, failed = 0;
  for (const RecoveryEvent& r : EventsOf<RecoveryEvent>()) {
    EXPECT_EQ(r.tier, RecoveryTier::kTask);
    started += r.phase == RecoveryPhase::kStarted;
    failed += r.phase == RecoveryPhase::kFailed;
  }
  EXPECT_EQ(started, 2);
  EXPECT_EQ(failed, 2);
  // The next candidate, never the grasp that failed: options 0, then 1, then 2.
  EXPECT_EQ(port_.PlannedOptions(), (std::vector<int>{0, 1, 2}));

  // A person looks, acknowledges and lets it go on: the next pick holds and the cycle ends.
  ASSERT_TRUE(sup_->AcknowledgeAlarm(s.alarms[0].alarm_id, "test:bob", "bin re-stacked").ok());
  ASSERT_TRUE(sup_->SendCommand(Command::kUnhold, "test:bob", "").ok());
  ASSERT_TRUE(WaitForState(State::kComplete)) << StateName(sup_->Status().state);
  EXPECT_EQ(sup_->Status().counters.cycles_succeeded, 1u);
  EXPECT_TRUE(sup_->Status().alarms.empty()) << "cleared and acknowledged";
}

// A LOAD that fails with the part still held re-localizes the fixture and inserts again, once
// (step_retries 1): the localization succeeding in between does not start the count again, so
// the cell holds instead of trying for ever with a part drifting in the jaws. Each retry is a
// task-level recovery that carries the step's reason.
TEST_F(SupervisorTest, AFailingLoadIsRetriedOnceThenHoldsDespiteTheRelocalization) {
  port_.ScriptLoadFailures(2);
  ToIdle();
  ASSERT_TRUE(sup_->RunCycles(1, false, "test:alice").ok());
  ASSERT_TRUE(WaitForState(State::kHeld)) << StateName(sup_->Status().state);
  EXPECT_EQ(port_.Count("Load"), 2);
  EXPECT_EQ(port_.Count("LocateFixture"), 2) << "located, then again before the retry";
  EXPECT_TRUE(port_.holding()) << "the part is kept";
  const StatusSnapshot s = sup_->Status();
  EXPECT_THAT(s.stop_reason.message, HasSubstr("insertion blocked"));
  std::vector<RecoveryEvent> retries;
  for (const RecoveryEvent& r : EventsOf<RecoveryEvent>()) {
    if (r.cause == "step_failed_load") retries.push_back(r);
  }
  ASSERT_EQ(retries.size(), 2u) << "started, then failed";
  EXPECT_EQ(retries[0].phase, RecoveryPhase::kStarted);
  EXPECT_EQ(retries[0].tier, RecoveryTier::kTask);
  EXPECT_THAT(retries[0].action, HasSubstr("retry LOAD (1 of 1) after: load: insertion blocked"));
  EXPECT_EQ(retries[1].phase, RecoveryPhase::kFailed);

  // After the person's UNHOLD the insertion works: the retry count started afresh.
  ASSERT_TRUE(sup_->SendCommand(Command::kUnhold, "test:bob", "").ok());
  ASSERT_TRUE(WaitForState(State::kComplete)) << StateName(sup_->Status().state);
  EXPECT_EQ(port_.Count("Load"), 3);
  EXPECT_EQ(sup_->Status().counters.cycles_succeeded, 1u);
}

TEST_F(SupervisorTest, NoGraspShakesTheBinAndLooksAgain) {
  port_.ScriptGraspCounts({0, 0});
  ToIdle();
  ASSERT_TRUE(sup_->RunCycles(1, false, "test:alice").ok());
  ASSERT_TRUE(WaitForState(State::kComplete)) << StateName(sup_->Status().state);
  EXPECT_EQ(port_.Count("ShakeBin"), 2);
  EXPECT_EQ(port_.Count("LookIntoBin"), 3);
  EXPECT_EQ(sup_->Status().counters.bin_shakes, 2u);
  EXPECT_EQ(sup_->Status().counters.cycles_succeeded, 1u);
}

// A look whose grasps all have no motion (plan_attempts of them) shakes the bin before the next
// look: the same pile would offer the same grasps again, the failed ones avoided.
TEST_F(SupervisorTest, NoMotionForEveryGraspShakesTheBinBeforeTheNextLook) {
  port_.ScriptPlanFailures(3);
  ToIdle();
  ASSERT_TRUE(sup_->RunCycles(1, false, "test:alice").ok());
  ASSERT_TRUE(WaitForState(State::kComplete)) << StateName(sup_->Status().state);
  EXPECT_EQ(port_.Count("PlanPick"), 4) << "three refused, the fourth after the shake";
  EXPECT_EQ(port_.Count("ShakeBin"), 1);
  EXPECT_EQ(port_.Count("LookIntoBin"), 2);
  std::vector<std::string> order;
  for (const std::string& c : port_.Calls()) {
    if (c == "PlanPick" || c == "ShakeBin" || c == "LookIntoBin") order.push_back(c);
  }
  EXPECT_EQ(order, (std::vector<std::string>{"LookIntoBin", "PlanPick", "PlanPick", "PlanPick",
                                             "ShakeBin", "LookIntoBin", "PlanPick"}));
  bool shake_recovery = false;
  for (const RecoveryEvent& r : EventsOf<RecoveryEvent>()) {
    shake_recovery |= r.cause == "no_motion" && r.phase == RecoveryPhase::kStarted &&
                      r.action == "shake the bin, look again";
  }
  EXPECT_TRUE(shake_recovery);
  EXPECT_EQ(sup_->Status().counters.cycles_succeeded, 1u);
}

TEST_F(SupervisorTest, AServiceDownHoldsTheCycleAndItResumesWhenHealthReturns) {
  ToIdle();
  // Killed mid-cycle, right after the pick: the fixture's re-localization finds it down.
  port_.TakeDownAfter("ExecutePick", "perception");
  ASSERT_TRUE(sup_->RunCycles(2, false, "test:alice").ok());
  ASSERT_TRUE(WaitForState(State::kHeld)) << StateName(sup_->Status().state);
  StatusSnapshot s = sup_->Status();
  EXPECT_EQ(s.stop_reason.code, StopCode::kServiceUnavailable);
  EXPECT_THAT(s.stop_reason.message, HasSubstr("perception unavailable"));
  ASSERT_FALSE(s.alarms.empty());
  EXPECT_EQ(s.alarms[0].source, "perception");

  port_.SetDown("perception", false);  // the launcher restarted it
  ASSERT_TRUE(WaitForState(State::kComplete)) << StateName(sup_->Status().state);
  s = sup_->Status();
  EXPECT_EQ(s.counters.cycles_succeeded, 2u);
  EXPECT_EQ(s.parts_lost, 0);
  EXPECT_EQ(port_.conveyor_parts(), 2);
  bool started = false, succeeded = false;
  for (const RecoveryEvent& r : EventsOf<RecoveryEvent>()) {
    if (r.tier != RecoveryTier::kService) continue;
    EXPECT_EQ(r.cause, "perception_unavailable");
    started |= r.phase == RecoveryPhase::kStarted;
    succeeded |= r.phase == RecoveryPhase::kSucceeded;
  }
  EXPECT_TRUE(started);
  EXPECT_TRUE(succeeded);
  // Held then unheld by the supervisor itself.
  bool unheld_by_supervisor = false;
  for (const StateChanged& e : EventsOf<StateChanged>()) {
    unheld_by_supervisor |= e.command == Command::kUnhold && e.user == "supervisor";
  }
  EXPECT_TRUE(unheld_by_supervisor);
}

TEST_F(SupervisorTest, EmergencyStopAbortsAndOnlyClearAndResetByAPersonLeaveIt) {
  ToIdle();
  port_.CloseGate("Walk:cnc");
  ASSERT_TRUE(sup_->RunCycles(0, false, "test:alice").ok());
  port_.WaitAtGate();  // walking to the machine with the blank
  port_.SetEmergencyStop(true);
  port_.OpenGate();
  ASSERT_TRUE(WaitForState(State::kAborted)) << StateName(sup_->Status().state);
  StatusSnapshot s = sup_->Status();
  EXPECT_EQ(s.stop_reason.code, StopCode::kEmergencyStop);
  ASSERT_FALSE(s.alarms.empty());
  EXPECT_EQ(s.alarms[0].severity, AlarmSeverity::kCritical);
  EXPECT_GE(port_.Count("StopMotion"), 1);

  // Not RESET, not START: only CLEAR, by a named person, once the e-stop is released.
  auto reset = sup_->SendCommand(Command::kReset, "test:bob", "");
  EXPECT_EQ(reset.status().code(), absl::StatusCode::kFailedPrecondition);
  EXPECT_THAT(reset.status().message(), HasSubstr("allowed: CLEAR"));
  auto anonymous = sup_->SendCommand(Command::kClear, "", "");
  EXPECT_EQ(anonymous.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_THAT(anonymous.status().message(), HasSubstr("user"));
  auto pressed = sup_->SendCommand(Command::kClear, "test:bob", "");
  EXPECT_EQ(pressed.status().code(), absl::StatusCode::kFailedPrecondition);
  EXPECT_THAT(pressed.status().message(), HasSubstr("emergency stop still pressed"));
  EXPECT_EQ(sup_->Status().state, State::kAborted);

  port_.SetEmergencyStop(false);
  ASSERT_TRUE(sup_->SendCommand(Command::kClear, "test:bob", "").ok());
  ASSERT_TRUE(WaitForState(State::kStopped));
  EXPECT_EQ(port_.Count("ResetSafety:test:bob"), 2);
  ASSERT_TRUE(sup_->SendCommand(Command::kReset, "test:bob", "").ok());
  ASSERT_TRUE(WaitForState(State::kIdle));
  // The blank in the gripper at the e-stop is still there, in belief and in the cell.
  s = sup_->Status();
  EXPECT_EQ(s.parts_lost, 0);
  EXPECT_TRUE(port_.holding());
  EXPECT_EQ(s.part_counts.at(Location::kGripper), 1);
  // START again: the cycle goes on from the blank in the gripper, to the machine.
  ASSERT_TRUE(sup_->RunCycles(1, false, "test:bob").ok());
  ASSERT_TRUE(WaitForState(State::kComplete)) << StateName(sup_->Status().state);
  EXPECT_EQ(port_.Count("ExecutePick"), 1);
  EXPECT_EQ(port_.cycles_started(), 1);
  EXPECT_EQ(port_.conveyor_parts(), 1);
}

TEST_F(SupervisorTest, AnOperatorHoldPausesAtTheNextStepAndUnholdResumesThere) {
  ToIdle();
  port_.CloseGate("Walk:cnc");
  ASSERT_TRUE(sup_->RunCycles(1, false, "test:alice").ok());
  port_.WaitAtGate();
  ASSERT_TRUE(sup_->SendCommand(Command::kHold, "test:alice", "coffee").ok());
  port_.OpenGate();
  ASSERT_TRUE(WaitForState(State::kHeld));
  EXPECT_EQ(sup_->Status().stop_reason.code, StopCode::kOperatorCommand);
  EXPECT_THAT(sup_->Status().stop_reason.message, HasSubstr("coffee"));
  ASSERT_TRUE(sup_->SendCommand(Command::kUnhold, "test:alice", "").ok());
  ASSERT_TRUE(WaitForState(State::kComplete));
  EXPECT_EQ(port_.Count("ExecutePick"), 1) << "the pick is not repeated after the hold";
  EXPECT_EQ(port_.cycles_started(), 1);
}

TEST_F(SupervisorTest, AnEmptyBinSuspendsAsStarvedOrCompletesTheRun) {
  port_.SetBinParts(1);
  SupervisorConfig c;
  c.cycle.bin_parts = 1;
  Make(c);
  ToIdle();
  ASSERT_TRUE(sup_->RunCycles(0, false, "test:alice").ok());
  ASSERT_TRUE(WaitForState(State::kSuspended)) << StateName(sup_->Status().state);
  EXPECT_TRUE(sup_->Status().equipment_starved);
  EXPECT_EQ(sup_->Status().stop_reason.code, StopCode::kStarved);
  EXPECT_EQ(sup_->Status().counters.cycles_succeeded, 1u);

  ASSERT_TRUE(sup_->SendCommand(Command::kStop, "test:alice", "").ok());
  ASSERT_TRUE(WaitForState(State::kStopped));
  ASSERT_TRUE(sup_->SendCommand(Command::kReset, "test:alice", "").ok());
  ASSERT_TRUE(WaitForState(State::kIdle));
  ASSERT_TRUE(sup_->RunCycles(0, true, "test:alice").ok());
  ASSERT_TRUE(WaitForState(State::kComplete)) << StateName(sup_->Status().state);
  EXPECT_EQ(port_.conveyor_parts(), 1) << "COMPLETING took the last part out of the machine";
}

TEST_F(SupervisorTest, BadCommandsAreRefusedAndChangeNothing) {
  auto undefined = sup_->SendCommand(Command::kUndefined, "test:alice", "");
  EXPECT_EQ(undefined.status().code(), absl::StatusCode::kInvalidArgument);
  auto start = sup_->SendCommand(Command::kStart, "test:alice", "");
  EXPECT_EQ(start.status().code(), absl::StatusCode::kFailedPrecondition);
  EXPECT_THAT(start.status().message(), HasSubstr("STOPPED"));
  auto run = sup_->RunCycles(1, false, "test:alice");
  EXPECT_EQ(run.status().code(), absl::StatusCode::kFailedPrecondition);
  EXPECT_THAT(run.status().message(), HasSubstr("IDLE"));
  auto ack = sup_->AcknowledgeAlarm("a-999999", "test:alice", "");
  EXPECT_EQ(ack.status().code(), absl::StatusCode::kNotFound);
  EXPECT_THAT(ack.status().message(), HasSubstr("a-999999"));
  auto mode = sup_->SetMode(Mode::kInvalid, "test:alice");
  EXPECT_EQ(mode.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_EQ(sup_->Status().state, State::kStopped);
  EXPECT_EQ(sup_->Status().mode, Mode::kProduce);
  EXPECT_TRUE(port_.Calls().empty()) << "nothing moved";

  ASSERT_TRUE(sup_->SetMode(Mode::kManual, "test:alice").ok());
  ToIdle();
  auto manual_run = sup_->RunCycles(1, false, "test:alice");
  EXPECT_EQ(manual_run.status().code(), absl::StatusCode::kFailedPrecondition);
  EXPECT_THAT(manual_run.status().message(), HasSubstr("PRODUCE"));
}

}  // namespace
}  // namespace cell::supervisor
