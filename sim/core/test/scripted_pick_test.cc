// A scripted pick through the whole cell: bin -> gripper -> fixture -> (machined) -> gripper ->
// conveyor -> delivered, with an e-stop and a heartbeat silence on the way. At every step the
// ground truth must account for every part, and none may be on the floor. Part poses come from
// the ground truth, arm configurations from a collision-aware test IK and the model tests'
// sphere checker (pick_planner.h): this exercises the simulator, not perception or planning.
#include <chrono>
#include <cstdio>

#include "gmock/gmock.h"
#include "gtest/gtest.h"
#include "sim/core/robot_sim.h"
#include "sim/core/test/pick_planner.h"
#include "sim/core/test/sim_test_util.h"

namespace cell::sim {
namespace {

using testing::Execute;
using testing::PickPlanner;
using testing::TestOptions;

std::string Pairs(const GroundTruth& t) {
  std::string out;
  for (const auto& c : t.collision_pairs) out += c + "; ";
  return out;
}

class ScriptedPickTest : public ::testing::Test {
 protected:
  void SetUp() override {
    RobotSimOptions o = TestOptions();
    o.default_parts = {{"bracket", 3}};
    fake_now_ = std::make_shared<std::chrono::steady_clock::time_point>(
        std::chrono::steady_clock::time_point{} + std::chrono::hours(1));
    o.wall_clock = [t = fake_now_] { return *t; };
    auto sim = RobotSim::Create(o);
    ASSERT_TRUE(sim.ok()) << sim.status();
    sim_ = std::move(*sim);
    planner_ = std::make_unique<PickPlanner>(sim_->robot(), sim_->cell());
    planner_->set_base(sim_->Truth().X_W_base);
    planner_->set_margin(0.03);
  }

  // Every part accounted for, none on the floor; returns the count per location.
  std::map<PartLocationKind, int> Check(const std::string& step) {
    const GroundTruth t = sim_->Truth();
    std::map<PartLocationKind, int> count;
    for (const auto& p : t.parts) {
      ++count[p.location];
      EXPECT_NE(p.location, PartLocationKind::kFloor) << step << ": " << p.id << " on the floor";
      EXPECT_NE(p.location, PartLocationKind::kOther) << step << ": " << p.id << " astray";
    }
    EXPECT_EQ(t.parts.size(), 3u) << step;
    return count;
  }

  Eigen::VectorXd Q() const { return sim_->Snapshot().q; }

  // Runs `t`: it must succeed and touch nothing.
  bool Run(const JointTrajectory& t, const std::string& step) {
    const uint32_t before = sim_->Truth().robot_collisions;
    // With the 2.3 kg part in the hand the controller (computed torque from the robot's own
    // model, no payload, no integral term) sags up to ~0.09 rad at the wrist: accept that.
    ExecutionOptions options;
    if (holding_) options.goal_tolerance = kHeldGoalTolerance;
    const ExecutionProgress p = Execute(*sim_, t, options);
    EXPECT_EQ(p.outcome, ExecutionOutcome::kSucceeded) << step << ": " << p.message;
    const GroundTruth truth = sim_->Truth();
    if (p.outcome != ExecutionOutcome::kSucceeded) {
      const Eigen::VectorXd q = Q();
      for (size_t k = 0; k < t.joint_names.size(); ++k) {
        std::printf("%s: %s want %.4f have %.4f\n", step.c_str(), t.joint_names[k].c_str(),
                    t.points.back().positions[k], q[testing::ArmIndices(sim_->robot())[k]]);
      }
      for (const auto& pt : truth.parts) {
        std::printf("  %s loc %d z %.3f\n", pt.id.c_str(), static_cast<int>(pt.location),
                    pt.X_W_part.translation().z());
      }
      std::printf("  max tcp err %.4f\n", p.max_tcp_error);
    }
    EXPECT_EQ(truth.robot_collisions, before) << step << ": " << Pairs(truth);
    return p.outcome == ExecutionOutcome::kSucceeded && truth.robot_collisions == before;
  }

  // A planned, checked joint-space move to q.
  bool MoveTo(const Eigen::VectorXd& q_goal, const std::string& step, double speed = 0.8) {
    Eigen::VectorXd goal = Q();
    for (int i : testing::ArmIndices(sim_->robot())) goal[i] = q_goal[i];
    auto path = planner_->Plan(Q(), goal);
    EXPECT_TRUE(path.has_value()) << step << ": no path; start " << planner_->Why(Q()) << " goal "
                                  << planner_->Why(goal);
    if (!path) return false;
    return Run(testing::PathTrajectory(sim_->robot(), *path, speed), step);
  }

