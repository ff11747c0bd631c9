// The simulated robot end to end, stepped by the test (no thread, no sleeps): determinism,
// safety stop, watchdog retreat, warm joints, and a scripted pick whose every step is checked
// against the ground truth.
#include "sim/core/robot_sim.h"

#include <chrono>
#include <thread>

#include "gmock/gmock.h"
#include "gtest/gtest.h"
#include "sim/core/test/sim_test_util.h"

namespace cell::sim {
namespace {

using testing::ArmIndices;
using testing::ArmMove;
using testing::Execute;
using ::testing::HasSubstr;
using testing::SolveIk;
using testing::TestOptions;

std::unique_ptr<RobotSim> MakeSim(RobotSimOptions o = TestOptions()) {
  auto sim = RobotSim::Create(o);
  EXPECT_TRUE(sim.ok()) << sim.status();
  return sim.ok() ? std::move(*sim) : nullptr;
}

TEST(RobotSimTest, SameSeedGivesTheSameBinBitForBit) {
  auto a = MakeSim();
  auto b = MakeSim();
  ASSERT_TRUE(a && b);
  ResetCommand r;
  r.seed = 42;
  r.randomize = true;
  auto ra = a->Reset(r);
  auto rb = b->Reset(r);
  ASSERT_TRUE(ra.ok() && rb.ok()) << ra.status() << rb.status();
  EXPECT_EQ(ra->digest, rb->digest);
  const GroundTruth ta = a->Truth(), tb = b->Truth();
  ASSERT_EQ(ta.parts.size(), tb.parts.size());
  for (size_t i = 0; i < ta.parts.size(); ++i) {
    EXPECT_EQ(0, std::memcmp(ta.parts[i].X_W_part.data(), tb.parts[i].X_W_part.data(),
                             sizeof(double) * 16));
    EXPECT_EQ(ta.parts[i].location, PartLocationKind::kBin) << ta.parts[i].id;
  }
  r.seed = 43;
  auto rc = a->Reset(r);
  ASSERT_TRUE(rc.ok());
  EXPECT_NE(rc->digest, ra->digest);
}

TEST(RobotSimTest, ResetRefusesBadInputAndChangesNothing) {
  auto sim = MakeSim();
  ASSERT_TRUE(sim);
  const GroundTruth before = sim->Truth();
  ResetCommand r;
  r.parts = {{"unobtainium", 3}};
  auto s = sim->Reset(r);
  EXPECT_EQ(s.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_THAT(s.status().message(), HasSubstr("'unobtainium'"));
  r.parts = {{"bracket", 0}};
  EXPECT_EQ(sim->Reset(r).status().code(), absl::StatusCode::kInvalidArgument);
  r.parts = {};
  r.start_station = "moon";
  EXPECT_EQ(sim->Reset(r).status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_EQ(sim->Truth().parts.size(), before.parts.size());
  EXPECT_EQ(sim->Truth().sim_time, before.sim_time);
}

TEST(RobotSimTest, BadCommandsAreRefusedAndNothingMoves) {
  auto sim = MakeSim();
  ASSERT_TRUE(sim);
  sim->AdvanceForTest(0.5);
  const RobotSnapshot before = sim->Snapshot();
  auto walk = sim->Walk("moon", 1.0, [] { return false; });
  EXPECT_EQ(walk.status().code(), absl::StatusCode::kNotFound);
  EXPECT_THAT(walk.status().message(), HasSubstr("'moon'"));
  EXPECT_EQ(sim->Walk("cnc", 1.5, [] { return false; }).status().code(),
            absl::StatusCode::kInvalidArgument);
  GripperCommand g;
  g.width = 0.5;
  EXPECT_EQ(sim->Gripper(g, [] { return false; }).status().code(),
            absl::StatusCode::kInvalidArgument);
  JointTrajectory t = ArmMove(sim->robot(), before.q, {before.q}, 1.0);
  t.points[1].positions[0] = std::nan("");
  EXPECT_EQ(sim->StartTrajectory(t, {}).status().code(), absl::StatusCode::kInvalidArgument);
  ExecutionOptions fast;
  fast.speed_scaling = 2.0;
  EXPECT_EQ(
      sim->StartTrajectory(ArmMove(sim->robot(), before.q, {before.q}, 1.0), fast).status().code(),
      absl::StatusCode::kInvalidArgument);
  Eigen::VectorXd far = before.q;
  far[ArmIndices(sim->robot())[1]] += 0.5;
  JointTrajectory jump = ArmMove(sim->robot(), far, {far}, 1.0);
  EXPECT_EQ(sim->StartTrajectory(jump, {}).status().code(), absl::StatusCode::kFailedPrecondition);
  sim->AdvanceForTest(0.2);
  const RobotSnapshot after = sim->Snapshot();
  EXPECT_LT((after.q - before.q).cwiseAbs().maxCoeff(), 2e-3);
  EXPECT_TRUE(after.X_W_base_odometry.isApprox(before.X_W_base_odometry));
  EXPECT_FALSE(after.moving);
}

// Ended trajectories stay queryable past the hundredth: the bounded history drops the oldest,
// not the lexicographically first id ("traj-100" < "traj-11").
TEST(RobotSimTest, TheHundredthTrajectoryIsStillKnownWhenItEnds) {
  auto sim = MakeSim();
  ASSERT_TRUE(sim);
  sim->AdvanceForTest(0.5);
  for (int i = 0; i < 130; ++i) {
    const Eigen::VectorXd q = sim->Snapshot().q;
    const ExecutionProgress p = Execute(*sim, ArmMove(sim->robot(), q, {q}, 0.02));
    ASSERT_TRUE(p.done) << "trajectory " << i << ": " << p.message;
    ASSERT_EQ(p.outcome, ExecutionOutcome::kSucceeded) << "trajectory " << i << ": " << p.message;
  }
}

TEST(RobotSimTest, EstopMidTrajectoryStopsWithinOneControlPeriodAndNeedsAReset) {
  auto sim = MakeSim();
  ASSERT_TRUE(sim);
  sim->AdvanceForTest(0.5);
  const RobotSnapshot s0 = sim->Snapshot();
  const Eigen::VectorXd goal = testing::SidePose(sim->robot());
  auto id = sim->StartTrajectory(ArmMove(sim->robot(), s0.q, {goal}, 2.0), {});
  ASSERT_TRUE(id.ok()) << id.status();
  sim->AdvanceForTest(0.6);
  FaultCommand estop;
  estop.type = FaultType::kEmergencyStop;
  ASSERT_TRUE(sim->InjectFault(estop).ok());
  const double t_fault = sim->sim_time();
  sim->AdvanceForTest(0.002);
  const SafetySnapshot safety = sim->Safety();
  ASSERT_TRUE(safety.stopped);
  EXPECT_EQ(safety.cause, SafetyCause::kEmergencyStop);
  EXPECT_LE(safety.stopped_at - t_fault, 0.002 + 1e-9) << "within one control period";
  auto last = sim->WaitProgress(*id, 0, [] { return false; });
  ASSERT_TRUE(last.ok() && last->has_value());
  EXPECT_TRUE((*last)->done);
  EXPECT_EQ((*last)->outcome, ExecutionOutcome::kSafetyStop);
  sim->AdvanceForTest(0.5);
  const RobotSnapshot held = sim->Snapshot();
  EXPECT_LT(held.qd.cwiseAbs().maxCoeff(), 0.02) << "brakes hold the arm";
  sim->AdvanceForTest(0.5);
  EXPECT_LT((sim->Snapshot().q - held.q).cwiseAbs().maxCoeff(), 2e-3);
  // No motion until the e-stop is released and a person resets.
  EXPECT_EQ(sim->StartTrajectory(ArmMove(sim->robot(), held.q, {goal}, 1.0), {}).status().code(),
            absl::StatusCode::kFailedPrecondition);
  EXPECT_EQ(sim->ResetSafety("operator").code(), absl::StatusCode::kFailedPrecondition);
  ASSERT_TRUE(sim->ClearFaults("").ok());
  sim->AdvanceForTest(0.01);
  EXPECT_TRUE(sim->Safety().stopped) << "releasing the button alone does not restart";
  EXPECT_EQ(sim->ResetSafety("").code(), absl::StatusCode::kInvalidArgument);
  ASSERT_TRUE(sim->ResetSafety("operator").ok());
  const ExecutionProgress p = Execute(*sim, ArmMove(sim->robot(), sim->Snapshot().q, {goal}, 2.0));
  EXPECT_EQ(p.outcome, ExecutionOutcome::kSucceeded) << p.message;
}

TEST(RobotSimTest, HeartbeatSilenceOf500msStartsTheRetreatToTheSafePose) {
  RobotSimOptions o = TestOptions();
  auto fake_now = std::make_shared<std::chrono::steady_clock::time_point>(
      std::chrono::steady_clock::time_point{} + std::chrono::hours(1));
  o.wall_clock = [fake_now] { return *fake_now; };
  auto sim = MakeSim(o);
  ASSERT_TRUE(sim);
  const Eigen::VectorXd side = testing::SidePose(sim->robot());
  sim->AdvanceForTest(0.5);
  sim->Heartbeat("supervisor");
  auto id = sim->StartTrajectory(ArmMove(sim->robot(), sim->Snapshot().q, {side}, 3.0), {});
  ASSERT_TRUE(id.ok()) << id.status();
  // 490 ms of wall silence: nothing happens.
  for (int i = 0; i < 49; ++i) {
    *fake_now += std::chrono::milliseconds(10);
    sim->AdvanceForTest(0.01);
  }
  EXPECT_FALSE(sim->Safety().retreating);
  *fake_now += std::chrono::milliseconds(10);
  sim->AdvanceForTest(0.002);
  EXPECT_TRUE(sim->Safety().retreating) << "retreat starts in the period the timeout passes";
  auto last = sim->WaitProgress(*id, 0, [] { return false; });
  ASSERT_TRUE(last.ok() && last->has_value());
  EXPECT_EQ((*last)->outcome, ExecutionOutcome::kWatchdogRetreat);
  sim->AdvanceForTest(20.0);
  EXPECT_FALSE(sim->Safety().retreating);
  const Eigen::VectorXd safe = sim->robot().named_poses().at("safe");
  for (int i : ArmIndices(sim->robot())) EXPECT_NEAR(sim->Snapshot().q[i], safe[i], 0.02);
}

// The DROPPED_HEARTBEATS fault loses every heartbeat while it is active (the heartbeat does
// not take the simulator's lock, so the fault's state is kept aside): the watchdog trips as if
// the network were down; cleared, the heartbeats count again.
TEST(RobotSimTest, DroppedHeartbeatsTripTheWatchdogUntilTheFaultIsCleared) {
  RobotSimOptions o = TestOptions();
  auto fake_now = std::make_shared<std::chrono::steady_clock::time_point>(
      std::chrono::steady_clock::time_point{} + std::chrono::hours(1));
  o.wall_clock = [fake_now] { return *fake_now; };
  auto sim = MakeSim(o);
  ASSERT_TRUE(sim);
  sim->AdvanceForTest(0.1);
  sim->Heartbeat("supervisor");
  FaultCommand drop;
  drop.type = FaultType::kDroppedHeartbeats;
  auto id = sim->InjectFault(drop);
  ASSERT_TRUE(id.ok()) << id.status();
  for (int i = 0; i < 60; ++i) {  // 600 ms of heartbeats every 10 ms, all lost
    *fake_now += std::chrono::milliseconds(10);
    sim->Heartbeat("supervisor");
    sim->AdvanceForTest(0.01);
  }
  EXPECT_TRUE(sim->Safety().retreating) << "no heartbeat got through";
  sim->AdvanceForTest(20.0);  // the retreat ends at the safe pose
  ASSERT_TRUE(sim->ClearFaults(*id).ok());
  sim->Heartbeat("supervisor");
  for (int i = 0; i < 60; ++i) {
    *fake_now += std::chrono::milliseconds(10);
    sim->Heartbeat("supervisor");
    sim->AdvanceForTest(0.01);
  }
  EXPECT_FALSE(sim->Safety().retreating);
  EXPECT_FALSE(sim->Safety().watchdog_tripped) << "heartbeats count again";
}

// Fast mode behind its target steps batch after batch; callers (the gRPC handlers: the
// heartbeat, joint state, payload) still get in between the batches, so a watchdog fed every
// 100 ms never trips and the trajectory runs on. Before the pause between batches the stepping
// thread relocked at once: these 30 heartbeats took 28-48 s of wall time instead of 3, the
// watchdog tripped and the robot retreated. The wall-time bound is a starvation bound, 4x
// what the loop needs, not a speed measurement.
TEST(RobotSimTest, FastModeLetsCallersInBetweenItsSteps) {
  RobotSimOptions o = TestOptions();
  o.start_thread = true;
  o.time_mode = TimeMode::kFast;
  o.fast_max_real_time_factor = 200.0;
  o.default_parts = {{"bracket", 20}};
  auto sim = MakeSim(o);
  ASSERT_TRUE(sim);
  sim->Heartbeat("supervisor");
  const Eigen::VectorXd side = testing::SidePose(sim->robot());
  auto id = sim->StartTrajectory(ArmMove(sim->robot(), sim->Snapshot().q, {side}, 5000.0), {});
  ASSERT_TRUE(id.ok()) << id.status();
  const double t0 = sim->sim_time();
  const auto wall0 = std::chrono::steady_clock::now();
  bool tripped = false;
  for (int i = 0; i < 30; ++i) {  // a heartbeat every 100 ms
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
    sim->Heartbeat("supervisor");
    const SafetySnapshot s = sim->Safety();
    tripped |= s.watchdog_tripped || s.retreating;
  }
  const double wall =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();
  EXPECT_LT(wall, 12.0) << "30 heartbeats 100 ms apart: the callers waited for the stepping thread";
  EXPECT_FALSE(tripped) << "the watchdog tripped although fed every 100 ms";
  EXPECT_TRUE(sim->Snapshot().moving) << "the trajectory was stopped";
  EXPECT_GT(sim->sim_time() - t0, 3.0) << "fast mode runs faster than real time";
  sim->DisarmWatchdog();
}

// Each invalid field is refused naming it and the value, and the declared payload stays as it
// was; the limits themselves, a running trajectory and a safety stop are accepted; Reset
// clears it.
TEST(RobotSimTest, SetPayloadRefusesBadFieldsAndKeepsThePayload) {
  auto sim = MakeSim();
  ASSERT_TRUE(sim);
  Payload good;
  good.mass = 2.3;
  good.p_tcp_com = Eigen::Vector3d(0.0, 0.01, 0.04);
  good.inertia_com = Eigen::Vector3d(0.004, 0.009, 0.011).asDiagonal();
  ASSERT_TRUE(sim->SetPayload(good).ok());
  const double nan = std::nan("");
  struct Bad {
    Payload payload;
    std::string fragment;
  };
  std::vector<Bad> cases;
  auto with = [&](auto edit, std::string fragment) {
    Payload p = good;
    edit(p);
    cases.push_back({p, std::move(fragment)});
  };
  with([&](Payload& p) { p.mass = nan; }, "mass: nan kg is not finite");
  with([](Payload& p) { p.mass = HUGE_VAL; }, "mass: inf kg is not finite");
  with([](Payload& p) { p.mass = -0.5; }, "mass: -0.5 kg is negative");
  with([](Payload& p) { p.mass = 5.01; }, "mass: 5.01 kg is above the robot's rated payload of 5");
  with([&](Payload& p) { p.p_tcp_com.x() = nan; }, "p_tcp_com: (nan, 0.01, 0.04) m is not finite");
  with([](Payload& p) { p.p_tcp_com = Eigen::Vector3d(0.3, 0.4, 0.1); },
       "p_tcp_com: (0.3, 0.4, 0.1) m is 0.509902 m from the tcp, more than 0.5 m");
  with([&](Payload& p) { p.inertia_com(2, 0) = nan; }, "inertia_com: element (2, 0) = nan");
  with([](Payload& p) { p.inertia_com(0, 1) = 0.001; },
       "inertia_com: not symmetric, (0, 1) = 0.001 but (1, 0) = 0");
  with([](Payload& p) { p.inertia_com(1, 1) = -0.002; },
       "inertia_com: principal moment -0.002 kg·m² is negative");
  with(
      [](Payload& p) {  // positive diagonal, yet indefinite
        p.inertia_com(0, 1) = p.inertia_com(1, 0) = 0.02;
      },
      "inertia_com: principal moment");
  for (const Bad& bad : cases) {
    const absl::Status st = sim->SetPayload(bad.payload);
    EXPECT_EQ(st.code(), absl::StatusCode::kInvalidArgument) << bad.fragment;
    EXPECT_THAT(st.message(), HasSubstr(bad.fragment));
    const std::optional<Payload> now = sim->Snapshot().payload;
    ASSERT_TRUE(now.has_value()) << bad.fragment;
    EXPECT_EQ(now->mass, good.mass) << bad.fragment;
    EXPECT_EQ(now->p_tcp_com, good.p_tcp_com) << bad.fragment;
    EXPECT_EQ(now->inertia_com, good.inertia_com) << bad.fragment;
  }
  // The limits are allowed: the rated mass, a com 0.5 m out, a point mass.
  Payload edge;
  edge.mass = RobotSim::kRatedPayload;
  edge.p_tcp_com = Eigen::Vector3d(0, 0, RobotSim::kMaxPayloadComDistance);
  EXPECT_TRUE(sim->SetPayload(edge).ok());
  // While a trajectory runs, and during a safety stop.
  sim->AdvanceForTest(0.2);
  const Eigen::VectorXd q = sim->Snapshot().q;
  auto id =
      sim->StartTrajectory(ArmMove(sim->robot(), q, {testing::SidePose(sim->robot())}, 2.0), {});
  ASSERT_TRUE(id.ok()) << id.status();
  sim->AdvanceForTest(0.5);
  ASSERT_TRUE(sim->Snapshot().moving);
  EXPECT_TRUE(sim->SetPayload(good).ok());
  FaultCommand estop;
  estop.type = FaultType::kEmergencyStop;
  ASSERT_TRUE(sim->InjectFault(estop).ok());
  sim->AdvanceForTest(0.01);
  ASSERT_TRUE(sim->Safety().stopped);
  EXPECT_TRUE(sim->SetPayload(edge).ok());
  EXPECT_EQ(sim->Snapshot().payload->mass, RobotSim::kRatedPayload);
  EXPECT_TRUE(sim->SetPayload(std::nullopt).ok());
  EXPECT_FALSE(sim->Snapshot().payload.has_value());
  ASSERT_TRUE(sim->SetPayload(good).ok());
  ASSERT_TRUE(sim->Reset({}).ok());
  EXPECT_FALSE(sim->Snapshot().payload.has_value()) << "Reset clears the payload";
}

TEST(RobotSimTest, WarmJointsTrackWorseThanColdOnes) {
  auto run = [](double temperature) {
    auto sim = MakeSim();
    ResetCommand reset;
    reset.overrides = NoRandomization();
    reset.overrides->warm_damping_increase = 0.15;  // joints 15 % more damped hot than cold
    EXPECT_TRUE(sim->Reset(reset).ok());
    FaultCommand heat;
    heat.type = FaultType::kJointOverheat;
    heat.magnitude = temperature;
    EXPECT_TRUE(sim->InjectFault(heat).ok());
    sim->AdvanceForTest(0.5);
    const Eigen::VectorXd q0 = sim->Snapshot().q;
    const Eigen::VectorXd goal = testing::SidePose(sim->robot());
    const ExecutionProgress p = Execute(*sim, ArmMove(sim->robot(), q0, {goal, q0}, 2.0));
    EXPECT_EQ(p.outcome, ExecutionOutcome::kSucceeded) << p.message;
    EXPECT_EQ(sim->Truth().robot_collisions, 0u);
    return p.max_tcp_error;
  };
  const double cold = run(22.0);
  const double warm = run(62.0);
  EXPECT_GT(warm, cold * 1.2) << "cold " << cold * 1000 << " mm, warm " << warm * 1000 << " mm";
}

}  // namespace
}  // namespace cell::sim
