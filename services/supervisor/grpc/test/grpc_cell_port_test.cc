// GrpcCellPort against the real services: cell-robot-sim, cell-motion, cell-grasp and
// cell-perception started from the build on free ports. One whole machine-tending cycle (bin ->
// fixture -> machined -> conveyor) through the port, judged by the simulator's ground truth
// (which only the test reads); a picked part put on the conveyor; a perception service that is
// down is UNAVAILABLE naming it, with nothing moved; the heartbeat keeps the watchdog armed and
// disarms it on Stop.
//
// Time: the cycle tests run the simulator in real time (REAL_TIME mode). In FAST
// mode (CELL_PORT_TEST_FAST=1) its stepping thread, once it falls behind, takes its lock back to
// back and starves the gRPC handlers: GetJointState and SetPayload then missed their 5 s
// deadlines, and the heartbeat handler missed the watchdog's 500 ms (the robot retreated).
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <map>
#include <memory>
#include <thread>

#include "absl/strings/match.h"
#include "absl/strings/str_cat.h"
#include "cell/robot/v1/robot.grpc.pb.h"
#include "cell/sim/v1/sim.grpc.pb.h"
#include "gtest/gtest.h"
#include "services/common/grpc/client.h"
#include "services/supervisor/grpc/grpc_cell_port.h"
#include "services/supervisor/grpc/test/service_processes.h"

namespace cell::supervisor {
namespace {

namespace cpb = ::cell::common::v1;
namespace rpb = ::cell::robot::v1;
namespace spb = ::cell::sim::v1;
using Clock = std::chrono::steady_clock;
using testing::ServiceProcess;

constexpr uint64_t kSeed = 7;

const StopFn kNever = [] { return false; };

double SecondsSince(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}

template <typename Report>
std::string Describe(const absl::StatusOr<Report>& r) {
  if (!r.ok()) return r.status().ToString();
  return absl::StrCat(r->ok ? "ok" : "NOT ok", " (", r->reason, "), robot ", r->robot_s,
                      " s, compute ", r->compute_s, " s");
}

const char* HoldName(HoldOutcome o) {
  switch (o) {
    case HoldOutcome::kHeld:
      return "held";
    case HoldOutcome::kNothingHeld:
      return "nothing held";
    case HoldOutcome::kSlipped:
      return "slipped";
    case HoldOutcome::kExecutionFailed:
      return "execution failed";
  }
  return "?";
}

class GrpcCellPortTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    char dir[] = "/tmp/cell-port-test-XXXXXX";
    log_dir_ = mkdtemp(dir) != nullptr ? dir : "/tmp";
    std::printf("service logs in %s\n", log_dir_.c_str());
    const auto t0 = Clock::now();
    auto start = [](const char* binary, const char* config, std::vector<std::string> args,
                    std::unique_ptr<ServiceProcess>* out) {
      if (!start_status_->ok()) return;
      auto p = ServiceProcess::Start(binary, config, args, log_dir_);
      if (!p.ok()) {
        *start_status_ = p.status();
        return;
      }
      *out = std::move(*p);
    };
    start_status_ = new absl::Status();
    start("cell-robot-sim", "robot-sim.yaml", {"--fast-max-real-time-factor", "20"}, &sim_);
    start("cell-motion", "motion.yaml", {}, &motion_);
    start("cell-perception", "perception.yaml", {}, &perception_);
    if (start_status_->ok()) {
      start("cell-grasp", "grasp.yaml", {"--motion-address", motion_->address()}, &grasp_);
    }
    std::printf("services up in %.1f s (wall)\n", SecondsSince(t0));
  }

  static void TearDownTestSuite() {
    grasp_.reset();
    perception_.reset();
    motion_.reset();
    sim_.reset();
  }

  void SetUp() override {
    ASSERT_TRUE(start_status_->ok()) << *start_status_;
    auto channel = common::MakeChannel(sim_->address());
    sim_control_ = spb::SimControl::NewStub(channel);
    robot_ = rpb::Robot::NewStub(channel);
  }