  // The tcp along straight world lines through `waypoints`, every IK step checked.
  bool Line(const std::vector<Eigen::Isometry3d>& waypoints, const std::string& step,
            double seconds_per_line = 1.5) {
    const Eigen::Isometry3d X_base_W = sim_->Truth().X_W_base.inverse();
    std::vector<Eigen::Isometry3d> in_base;
    for (const auto& X : waypoints) in_base.push_back(X_base_W * X);
    auto t = testing::CartesianMove(sim_->robot(), Q(), in_base, seconds_per_line, 0.01);
    EXPECT_TRUE(t.has_value()) << step << ": no IK along the lines";
    if (!t) return false;
    const std::vector<int> arm = testing::ArmIndices(sim_->robot());
    Eigen::VectorXd prev = Q();
    for (const TrajectoryPoint& p : t->points) {
      Eigen::VectorXd q = prev;
      for (size_t k = 0; k < arm.size(); ++k) q[arm[k]] = p.positions[k];
      EXPECT_LT((q - prev).cwiseAbs().maxCoeff(), 0.2) << step << ": IK jumps";
      EXPECT_TRUE(planner_->SegmentFree(prev, q)) << step << ": " << planner_->Why(q);
      if ((q - prev).cwiseAbs().maxCoeff() >= 0.2 || !planner_->SegmentFree(prev, q)) {
        return false;
      }
      prev = q;
    }
    return Run(*t, step);
  }

  Eigen::Isometry3d TcpWorld() {
    return sim_->Truth().X_W_base * *sim_->robot().ForwardKinematics(Q(), "tcp");
  }

  GripperResult Grip(bool close) {
    GripperCommand g;
    g.action = close ? GripperAction::kClose : GripperAction::kOpen;
    g.width = close ? 0.0 : 0.09;
    g.speed = 0.1;
    g.force = 120;
    auto r = sim_->Gripper(g, [] { return false; });
    EXPECT_TRUE(r.ok()) << r.status();
    return r.ok() ? *r : GripperResult{};
  }

  const PartTruthValue* Find(const GroundTruth& t, const std::string& id) {
    for (const auto& p : t.parts) {
      if (p.id == id) return &p;
    }
    return nullptr;
  }

  void Hold(const model::PartType* part, const Eigen::Isometry3d& X_tcp_part) {
    planner_->SetHeld(part, X_tcp_part);
    holding_ = part != nullptr;
  }

