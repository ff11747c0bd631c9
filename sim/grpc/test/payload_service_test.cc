// Robot.SetPayload through a real loopback server: a valid payload is reported back in the
// robot state, every bad field is refused with INVALID_ARGUMENT naming it and leaves the
// payload as it was, a safety stop does not refuse it, and SimControl.Reset clears it. The sim
// is stepped by the test (no sim thread).
#include <cmath>
#include <cstdlib>
#include <functional>
#include <limits>
#include <string>

#include "cell/robot/v1/robot.grpc.pb.h"
#include "cell/sim/v1/sim.grpc.pb.h"
#include "gmock/gmock.h"
#include "gtest/gtest.h"
#include "services/common/core/logging.h"
#include "services/common/grpc/client.h"
#include "services/common/grpc/server.h"
#include "sim/grpc/robot_service.h"
#include "sim/grpc/sim_control_service.h"

namespace cell::sim {
namespace {

namespace rpb = ::cell::robot::v1;
namespace spb = ::cell::sim::v1;
using common::Call;
using ::testing::HasSubstr;

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

RobotSimOptions TestOptions() {
  const char* dir = std::getenv("CELL_SOURCE_DIR");
  const std::string root = dir != nullptr ? dir : ".";
  RobotSimOptions o;
  o.urdf_path = root + "/sim/assets/robot/humanoid.urdf";
  o.limits_path = root + "/sim/assets/robot/limits.yaml";
  o.cell_path = root + "/sim/assets/cell/cell.yaml";
  o.parts_dir = root + "/sim/assets/parts";
  o.start_thread = false;
  o.randomize = false;
  o.default_parts = {};  // an empty bin: a payload needs no parts
  o.render_threads = 1;
  return o;
}

// The bracket as a gripper holds it: 2.3 kg, com 4 cm out along the approach, a box's inertia.
rpb::SetPayloadRequest Bracket() {
  rpb::SetPayloadRequest r;
  r.set_mass(2.3);
  r.mutable_p_tcp_com()->set_z(0.04);
  for (double v : {0.004, 0.009, 0.011, 0.0005, 0.0, -0.0002}) r.add_inertia_com(v);
  return r;
}

class PayloadServiceTest : public ::testing::Test {
 protected:
  void SetUp() override {
    ASSERT_TRUE(common::SetupLogging("test", "warn", "text").ok());
    auto sim = RobotSim::Create(TestOptions());
    ASSERT_TRUE(sim.ok()) << sim.status();
    ASSERT_TRUE(handle_.Attach(std::move(*sim)).ok());
    info_.service = "robot-sim";
    auto server = common::CellServer::Start(
        "127.0.0.1:0",
        {common::Registered<rpb::Robot>(&robot_), common::Registered<spb::SimControl>(&control_)},
        &metrics_, &info_);
    ASSERT_TRUE(server.ok()) << server.status();
    server_ = std::move(*server);
    auto channel = common::MakeChannel(server_->address());
    robot_stub_ = rpb::Robot::NewStub(channel);
    sim_stub_ = spb::SimControl::NewStub(channel);
  }

  absl::StatusOr<rpb::SetPayloadResponse> Set(const rpb::SetPayloadRequest& r) {
    return Call(*robot_stub_, &rpb::Robot::Stub::SetPayload, r);
  }
  double ReportedMass() {
    auto state = Call(*robot_stub_, &rpb::Robot::Stub::GetJointState, {});
    EXPECT_TRUE(state.ok()) << state.status();
    return state.ok() ? state->payload_mass() : -1.0;
  }

