// A scripted pick through the whole cell: bin -> gripper -> fixture -> (machined) -> gripper ->
// conveyor -> delivered, with an e-stop and a heartbeat silence on the way. At every step the
// ground truth must account for every part, and none may be on the floor. Part poses come from
// the ground truth, arm configurations from a collision-aware test IK and the model tests'
// sphere checker (pick_planner.h): this exercises the simulator, not perception or planning.
#include <cstdio>

#include "gtest/gtest.h"
#include "sim/core/test/scripted_pick_fixture.h"

namespace cell::sim {
namespace {

using testing::kCarrySpeed;
using testing::kMachineMargin;
using testing::kSafeMargin;
using testing::kTransitMargin;
using testing::Pairs;
using testing::Raised;
using testing::ScriptedPickTest;

TEST_F(ScriptedPickTest, EveryPartIsAccountedForAtEveryStep) {
  // A bin (fixed seed, randomized episode) in which two of the three parts lie top up.
  ResetCommand reset;
  reset.seed = 3;
  reset.parts = {{"bracket", 3}};
  ASSERT_TRUE(sim_->Reset(reset).ok());
  EXPECT_EQ(Check("reset")[PartLocationKind::kBin], 3);
  const model::PartType& bracket = *sim_->parts().Find("bracket");
  Grip(false);
  const std::optional<PickChoice> pick = ChoosePick(bracket);
  ASSERT_TRUE(pick.has_value()) << "no reachable downward grasp; home "
                                << planner_->Why(sim_->robot().named_poses().at("home")) << " view "
                                << planner_->Why(sim_->robot().named_poses().at("bin_view"));
  const std::string part_id = pick->part_id;
  ASSERT_TRUE(PickAndLift(bracket, *pick));
  auto count = Check("lifted");
  EXPECT_EQ(count[PartLocationKind::kGripper], 1);
  EXPECT_EQ(count[PartLocationKind::kBin], 2);

  // To the safe pose with the part.
  const Eigen::VectorXd safe = sim_->robot().named_poses().at("safe");
  Eigen::VectorXd safe_goal = Q();
  for (int i : testing::ArmIndices(sim_->robot())) safe_goal[i] = safe[i];
  planner_->set_margin(kSafeMargin);  // the safe pose keeps the part close above the table
  auto path = planner_->Plan(Q(), safe_goal);
  ASSERT_TRUE(path.has_value()) << "no path to safe: " << planner_->Why(safe_goal);
  ASSERT_TRUE(
      Run(testing::PathTrajectory(sim_->robot(), *path, kCarrySpeed, 3.0), "to the safe pose"));
  EXPECT_EQ(Check("safe pose")[PartLocationKind::kGripper], 1);

  // A checked straight swing out of the safe pose and back; the e-stop and the heartbeat
  // silence come while it runs. (The watchdog's retreat retraces the running trajectory and
  // then goes straight to the safe pose in joint space, so it is collision-free only from
  // where a straight line to the safe pose is.)
  // Candidate swings (actuated index, delta rad): the first the checker passes.
  const std::vector<std::vector<std::pair<int, double>>> swings = {
      {{2, 0.4}}, {{1, -0.3}}, {{4, -0.4}}, {{2, 0.3}, {4, -0.3}}, {{0, -0.3}}, {{0, 0.3}}};
  Eigen::VectorXd forward = Q();
  bool found = false;
  for (const auto& sw : swings) {
    forward = Q();
    for (const auto& [i, d] : sw) forward[i] += d;
    if (planner_->SegmentFree(Q(), forward)) {
      found = true;
      break;
    }
  }
  ASSERT_TRUE(found) << "no free swing out of the safe pose";
  const JointTrajectory swing =
      testing::PathTrajectory(sim_->robot(), {Q(), forward}, kCarrySpeed, 3.0);

  // E-stop mid-trajectory: the arm stops, the part stays in the gripper.
  auto id = sim_->StartTrajectory(swing, {});
  ASSERT_TRUE(id.ok()) << id.status();
  sim_->AdvanceForTest(swing.points.back().time_from_start / 2);
  EXPECT_EQ(Check("before the e-stop")[PartLocationKind::kGripper], 1);
  FaultCommand estop;
  estop.type = FaultType::kEmergencyStop;
  ASSERT_TRUE(sim_->InjectFault(estop).ok());
  sim_->AdvanceForTest(0.002);
  EXPECT_TRUE(sim_->Safety().stopped) << "within one control period";
  sim_->AdvanceForTest(1.0);
  EXPECT_LT(sim_->Snapshot().qd.cwiseAbs().maxCoeff(), 0.02) << "the brakes hold the arm";
  EXPECT_EQ(Check("e-stop")[PartLocationKind::kGripper], 1) << "the brakes hold the part";
  EXPECT_TRUE(sim_->Snapshot().object_held);
  ASSERT_TRUE(sim_->ClearFaults("").ok());
  sim_->AdvanceForTest(0.01);
  {
    const absl::Status st = sim_->ResetSafety("test-operator");
    ASSERT_TRUE(st.ok()) << st;
  }
  ASSERT_TRUE(planner_->SegmentFree(Q(), safe_goal)) << planner_->Why(Q());
  ASSERT_TRUE(Run(testing::PathTrajectory(sim_->robot(), {Q(), safe_goal}, kCarrySpeed, 2.0),
                  "back to the safe pose"));
  EXPECT_EQ(Check("after the e-stop")[PartLocationKind::kGripper], 1);

  // Heartbeat silence of 500 ms mid-trajectory: retreat to the safe pose, the part stays held.
  const uint32_t collisions = sim_->Truth().robot_collisions;
  sim_->Heartbeat("supervisor");
  const Eigen::VectorXd q_swing_start = Q();
  id = sim_->StartTrajectory(swing, {});
  ASSERT_TRUE(id.ok()) << id.status();
  for (int i = 0; i < 50; ++i) {
    *fake_now_ += std::chrono::milliseconds(10);
    sim_->AdvanceForTest(0.01);
  }
  // The cycloid of >= 0.3 rad over 3 s has covered ~3 % of it after 0.5 s: > 0.008 rad.
  EXPECT_GT((Q() - q_swing_start).cwiseAbs().maxCoeff(), 0.005) << "the arm was moving";
  EXPECT_TRUE(sim_->Safety().retreating);
  sim_->AdvanceForTest(20.0);
  EXPECT_FALSE(sim_->Safety().retreating);
  for (int i : testing::ArmIndices(sim_->robot())) {
    EXPECT_NEAR(Q()[i], safe[i], 0.01);  // the retreat's goal tolerance
  }
  EXPECT_EQ(sim_->Truth().robot_collisions, collisions) << Pairs(sim_->Truth());
  EXPECT_EQ(Check("after retreat")[PartLocationKind::kGripper], 1);
  sim_->DisarmWatchdog();

  // Walk to the machine with the part.
  auto walk = sim_->Walk("cnc", 1.0, [] { return false; });
  ASSERT_TRUE(walk.ok()) << walk.status();
  EXPECT_EQ(walk->outcome, WalkOutcome::kArrived);
  sim_->AdvanceForTest(2.0);  // let the vibration die down
  EXPECT_EQ(Check("walked")[PartLocationKind::kGripper], 1);
  planner_->set_base(sim_->Truth().X_W_base);

  // Into the fixture through the open door.
  ASSERT_TRUE(sim_->SetDoor(true, [] { return false; }).ok());
  planner_->SetDoorOpen(true);
  GroundTruth truth = sim_->Truth();
  Eigen::Isometry3d X_tcp_part = Find(truth, part_id)->X_tcp_part;
  Hold(&bracket, X_tcp_part);
  const std::set<std::string> fixture = {"fixture_plate", "fixture_pin_1", "fixture_pin_2"};
  planner_->set_margin(kMachineMargin);  // inside the machine the room is tight
  Seat seat;
  ASSERT_TRUE(AimOverSeat(bracket, X_tcp_part, &seat)) << "no collision-free IK above the fixture";
  planner_->set_self_margin(0.015);
  ASSERT_TRUE(MoveTo(seat.q_above, "through the door", kCarrySpeed));
  // The part pivots in the jaws when the hand tilts on the way (the pads' friction torque about
  // the closing axis is less than the weight's about the pinch): aim again with the part as it
  // is held now, until it stays put.
  for (int attempt = 0;; ++attempt) {
    truth = sim_->Truth();
    const Eigen::Isometry3d X_tcp_part_now = Find(truth, part_id)->X_tcp_part;
    const Eigen::Isometry3d moved = X_tcp_part.inverse() * X_tcp_part_now;
    if (moved.translation().norm() < 0.001 && Eigen::AngleAxisd(moved.linear()).angle() < 0.01) {
      break;
    }
    ASSERT_LT(attempt, 4) << "the part keeps moving in the jaws";
    X_tcp_part = X_tcp_part_now;
    Hold(&bracket, X_tcp_part);
    ASSERT_TRUE(AimOverSeat(bracket, X_tcp_part, &seat)) << "no IK above the fixture to re-aim";
    ASSERT_TRUE(MoveTo(seat.q_above, "re-aimed over the fixture", kCarrySpeed));
  }
  const Eigen::Isometry3d X_W_seat = seat.X_W_seat, X_W_place = seat.X_W_place,
                          X_W_above = seat.X_W_above;
  planner_->set_self_margin(0.015);
  planner_->set_margin(0.002);
  planner_->set_part_ignore(fixture);
  ASSERT_TRUE(Line({Raised(X_W_place, 0.003)}, "onto the fixture"));
  Release();
  sim_->AdvanceForTest(0.5);
  count = Check("placed");
  EXPECT_EQ(count[PartLocationKind::kFixture], 1);
  {
    // Seated on the pins, not sagged onto them.
    const GroundTruth placed = sim_->Truth();
    const PartTruthValue* p = Find(placed, part_id);
    EXPECT_TRUE(p->seated) << p->seat_position_error * 1e3 << " mm and " << p->seat_rotation_error
                           << " rad off the seat";
  }
  ASSERT_TRUE(Line({X_W_above}, "up from the fixture"));
  planner_->set_margin(kTransitMargin);
  ASSERT_TRUE(MoveTo(safe, "out of the machine", 0.6));

  // Machine it.
  ASSERT_TRUE(sim_->SetClamp(true).ok());
  ASSERT_TRUE(sim_->SetDoor(false, [] { return false; }).ok());
  planner_->SetDoorOpen(false);
  ASSERT_TRUE(sim_->PressCycleStart().ok());
  sim_->AdvanceForTest(sim_->options().machine.machining_time_s + 0.2);
  EXPECT_EQ(sim_->Machine().machining, Machining::kDone);
  ASSERT_TRUE(sim_->SetDoor(true, [] { return false; }).ok());
  planner_->SetDoorOpen(true);
  ASSERT_TRUE(sim_->SetClamp(false).ok());
  Check("machined");

  // Take the finished part out and put it on the conveyor.
  // The grasp as before (as the part was last held), on the part where it lies (truth; within
  // the seat's play of where it was put down).
  truth = sim_->Truth();
  const Eigen::Isometry3d X_W_regrasp = Find(truth, part_id)->X_W_part * X_tcp_part.inverse();
  planner_->set_margin(kMachineMargin);
  auto q_over = planner_->Ik(Raised(X_W_regrasp, 0.10), seat.q_above, 300);
  ASSERT_TRUE(q_over.has_value()) << "no collision-free IK over the machined part";
  ASSERT_TRUE(MoveTo(*q_over, "back into the machine", 0.6));
  planner_->set_margin(0.002);
  ASSERT_TRUE(Line({X_W_regrasp}, "down to the machined part"));
  ASSERT_TRUE(Grip(true).object_held);
  truth = sim_->Truth();
  Hold(&bracket, Find(truth, part_id)->X_tcp_part);
  planner_->set_part_ignore(fixture);
  ASSERT_TRUE(Line({X_W_above}, "lift off the fixture"));
  planner_->set_part_ignore({});
  planner_->set_margin(kTransitMargin);
  EXPECT_EQ(Check("unloaded")[PartLocationKind::kGripper], 1);
  const model::Conveyor& cv = sim_->cell().conveyor;
  // The part as it sat on the fixture plate, moved onto the belt's near end, 3 cm above it.
  Eigen::Isometry3d X_W_part_drop = X_W_seat;
  X_W_part_drop.translation() += cv.X_W_belt * Eigen::Vector3d(-(cv.length / 2 - 0.3), 0, 0) -
                                 sim_->cell().fixture.X_W_fixture.translation() +
                                 Eigen::Vector3d(0, 0, 0.03);
  const Eigen::Isometry3d X_W_drop = X_W_part_drop * X_tcp_part.inverse();
  auto q_belt = planner_->Ik(Raised(X_W_drop, 0.10), Q());
  ASSERT_TRUE(q_belt.has_value()) << "no collision-free IK over the belt";
  ASSERT_TRUE(MoveTo(safe, "out of the machine with the part", kCarrySpeed));
  EXPECT_EQ(Check("out of the machine")[PartLocationKind::kGripper], 1);
  ASSERT_TRUE(MoveTo(*q_belt, "over the belt", kCarrySpeed));
  EXPECT_EQ(Check("over the belt")[PartLocationKind::kGripper], 1);
  planner_->set_margin(0.002);
  planner_->set_part_ignore({cv.solid});
  ASSERT_TRUE(Line({X_W_drop}, "down to the belt"));
  Release();
  sim_->AdvanceForTest(0.5);
  EXPECT_EQ(Check("on the conveyor")[PartLocationKind::kConveyor], 1);
  ASSERT_TRUE(Line({Raised(X_W_drop, 0.10)}, "up from the belt"));
  planner_->set_margin(kTransitMargin);
  ASSERT_TRUE(MoveTo(safe, "clear of the belt", 0.6));
  ASSERT_TRUE(sim_->SetConveyor(true).ok());
  sim_->AdvanceForTest(cv.length / cv.speed + 2.0);
  count = Check("delivered");
  EXPECT_EQ(count[PartLocationKind::kDelivered], 1);
  EXPECT_EQ(count[PartLocationKind::kBin], 2);
  truth = sim_->Truth();
  EXPECT_TRUE(Find(truth, part_id)->machined);
}

}  // namespace
}  // namespace cell::sim