  GrpcCellPortOptions Options() const {
    const std::string root = testing::SourceDir();
    GrpcCellPortOptions o;
    o.robot_address = sim_->address();
    o.perception_address = perception_->address();
    o.grasp_address = grasp_->address();
    o.motion_address = motion_->address();
    o.cell_path = root + "/sim/assets/cell/cell.yaml";
    o.parts_dir = root + "/sim/assets/parts";
    o.urdf_path = root + "/sim/assets/robot/humanoid.urdf";
    o.limits_path = root + "/sim/assets/robot/limits.yaml";
    return o;
  }

  /// A fresh episode at the bin station with the configured randomization, except that the
  /// nominal camera is the true one: the cell has no hand-eye calibration yet (issue 8; the
  /// calibration service answers UNIMPLEMENTED), and perception localizes with the camera pose
  /// it is given. The clock runs in real time (REAL_TIME mode: the simulator answers
  /// UNIMPLEMENTED for a real_time_factor other than 1) or, with CELL_PORT_TEST_FAST set, as
  /// fast as the simulator can (FAST: see the file comment).
  void ResetSim(uint64_t seed) {
    spb::ResetRequest reset;
    reset.set_seed(seed);
    reset.mutable_randomization()->set_preset(spb::RANDOMIZATION_PRESET_CONFIG);
    reset.mutable_randomization()->set_camera_error_scale(0.0);
    reset.set_start_station_id("bin");
    auto r = common::Call(*sim_control_, &spb::SimControl::Stub::Reset, reset,
                          {std::chrono::milliseconds(120000)});
    ASSERT_TRUE(r.ok()) << r.status();
    spb::SetTimeModeRequest mode;
    const bool fast = std::getenv("CELL_PORT_TEST_FAST") != nullptr;
    mode.set_mode(fast ? spb::TIME_MODE_FAST : spb::TIME_MODE_REAL_TIME);
    auto t = common::Call(*sim_control_, &spb::SimControl::Stub::SetTimeMode, mode);
    ASSERT_TRUE(t.ok()) << t.status();
  }

  spb::GetGroundTruthResponse Truth() {
    auto t = common::Call(*sim_control_, &spb::SimControl::Stub::GetGroundTruth,
                          spb::GetGroundTruthRequest());
    EXPECT_TRUE(t.ok()) << t.status();
    return t.ok() ? *t : spb::GetGroundTruthResponse();
  }

  std::map<cpb::PartLocation, int> Count(const spb::GetGroundTruthResponse& truth) {
    std::map<cpb::PartLocation, int> n;
    for (const spb::PartTruth& p : truth.parts()) ++n[p.location()];
    return n;
  }

  rpb::RobotState State() {
    auto s = common::Call(*robot_, &rpb::Robot::Stub::GetJointState, rpb::GetJointStateRequest());
    EXPECT_TRUE(s.ok()) << s.status();
    return s.ok() ? *s : rpb::RobotState();
  }

  /// LookIntoBin, waiting while perception still builds its part models.
  absl::StatusOr<LookReport> LookWhenLoaded(GrpcCellPort& port, std::vector<int>* steps) {
    const auto t0 = Clock::now();
    for (;;) {
      steps->clear();
      absl::StatusOr<LookReport> r =
          port.LookIntoBin([steps](int s) { steps->push_back(s); }, kNever);
      if (r.ok() || !absl::IsUnavailable(r.status()) ||
          !absl::StrContains(r.status().message(), "loading") || SecondsSince(t0) > 300) {
        return r;
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(500));
    }
  }