  SimHandle handle_;
  RobotService robot_{&handle_};
  SimControlService control_{&handle_};
  common::ServerMetrics metrics_{std::make_shared<prometheus::Registry>()};
  common::ProcessInfo info_;
  std::unique_ptr<common::CellServer> server_;
  std::unique_ptr<rpb::Robot::Stub> robot_stub_;
  std::unique_ptr<spb::SimControl::Stub> sim_stub_;
};

TEST_F(PayloadServiceTest, ValidPayloadIsReportedAndClearedWithMassZero) {
  auto info = Call(*robot_stub_, &rpb::Robot::Stub::GetRobotInfo, {});
  ASSERT_TRUE(info.ok()) << info.status();
  EXPECT_EQ(info->payload_max(), RobotSim::kRatedPayload);
  EXPECT_EQ(ReportedMass(), 0.0);
  auto set = Set(Bracket());
  ASSERT_TRUE(set.ok()) << set.status();
  EXPECT_EQ(set->previous_mass(), 0.0);
  EXPECT_EQ(ReportedMass(), 2.3);
  const std::optional<Payload> core = handle_.sim()->Snapshot().payload;
  ASSERT_TRUE(core.has_value());
  EXPECT_EQ(core->p_tcp_com, Eigen::Vector3d(0, 0, 0.04));
  // ixx, iyy, izz, ixy, ixz, iyz into the symmetric matrix.
  EXPECT_EQ(core->inertia_com(0, 1), 0.0005);
  EXPECT_EQ(core->inertia_com(1, 0), 0.0005);
  EXPECT_EQ(core->inertia_com(1, 2), -0.0002);
  EXPECT_EQ(core->inertia_com(2, 2), 0.011);
  auto clear = Set(rpb::SetPayloadRequest());
  ASSERT_TRUE(clear.ok()) << clear.status();
  EXPECT_EQ(clear->previous_mass(), 2.3);
  EXPECT_EQ(ReportedMass(), 0.0);
  EXPECT_FALSE(handle_.sim()->Snapshot().payload.has_value());
}

TEST_F(PayloadServiceTest, EveryBadFieldIsRefusedByNameAndThePayloadStays) {
  ASSERT_TRUE(Set(Bracket()).ok());
  const Payload before = *handle_.sim()->Snapshot().payload;
  struct Bad {
    std::function<void(rpb::SetPayloadRequest*)> edit;
    std::string fragment;
  };
  const std::vector<Bad> cases = {
      {[](auto* r) { r->set_mass(-1); }, "mass: -1 kg is negative"},
      {[](auto* r) { r->set_mass(kNaN); }, "mass: nan kg is not finite"},
      {[](auto* r) { r->set_mass(5.5); }, "mass: 5.5 kg is above the robot's rated payload of 5"},
      {[](auto* r) { r->mutable_p_tcp_com()->set_y(kNaN); }, "p_tcp_com: (0, nan, 0.04) m"},
      {[](auto* r) { r->mutable_p_tcp_com()->set_z(0.7); }, "p_tcp_com: (0, 0, 0.7) m is 0.7 m"},
      {[](auto* r) { r->mutable_inertia_com()->RemoveLast(); }, "inertia_com: 5 values"},
      {[](auto* r) { r->set_inertia_com(1, kNaN); }, "inertia_com: element (1, 1) = nan"},
      // Positive moments but no body's: ixy larger than ixx and iyy.
      {[](auto* r) { r->set_inertia_com(3, 0.02); }, "inertia_com: principal moment -0.01"},
      {[](auto* r) { r->set_mass(0); }, "mass: 0 kg removes the payload, but p_tcp_com"},
  };
  for (const Bad& bad : cases) {
    rpb::SetPayloadRequest r = Bracket();
    bad.edit(&r);
    auto reply = Set(r);
    EXPECT_EQ(reply.status().code(), absl::StatusCode::kInvalidArgument) << bad.fragment;
    EXPECT_THAT(reply.status().message(), HasSubstr(bad.fragment));
    const std::optional<Payload> after = handle_.sim()->Snapshot().payload;
    ASSERT_TRUE(after.has_value()) << bad.fragment;
    EXPECT_EQ(after->mass, before.mass) << bad.fragment;
    EXPECT_EQ(after->p_tcp_com, before.p_tcp_com) << bad.fragment;
    EXPECT_EQ(after->inertia_com, before.inertia_com) << bad.fragment;
  }
  EXPECT_EQ(ReportedMass(), 2.3);
}

TEST_F(PayloadServiceTest, SafetyStopDoesNotRefuseItAndResetClearsIt) {
  spb::InjectFaultRequest estop;
  estop.set_type(spb::FAULT_TYPE_EMERGENCY_STOP);
  estop.mutable_no_parameters();
  ASSERT_TRUE(Call(*sim_stub_, &spb::SimControl::Stub::InjectFault, estop).ok());
  handle_.sim()->AdvanceForTest(0.01);
  ASSERT_TRUE(handle_.sim()->Safety().stopped);
  auto set = Set(Bracket());
  EXPECT_TRUE(set.ok()) << set.status();
  EXPECT_EQ(ReportedMass(), 2.3);
  spb::ResetRequest reset;
  reset.mutable_randomization()->set_preset(spb::RANDOMIZATION_PRESET_NONE);
  auto reply = Call(*sim_stub_, &spb::SimControl::Stub::Reset, reset);
  ASSERT_TRUE(reply.ok()) << reply.status();
  EXPECT_EQ(ReportedMass(), 0.0);
}

}  // namespace
}  // namespace cell::sim
