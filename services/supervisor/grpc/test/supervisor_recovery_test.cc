// Service-level recovery with real processes: cell-robot-sim (fast time), cell-motion,
// cell-grasp, cell-perception and cell-supervisor on loopback. The cell runs a cycle; once the
// part is picked and the robot walks to the machine, perception is killed (SIGKILL). The
// supervisor holds the cycle at the step that needs perception (SERVICE_UNAVAILABLE, robot
// still, part kept), perception is started again on the same port (as the launcher or compose
// would), and the supervisor unholds by itself and goes on with the same step. Judged by the
// simulator's truth: the part is still in the gripper, and no part fell to the floor during
// the outage and the recovery.
//
// (The cycle itself does not complete over the real services yet, see README; this test stops
// once the cycle went on after the recovery.)
#include <signal.h>
#include <stdlib.h>

#include <chrono>
#include <memory>
#include <set>
#include <string>
#include <thread>

#include "absl/strings/str_cat.h"
#include "cell/sim/v1/sim.grpc.pb.h"
#include "cell/supervisor/v1/supervisor.grpc.pb.h"
#include "gtest/gtest.h"
#include "services/common/grpc/client.h"
#include "services/supervisor/grpc/test/service_processes.h"

namespace cell::supervisor {
namespace {

namespace sup = cell::supervisor::v1;
namespace spb = cell::sim::v1;
using testing::ServiceProcess;
using Clock = std::chrono::steady_clock;

common::CallOptions Short() { return {.timeout = std::chrono::seconds(10)}; }

class SupervisorRecoveryTest : public ::testing::Test {
 protected:
  void SetUp() override {
    char dir[] = "/tmp/cell-recovery-test-XXXXXX";
    log_dir_ = mkdtemp(dir) != nullptr ? dir : "/tmp";
    std::printf("service logs in %s\n", log_dir_.c_str());
    sim_ = Start("cell-robot-sim", "robot-sim.yaml", {"--time-mode", "fast"});
    motion_ = Start("cell-motion", "motion.yaml", {});
    perception_port_ = testing::ClosedPort();
    perception_ = Start("cell-perception", "perception.yaml", {}, perception_port_);
    ASSERT_TRUE(sim_ && motion_ && perception_);
    grasp_ = Start("cell-grasp", "grasp.yaml", {"--motion-address", motion_->address()});
    ASSERT_TRUE(grasp_);
    // The cell's nominal camera is the true one (no hand-eye calibration yet, issue 8).
    sim_control_ = spb::SimControl::NewStub(common::MakeChannel(sim_->address()));
    spb::ResetRequest reset;
    reset.set_seed(11);
    reset.mutable_randomization()->set_preset(spb::RANDOMIZATION_PRESET_CONFIG);
    reset.mutable_randomization()->set_camera_error_scale(0.0);
    ASSERT_TRUE(common::Call(*sim_control_, &spb::SimControl::Stub::Reset, reset,
                             {.timeout = std::chrono::seconds(120)})
                    .ok());
    supervisor_ =
        Start("cell-supervisor", "supervisor.yaml",
              {"--robot-address", sim_->address(), "--perception-address", perception_->address(),
               "--grasp-address", grasp_->address(), "--motion-address", motion_->address()});
    ASSERT_TRUE(supervisor_);
    stub_ = sup::Supervisor::NewStub(common::MakeChannel(supervisor_->address()));
  }

  std::unique_ptr<ServiceProcess> Start(const char* binary, const char* config,
                                        std::vector<std::string> args, int port = 0) {
    auto p = ServiceProcess::Start(binary, config, args, log_dir_, 180.0, port);
    EXPECT_TRUE(p.ok()) << binary << ": " << p.status();
    return p.ok() ? std::move(*p) : nullptr;
  }