  /// Walk(bin) (re-localized), then look, plan and pick until a part is held: at most `retries`
  /// (a new look after a failed pick, a shake when no option plans).
  void WalkToBinAndPick(GrpcCellPort& port, int retries = 3) {
    const absl::StatusOr<StepReport> walk = port.Walk(Station::kBin, kNever);
    std::printf("Walk(bin): %s\n", Describe(walk).c_str());
    ASSERT_TRUE(walk.ok()) << walk.status();
    EXPECT_TRUE(walk->ok) << walk->reason;
    EXPECT_TRUE(port.base_localized());
    ExpectBaseNearTruth(port, 0.003, "at the bin station");
    bool held = false;
    // Where a pick failed: the next looks try other parts (the same grasp of a part that did not
    // move would fail again).
    std::vector<Eigen::Vector3d> failed;
    for (int attempt = 0; attempt <= retries && !held; ++attempt) {
      std::vector<int> steps;
      const absl::StatusOr<LookReport> look = LookWhenLoaded(port, &steps);
      std::printf("LookIntoBin (attempt %d): %s, %d parts, %d pickable\n", attempt,
                  Describe(look).c_str(), look.ok() ? look->parts_found : -1,
                  look.ok() ? look->parts_pickable : -1);
      ASSERT_TRUE(look.ok()) << look.status();
      ASSERT_TRUE(look->ok) << look->reason;
      EXPECT_EQ(steps, (std::vector<int>{2, 3, 4}));
      const absl::StatusOr<GraspReport> grasps = port.PlanGrasps(kNever);
      std::printf("PlanGrasps: %s, %zu options\n", Describe(grasps).c_str(),
                  grasps.ok() ? grasps->options.size() : 0);
      ASSERT_TRUE(grasps.ok()) << grasps.status();
      bool picked = false;  // an ExecutePick ran
      for (size_t i = 1; i < grasps->options.size(); ++i) {
        EXPECT_GE(grasps->options[i - 1].score, grasps->options[i].score) << "best first";
      }
      for (const GraspOption& option : grasps->options) {
        const bool near_failed = std::any_of(
            failed.begin(), failed.end(),
            [&](const Eigen::Vector3d& p) { return (p - option.p_base_tcp).norm() < 0.03; });
        if (near_failed) continue;
        const absl::StatusOr<StepReport> plan = port.PlanPick(option.index, kNever);
        std::printf("PlanPick(%d): %s\n", option.index, Describe(plan).c_str());
        ASSERT_TRUE(plan.ok()) << plan.status();
        if (!plan->ok) continue;
        const absl::StatusOr<PickReport> pick = port.ExecutePick(kNever);
        std::printf("ExecutePick: %s: %s\n", Describe(pick).c_str(),
                    pick.ok() ? HoldName(pick->outcome) : "-");
        ASSERT_TRUE(pick.ok()) << pick.status();
        held = pick->ok && pick->outcome == HoldOutcome::kHeld;
        if (!held) failed.push_back(option.p_base_tcp);
        picked = true;
        // The port's report agrees with the truth: held means the part is in the gripper.
        EXPECT_EQ(Count(Truth())[cpb::PART_LOCATION_GRIPPER], held ? 1 : 0);
        break;  // a new look before the next try
      }
      if (!picked) {  // NO_GRASP, or no option that plans: shake and look again
        const absl::StatusOr<StepReport> shake = port.ShakeBin(kNever);
        std::printf("ShakeBin: %s\n", Describe(shake).c_str());
        ASSERT_TRUE(shake.ok()) << shake.status();
      }
    }
    ASSERT_TRUE(held) << "no part picked in " << retries + 1 << " looks";
    auto holding = port.Holding();
    ASSERT_TRUE(holding.ok()) << holding.status();
    EXPECT_TRUE(*holding);
    EXPECT_EQ(Count(Truth())[cpb::PART_LOCATION_FLOOR], 0);
  }

  void WalkToCnc(GrpcCellPort& port) {
    const absl::StatusOr<StepReport> walk = port.Walk(Station::kCnc, kNever);
    std::printf("Walk(cnc): %s\n", Describe(walk).c_str());
    ASSERT_TRUE(walk.ok()) << walk.status();
    ASSERT_TRUE(walk->ok) << walk->reason;
    EXPECT_GT(walk->robot_s, 0.5);
    EXPECT_EQ(Count(Truth())[cpb::PART_LOCATION_GRIPPER], 1) << "carried to the machine";
  }

  /// The port's X_W_B within `tolerance` (m, horizontal) of the true base.
  void ExpectBaseNearTruth(const GrpcCellPort& port, double tolerance, const char* where) {
    const cpb::Vector3& p = Truth().x_world_base().translation();
    const Eigen::Vector3d truth(p.x(), p.y(), p.z());
    EXPECT_LT((port.X_world_base().translation() - truth).head<2>().norm(), tolerance)
        << "the localized base " << where;
  }

