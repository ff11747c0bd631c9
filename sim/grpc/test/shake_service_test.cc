// Robot.ShakeBin through a real loopback server: the default shake runs and the pile settles in
// the bin; parameters out of range are refused with INVALID_ARGUMENT naming them, and then
// nothing moves. The sim is stepped by the call itself (no sim thread).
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
  o.default_parts = {{"bracket", 6}};
  o.render_threads = 1;
  return o;
}

class ShakeServiceTest : public ::testing::Test {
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

  absl::StatusOr<rpb::ShakeBinResponse> Shake(const rpb::ShakeBinRequest& r) {
    return Call(*robot_stub_, &rpb::Robot::Stub::ShakeBin, r);
  }
  std::vector<Eigen::Vector3d> PartPositions() {
    std::vector<Eigen::Vector3d> p;
    for (const PartTruthValue& t : handle_.sim()->Truth().parts)
      p.push_back(t.X_W_part.translation());
    return p;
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

TEST_F(ShakeServiceTest, DefaultShakeRunsSettlesAndKeepsThePartsInTheBin) {
  auto reply = Shake({});
  ASSERT_TRUE(reply.ok()) << reply.status();
  EXPECT_NEAR(reply->shake_s(), 1.5, 0.01);
  EXPECT_TRUE(reply->settled());
  EXPECT_LE(reply->settle_s(), RobotSim::kShakeMaxSettle);
  for (const PartTruthValue& t : handle_.sim()->Truth().parts) {
    EXPECT_EQ(t.location, PartLocationKind::kBin) << t.id;
  }
}

TEST_F(ShakeServiceTest, ParametersOutOfRangeAreRefusedByNameAndNothingMoves) {
  const std::vector<Eigen::Vector3d> before = PartPositions();
  const double t0 = handle_.sim()->sim_time();
  struct Bad {
    std::function<void(rpb::ShakeBinRequest*)> edit;
    std::string fragment;
  };
  const std::vector<Bad> cases = {
      {[](auto* r) { r->set_amplitude_m(0.05); }, "amplitude_m = 0.05"},
      {[](auto* r) { r->set_amplitude_m(-0.01); }, "amplitude_m = -0.01"},
      {[](auto* r) { r->set_frequency_hz(kNaN); }, "frequency_hz = nan"},
      {[](auto* r) { r->set_frequency_hz(50); }, "frequency_hz = 50"},
      {[](auto* r) { r->set_duration_s(9); }, "duration_s = 9"},
  };
  for (const Bad& bad : cases) {
    rpb::ShakeBinRequest r;
    bad.edit(&r);
    auto reply = Shake(r);
    EXPECT_EQ(reply.status().code(), absl::StatusCode::kInvalidArgument) << bad.fragment;
    EXPECT_THAT(reply.status().message(), HasSubstr(bad.fragment));
  }
  EXPECT_EQ(handle_.sim()->sim_time(), t0);
  EXPECT_EQ(PartPositions(), before);
}

}  // namespace
}  // namespace cell::sim