  sup::CellStatus Status() {
    auto r =
        common::Call(*stub_, &sup::Supervisor::Stub::GetStatus, sup::GetStatusRequest{}, Short());
    EXPECT_TRUE(r.ok()) << r.status();
    return r.ok() ? r->status() : sup::CellStatus();
  }
  grpc::Status Command(sup::PackmlCommand c) {
    sup::SendCommandRequest r;
    r.set_command(c);
    r.set_user("test:operator");
    grpc::ClientContext ctx;
    sup::SendCommandResponse out;
    return stub_->SendCommand(&ctx, r, &out);
  }
  // Reads events until `done` holds for one (at most `timeout_s` of wall time).
  bool ReadUntil(grpc::ClientReader<sup::Event>& reader,
                 const std::function<bool(const sup::Event&)>& done, double timeout_s) {
    const auto end = Clock::now() + std::chrono::duration<double>(timeout_s);
    sup::Event e;
    while (Clock::now() < end && reader.Read(&e)) {
      events_.push_back(e);
      if (done(e)) return true;
    }
    return false;
  }

  std::string log_dir_;
  int perception_port_ = 0;
  std::unique_ptr<ServiceProcess> sim_, motion_, perception_, grasp_, supervisor_;
  std::unique_ptr<spb::SimControl::Stub> sim_control_;
  std::unique_ptr<sup::Supervisor::Stub> stub_;
  std::vector<sup::Event> events_;
};

TEST_F(SupervisorRecoveryTest, PerceptionKilledMidCycleHoldsAndTheCycleResumesWhenItIsBack) {
  grpc::ClientContext watch;
  sup::WatchEventsRequest w;
  for (auto k : {sup::EVENT_KIND_STATE_CHANGED, sup::EVENT_KIND_STEP_CHANGED,
                 sup::EVENT_KIND_PICK_RESULT, sup::EVENT_KIND_RECOVERY}) {
    w.add_kinds(k);
  }
  auto reader = stub_->WatchEvents(&watch, w);
  ASSERT_TRUE(Command(sup::PACKML_COMMAND_RESET).ok());
  ASSERT_TRUE(ReadUntil(
      *reader,
      [](const sup::Event& e) {
        return e.has_state_changed() && e.state_changed().state() == sup::PACKML_STATE_IDLE;
      },
      120));
  {
    grpc::ClientContext ctx;
    sup::RunCyclesRequest r;
    r.set_cycles(1);
    r.set_user("test:operator");
    sup::RunCyclesResponse out;
    ASSERT_TRUE(stub_->RunCycles(&ctx, r, &out).ok());
  }
  // The part picked and walked to the machine: perception crashes as the fixture is about to
  // be located (the walk itself can fail first: the arm's walking posture has pressed a held
  // part on the loading table; that is held and let go on like the failed picks).
  const bool arrived = ReadUntil(
      *reader,
      [this](const sup::Event& e) {
        if (e.has_state_changed() && e.state_changed().state() == sup::PACKML_STATE_HELD) {
          // Held before the part reached the machine: a person lets it try again.
          EXPECT_TRUE(Command(sup::PACKML_COMMAND_UNHOLD).ok());
        }
        return e.has_step_changed() && e.step_changed().step() == sup::CYCLE_STEP_LOCATE_FIXTURE;
      },
      600);
  ASSERT_TRUE(arrived) << "no part reached the machine; supervisor log in "
                       << supervisor_->log_path();
  // Parts a failed pick dropped before this point are the grasp's failures (cell-bench counts
  // them); this test judges the recovery, which must lose none.
  std::set<std::string> on_floor_before;
  {
    auto before = common::Call(*sim_control_, &spb::SimControl::Stub::GetGroundTruth,
                               spb::GetGroundTruthRequest{}, Short());
    ASSERT_TRUE(before.ok());
    for (const auto& p : before->parts()) {
      if (p.location() == common::v1::PART_LOCATION_FLOOR) on_floor_before.insert(p.part_id());
    }
  }
  if (!on_floor_before.empty()) {
    std::printf("%zu part(s) dropped by failed picks before the outage\n", on_floor_before.size());
  }
  perception_->Kill();
  const auto killed = Clock::now();

  // The step that needs perception holds the cell.
  ASSERT_TRUE(ReadUntil(
      *reader,
      [](const sup::Event& e) {
        return e.has_state_changed() && e.state_changed().state() == sup::PACKML_STATE_HOLDING;
      },
      300));
  const sup::StateChanged holding = events_.back().state_changed();
  EXPECT_EQ(holding.stop_reason().code(), sup::STOP_REASON_CODE_SERVICE_UNAVAILABLE);
  EXPECT_NE(holding.stop_reason().message().find("perception"), std::string::npos)
      << holding.stop_reason().message();
  sup::CellStatus held = Status();
  EXPECT_EQ(held.cycle().step(), sup::CYCLE_STEP_LOCATE_FIXTURE);
  auto truth = common::Call(*sim_control_, &spb::SimControl::Stub::GetGroundTruth,
                            spb::GetGroundTruthRequest{}, Short());
  ASSERT_TRUE(truth.ok());
  int in_gripper = 0;
  for (const auto& p : truth->parts()) {
    in_gripper += p.location() == common::v1::PART_LOCATION_GRIPPER;
    if (p.location() == common::v1::PART_LOCATION_FLOOR) {
      EXPECT_TRUE(on_floor_before.count(p.part_id())) << p.part_id() << " dropped while held";
    }
  }
  EXPECT_EQ(in_gripper, 1) << "the part is kept while the cell is held";

  // The launcher restarts perception on its port; the supervisor goes on by itself.
  perception_ = Start("cell-perception", "perception.yaml", {}, perception_port_);
  ASSERT_TRUE(perception_);
  ASSERT_TRUE(ReadUntil(
      *reader,
      [](const sup::Event& e) {
        return e.has_recovery() && e.recovery().tier() == sup::RECOVERY_TIER_SERVICE &&
               e.recovery().phase() != sup::RECOVERY_PHASE_STARTED;
      },
      300));
  const sup::RecoveryEvent recovered = events_.back().recovery();
  EXPECT_EQ(recovered.phase(), sup::RECOVERY_PHASE_SUCCEEDED);
  EXPECT_EQ(recovered.cause(), "perception_unavailable");
  const double outage_s = std::chrono::duration<double>(Clock::now() - killed).count();
  std::printf("perception down and back: recovered after %.1f s (wall)\n", outage_s);
  // UNHOLD by the supervisor itself (published just before the recovery's end), then the held
  // step again.
  ASSERT_TRUE(ReadUntil(
      *reader,
      [](const sup::Event& e) {
        return e.has_step_changed() && e.step_changed().step() == sup::CYCLE_STEP_LOCATE_FIXTURE;
      },
      120));
  bool unheld_by_supervisor = false;
  for (const sup::Event& e : events_) {
    if (e.has_state_changed() && e.state_changed().command() == sup::PACKML_COMMAND_UNHOLD &&
        e.state_changed().user() == "supervisor") {
      unheld_by_supervisor = true;
    }
  }
  EXPECT_TRUE(unheld_by_supervisor);
  watch.TryCancel();
  (void)reader->Finish();
  ASSERT_TRUE(Command(sup::PACKML_COMMAND_STOP).ok());
  truth = common::Call(*sim_control_, &spb::SimControl::Stub::GetGroundTruth,
                       spb::GetGroundTruthRequest{}, Short());
  ASSERT_TRUE(truth.ok());
  for (const auto& p : truth->parts()) {
    if (p.location() == common::v1::PART_LOCATION_FLOOR) {
      EXPECT_TRUE(on_floor_before.count(p.part_id())) << p.part_id() << " lost in the recovery";
    }
  }
}

}  // namespace
}  // namespace cell::supervisor