  /// Where the held part really is in the hand (for failure diagnosis).
  void PrintHeld(const char* when) {
    const spb::GetGroundTruthResponse t = Truth();
    for (const spb::PartTruth& p : t.parts()) {
      if (p.location() != cpb::PART_LOCATION_GRIPPER) continue;
      std::printf("%s: %s held at X_tcp_part %s\n", when, p.part_id().c_str(),
                  p.x_tcp_part().ShortDebugString().c_str());
    }
  }

  static inline std::string log_dir_;
  static inline absl::Status* start_status_ = nullptr;
  static inline std::unique_ptr<ServiceProcess> sim_, motion_, grasp_, perception_;
  std::unique_ptr<spb::SimControl::Stub> sim_control_;
  std::unique_ptr<rpb::Robot::Stub> robot_;
};

TEST_F(GrpcCellPortTest, PerceptionDownIsUnavailableNamingItAndMovesNothing) {
  ResetSim(kSeed + 100);
  GrpcCellPortOptions o = Options();
  o.perception_address = absl::StrCat("127.0.0.1:", testing::ClosedPort());
  auto port = GrpcCellPort::Create(o);
  ASSERT_TRUE(port.ok()) << port.status();
  const rpb::RobotState before = State();
  std::vector<int> steps;
  const absl::StatusOr<LookReport> look =
      (*port)->LookIntoBin([&](int s) { steps.push_back(s); }, kNever);
  ASSERT_FALSE(look.ok());
  EXPECT_EQ(look.status().code(), absl::StatusCode::kUnavailable) << look.status();
  EXPECT_TRUE(absl::StartsWith(look.status().message(), "perception unavailable")) << look.status();
  EXPECT_EQ(ServiceOf(look.status()), "perception");
  EXPECT_TRUE(steps.empty()) << "no step started";
  const rpb::RobotState after = State();
  ASSERT_EQ(before.joints().positions_size(), after.joints().positions_size());
  for (int i = 0; i < before.joints().positions_size(); ++i) {
    EXPECT_NEAR(before.joints().positions(i), after.joints().positions(i), 2e-3)
        << before.joints().names(i);
  }
  EXPECT_TRUE(after.trajectory_id().empty());
  // Walk(bin) localizes with perception: refused before the robot moves, too.
  const absl::StatusOr<StepReport> walk = (*port)->Walk(Station::kBin, kNever);
  EXPECT_EQ(walk.status().code(), absl::StatusCode::kUnavailable) << walk.status();
  EXPECT_EQ(ServiceOf(walk.status()), "perception");
  std::vector<std::string> down;
  EXPECT_FALSE((*port)->Healthy(&down));
  EXPECT_EQ(down, std::vector<std::string>{"perception"});
}