  static constexpr double kHeldGoalTolerance = 0.1;  // rad
  std::unique_ptr<RobotSim> sim_;
  std::unique_ptr<PickPlanner> planner_;
  bool holding_ = false;
  std::shared_ptr<std::chrono::steady_clock::time_point> fake_now_;
};

// Clearance the coarse checker (spheres inscribed in the links) demands in free space, near
// the safe pose (it keeps the part close above the table) and inside the machine.
constexpr double kTransitMargin = 0.03;
constexpr double kSafeMargin = 0.012;
constexpr double kMachineMargin = 0.008;
constexpr double kCarrySpeed = 0.3;  // rad/s mean: the part is held by friction alone

Eigen::Isometry3d Raised(const Eigen::Isometry3d& X, double dz) {
  return Eigen::Translation3d(0, 0, dz) * X;
}

TEST_F(ScriptedPickTest, EveryPartIsAccountedForAtEveryStep) {
  // A bin (fixed seed, randomized episode) in which two of the three parts lie top up.
  ResetCommand reset;
  reset.seed = 3;
  reset.parts = {{"bracket", 3}};
  ASSERT_TRUE(sim_->Reset(reset).ok());
  EXPECT_EQ(Check("reset")[PartLocationKind::kBin], 3);
  const model::PartType& bracket = *sim_->parts().Find("bracket");
  Grip(false);

  // The highest part with a downward grasp the arm reaches without touching the cell.
  GroundTruth truth = sim_->Truth();
  std::vector<const PartTruthValue*> order;
  for (const auto& p : truth.parts) order.push_back(&p);
  std::sort(order.begin(), order.end(), [](auto* a, auto* b) {
    return a->X_W_part.translation().z() > b->X_W_part.translation().z();
  });
  std::string part_id;
  Eigen::Isometry3d X_W_grasp = Eigen::Isometry3d::Identity();
  Eigen::VectorXd q_pre, q_grasp;
  const Eigen::VectorXd view = sim_->robot().named_poses().at("bin_view");
  for (const PartTruthValue* p : order) {
    // The annotated grasps in their order (the pinches across the central boss first): only
    // those of a part lying top up are placeable on the fixture plate (the edge pinches of a
    // part on its side hold it by its bottom face).
    for (const model::GraspAnnotation& g : bracket.grasps) {
      const Eigen::Isometry3d X = p->X_W_part * g.X_P_tcp;
      if (X.linear().col(2).z() > -0.95 || p->X_W_part.linear()(2, 2) < 0.95) continue;
      auto pre = planner_->Ik(Raised(X, 0.12), view);
      if (!pre) continue;
      planner_->set_margin(0.002);
      auto at = planner_->Ik(X, *pre, 5);
      planner_->set_margin(kTransitMargin);
      if (!at) continue;
      part_id = p->id;
      X_W_grasp = X;
      q_pre = *pre;
      q_grasp = *at;
      break;
    }
    if (!part_id.empty()) break;
  }
  ASSERT_FALSE(part_id.empty()) << "no reachable downward grasp; home "
                                << planner_->Why(sim_->robot().named_poses().at("home")) << " view "
                                << planner_->Why(view);

  ASSERT_TRUE(MoveTo(q_pre, "over the part"));
  planner_->set_margin(0.002);
  ASSERT_TRUE(Line({X_W_grasp}, "down to the grasp"));
  Check("at grasp");
  const GripperResult closed = Grip(true);
  EXPECT_EQ(closed.outcome, GripperOutcome::kObjectGripped);
  ASSERT_TRUE(closed.object_held);
  truth = sim_->Truth();
  Hold(&bracket, Find(truth, part_id)->X_tcp_part);
  planner_->set_part_ignore({sim_->cell().bin.solid, "loading_table"});
  ASSERT_TRUE(Line({Raised(X_W_grasp, 0.25)}, "lift", 3.0));
  planner_->set_part_ignore({});
  planner_->set_margin(kTransitMargin);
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
  id = sim_->StartTrajectory(swing, {});
  ASSERT_TRUE(id.ok()) << id.status();
  for (int i = 0; i < 50; ++i) {
    *fake_now_ += std::chrono::milliseconds(10);
    sim_->AdvanceForTest(0.01);
  }
  EXPECT_GT((Q() - safe_goal).cwiseAbs().maxCoeff(), 0.02) << "the arm was moving";
  EXPECT_TRUE(sim_->Safety().retreating);
  sim_->AdvanceForTest(20.0);
  EXPECT_FALSE(sim_->Safety().retreating);
  for (int i : testing::ArmIndices(sim_->robot())) {
    EXPECT_NEAR(Q()[i], safe[i], kHeldGoalTolerance);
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
  truth = sim_->Truth();
  const Eigen::Isometry3d X_tcp_part = Find(truth, part_id)->X_tcp_part;
  Hold(&bracket, X_tcp_part);
  const std::set<std::string> fixture = {"fixture_plate", "fixture_pin_1", "fixture_pin_2"};
  // The seat, or the same seat turned half a turn about the part's z (its symmetry): whichever
  // the arm reaches with the part held as it is.
  planner_->set_margin(kMachineMargin);  // inside the machine the room is tight
  Eigen::Isometry3d X_W_seat, X_W_place, X_W_above;
  std::optional<Eigen::VectorXd> q_above;
  for (double turn : {0.0, M_PI}) {
    X_W_seat = sim_->cell().fixture.X_W_fixture * bracket.X_fixture_P *
               Eigen::AngleAxisd(turn, Eigen::Vector3d::UnitZ());
    X_W_place = X_W_seat * X_tcp_part.inverse();
    X_W_above = Raised(X_W_place, 0.10);
    q_above = planner_->Ik(X_W_above, Q(), 300);
    if (q_above) break;
  }
  ASSERT_TRUE(q_above.has_value()) << "no collision-free IK above the fixture";
  planner_->set_self_margin(0.015);
  ASSERT_TRUE(MoveTo(*q_above, "through the door", kCarrySpeed));
  planner_->set_self_margin(0.015);
  planner_->set_margin(0.002);
  planner_->set_part_ignore(fixture);
  ASSERT_TRUE(Line({Raised(X_W_place, 0.003)}, "onto the fixture"));
  Grip(false);
  sim_->AdvanceForTest(0.5);
  count = Check("placed");
  EXPECT_EQ(count[PartLocationKind::kFixture], 1);
  Hold(nullptr, {});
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
  // The grasp as before, on the part where it lies (truth; it sits off the seat by the arm's
  // payload sag when it was put down).
  truth = sim_->Truth();
  const Eigen::Isometry3d X_W_regrasp = Find(truth, part_id)->X_W_part * X_tcp_part.inverse();
  planner_->set_margin(kMachineMargin);
  auto q_over = planner_->Ik(Raised(X_W_regrasp, 0.10), *q_above, 300);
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
  Grip(false);
  sim_->AdvanceForTest(0.5);
  Hold(nullptr, {});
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