TEST_F(GrpcCellPortTest, HeartbeatArmsTheWatchdogAndStopDisarmsIt) {
  ResetSim(kSeed + 200);
  HeartbeatOptions ho;
  ho.robot_address = sim_->address();
  HeartbeatSender heartbeat(ho);
  heartbeat.Start();
  const auto t0 = Clock::now();
  while (heartbeat.acknowledged() < 5 && SecondsSince(t0) < 10) {
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  EXPECT_GE(heartbeat.acknowledged(), 5u) << heartbeat.last_error();
  {
    const rpb::RobotState s = State();
    std::printf("after %.2f s: %llu heartbeats, last error '%s', status %s: %s\n", SecondsSince(t0),
                static_cast<unsigned long long>(heartbeat.acknowledged()),
                heartbeat.last_error().c_str(), cpb::SafetyStatus_Name(s.safety().status()).c_str(),
                s.safety().message().c_str());
    EXPECT_TRUE(s.safety().heartbeat_active());
  }
  heartbeat.Stop();
  EXPECT_FALSE(heartbeat.running());
  // Disarmed: silence longer than the watchdog's 500 ms causes no retreat.
  std::this_thread::sleep_for(std::chrono::milliseconds(900));
  const rpb::RobotState s = State();
  EXPECT_FALSE(s.safety().heartbeat_active());
  EXPECT_EQ(s.safety().status(), cpb::SAFETY_STATUS_NORMAL)
      << cpb::SafetyStatus_Name(s.safety().status()) << ": " << s.safety().message();
}

TEST_F(GrpcCellPortTest, OneWholeCycleThroughTheServices) {
  const auto t_test = Clock::now();
  ResetSim(kSeed);
  const int parts_total = Truth().parts_size();
  ASSERT_GT(parts_total, 0);
  auto created = GrpcCellPort::Create(Options());
  ASSERT_TRUE(created.ok()) << created.status();
  GrpcCellPort& port = **created;
  std::vector<std::string> down;
  EXPECT_TRUE(port.Healthy(&down)) << down.size() << " services down";

  // ---- The bin: walk (re-localized), look, plan, pick ----
  ASSERT_NO_FATAL_FAILURE(WalkToBinAndPick(port));

  // ---- The machine: locate, load, machine ----
  ASSERT_NO_FATAL_FAILURE(WalkToCnc(port));
  const absl::StatusOr<StepReport> locate = port.LocateFixture(kNever);
  std::printf("LocateFixture: %s\n", Describe(locate).c_str());
  ASSERT_TRUE(locate.ok()) << locate.status();
  ASSERT_TRUE(locate->ok) << locate->reason;
  ExpectBaseNearTruth(port, 0.002, "at the cnc station");
  const absl::StatusOr<StepReport> open = port.SetDoor(true, kNever);
  ASSERT_TRUE(open.ok() && open->ok) << Describe(open);
  PrintHeld("before Load");
  const absl::StatusOr<StepReport> load = port.Load(kNever);
  std::printf("Load: %s\n", Describe(load).c_str());
  ASSERT_TRUE(load.ok()) << load.status();
  EXPECT_TRUE(load->ok) << load->reason;
  {
    const spb::GetGroundTruthResponse t = Truth();
    int seated = 0;
    for (const spb::PartTruth& p : t.parts()) {
      if (p.location() != cpb::PART_LOCATION_FIXTURE &&
          p.location() != cpb::PART_LOCATION_GRIPPER) {
        continue;
      }
      std::printf("after Load: %s %s, seated %d, %.2f mm / %.4f rad off the seat\n",
                  p.part_id().c_str(), cpb::PartLocation_Name(p.location()).c_str(), p.seated(),
                  p.seat_position_error() * 1e3, p.seat_rotation_error());
      seated += p.location() == cpb::PART_LOCATION_FIXTURE && p.seated();
    }
    EXPECT_EQ(Count(t)[cpb::PART_LOCATION_FLOOR], 0);
    ASSERT_EQ(seated, 1) << "one part seated in the fixture after Load";
    EXPECT_EQ(Count(t)[cpb::PART_LOCATION_GRIPPER], 0);
  }
  for (const auto& [what, step] : {std::pair{"SetClamp(true)", port.SetClamp(true)},
                                   std::pair{"SetDoor(false)", port.SetDoor(false, kNever)},
                                   std::pair{"PressCycleStart", port.PressCycleStart(kNever)}}) {
    std::printf("%s: %s\n", what, Describe(step).c_str());
    ASSERT_TRUE(step.ok() && step->ok) << what << ": " << Describe(step);
  }
  const auto t_machine = Clock::now();
  absl::StatusOr<MachineReport> machine = port.Machine();
  while (machine.ok() && !machine->done && SecondsSince(t_machine) < 120) {
    std::this_thread::sleep_for(std::chrono::milliseconds(200));
    machine = port.Machine();
  }
  ASSERT_TRUE(machine.ok()) << machine.status();
  ASSERT_TRUE(machine->done) << "machining not done after 120 s wall";
  EXPECT_EQ(machine->cycles_started, 1);
  EXPECT_FALSE(machine->door_open);

  // ---- Unload the finished part onto the conveyor ----
  for (const auto& [what, step] : {std::pair{"SetDoor(true)", port.SetDoor(true, kNever)},
                                   std::pair{"SetClamp(false)", port.SetClamp(false)}}) {
    std::printf("%s: %s\n", what, Describe(step).c_str());
    ASSERT_TRUE(step.ok() && step->ok) << what << ": " << Describe(step);
  }
  const absl::StatusOr<PickReport> unload = port.Unload(kNever);
  std::printf("Unload: %s: %s\n", Describe(unload).c_str(),
              unload.ok() ? HoldName(unload->outcome) : "-");
  ASSERT_TRUE(unload.ok()) << unload.status();
  ASSERT_TRUE(unload->ok) << unload->reason;
  EXPECT_EQ(unload->outcome, HoldOutcome::kHeld);
  const absl::StatusOr<StepReport> place = port.PlaceOnConveyor(kNever);
  std::printf("PlaceOnConveyor: %s\n", Describe(place).c_str());
  ASSERT_TRUE(place.ok()) << place.status();
  ASSERT_TRUE(place->ok) << place->reason;

  const spb::GetGroundTruthResponse end = Truth();
  std::map<cpb::PartLocation, int> count = Count(end);
  EXPECT_EQ(count[cpb::PART_LOCATION_CONVEYOR], 1) << "the conveyor is not running";
  EXPECT_EQ(count[cpb::PART_LOCATION_FLOOR], 0);
  EXPECT_EQ(count[cpb::PART_LOCATION_GRIPPER], 0);
  EXPECT_EQ(count[cpb::PART_LOCATION_FIXTURE], 0);
  for (const spb::PartTruth& p : end.parts()) {
    if (p.location() == cpb::PART_LOCATION_CONVEYOR) {
      EXPECT_EQ(p.stage(), cpb::PART_STAGE_MACHINED) << p.part_id();
    }
  }
  EXPECT_EQ(count[cpb::PART_LOCATION_BIN] + count[cpb::PART_LOCATION_OTHER], parts_total - 1);
  auto m = port.Machine();
  ASSERT_TRUE(m.ok()) << m.status();
  EXPECT_EQ(m->cycles_started, 1);
  auto safety = port.Safety();
  ASSERT_TRUE(safety.ok()) << safety.status();
  EXPECT_FALSE(safety->protective_stop || safety->emergency_stop) << safety->message;
  std::printf("cycle: %.1f s wall, robot clock %.1f s\n", SecondsSince(t_test),
              end.stamp().robot_time_s());
}

// The outfeed half on its own: a part picked from the bin, carried to the cnc station and put
// on the conveyor (PlaceOnConveyor plans onto the belt, releases and departs).
TEST_F(GrpcCellPortTest, APickedPartGoesOntoTheConveyor) {
  ResetSim(kSeed + 1);
  GrpcCellPortOptions o = Options();
  o.pick_placement_check = PickPlacementCheck::kConveyor;  // this part is not loaded
  auto created = GrpcCellPort::Create(o);
  ASSERT_TRUE(created.ok()) << created.status();
  GrpcCellPort& port = **created;
  // Only grasps that can put the part flat on the belt: more looks than the cycle's 3 retries.
  ASSERT_NO_FATAL_FAILURE(WalkToBinAndPick(port, 5));
  ASSERT_NO_FATAL_FAILURE(WalkToCnc(port));
  const absl::StatusOr<StepReport> place = port.PlaceOnConveyor(kNever);
  std::printf("PlaceOnConveyor: %s\n", Describe(place).c_str());
  ASSERT_TRUE(place.ok()) << place.status();
  ASSERT_TRUE(place->ok) << place->reason;
  auto holding = port.Holding();
  ASSERT_TRUE(holding.ok()) << holding.status();
  EXPECT_FALSE(*holding);
  const std::map<cpb::PartLocation, int> count = Count(Truth());
  EXPECT_EQ(count.count(cpb::PART_LOCATION_CONVEYOR) ? count.at(cpb::PART_LOCATION_CONVEYOR) : 0,
            1);
  EXPECT_EQ(count.count(cpb::PART_LOCATION_FLOOR), 0u);
  EXPECT_EQ(count.count(cpb::PART_LOCATION_GRIPPER), 0u);
  // Nothing is held now: a second place is refused (ok false) without a motion.
  const absl::StatusOr<StepReport> again = port.PlaceOnConveyor(kNever);
  ASSERT_TRUE(again.ok()) << again.status();
  EXPECT_FALSE(again->ok);
}

}  // namespace
}  // namespace cell::supervisor
