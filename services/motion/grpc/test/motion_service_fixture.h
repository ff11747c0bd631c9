#pragma once
// Test fixture of the motion service tests: the humanoid and the cell of the repo behind a real
// loopback server (CellServer on 127.0.0.1:0), shared by every test of the suite (the planner
// is immutable and the service stateless, which ARefusedRequestChangesNothing checks).
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <limits>
#include <memory>
#include <string>
#include <vector>

#include "absl/strings/str_cat.h"
#include "cell/motion/v1/motion.grpc.pb.h"
#include "gmock/gmock.h"
#include "gtest/gtest.h"
#include "prometheus/text_serializer.h"
#include "services/common/core/logging.h"
#include "services/common/grpc/client.h"
#include "services/common/grpc/server.h"
#include "services/common/model/cell_description.h"
#include "services/common/model/robot_model.h"
#include "services/motion/grpc/motion_service.h"

namespace cell::motion::test {

namespace cpb = ::cell::common::v1;
namespace mpb = ::cell::motion::v1;
using common::Call;
using ::testing::HasSubstr;
using Clock = std::chrono::system_clock;

inline constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

inline std::string Root() {
  const char* dir = std::getenv("CELL_SOURCE_DIR");
  return dir != nullptr ? dir : ".";
}

inline MotionPlannerConfig TestConfig() {
  MotionPlannerConfig c;
  c.urdf_path = Root() + "/sim/assets/robot/humanoid.urdf";
  c.limits_path = Root() + "/sim/assets/robot/limits.yaml";
  c.cell_path = Root() + "/sim/assets/cell/cell.yaml";
  c.parts_path = Root() + "/sim/assets/parts";
  return c;
}

inline void ToProto(const Eigen::Isometry3d& X, cpb::Pose* out) { PoseToProto(X, out); }

/// The planner, the service and the server.
struct World {
  std::shared_ptr<prometheus::Registry> registry = std::make_shared<prometheus::Registry>();
  std::unique_ptr<MotionService> service;
  common::ServerMetrics server_metrics{registry};
  common::ProcessInfo info;
  std::unique_ptr<common::CellServer> server;
  std::unique_ptr<mpb::MotionPlanner::Stub> stub;
  std::unique_ptr<model::RobotModel> robot;
  Eigen::Isometry3d X_world_base_bin = Eigen::Isometry3d::Identity();
  std::vector<std::string> arm;  // the "arm" group's joints
  std::string error;             // why setting up failed
};

inline World* world = nullptr;

class MotionServiceTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    if (world != nullptr) return;
    world = new World;
    World& w = *world;
    if (!common::SetupLogging("test", "warn", "text").ok()) w.error = "logging";
    const MotionPlannerConfig config = TestConfig();
    auto robot = model::RobotModel::Load(config.urdf_path, config.limits_path);
    auto cell = model::LoadCellDescription(config.cell_path);
    auto planner = MotionPlanner::Create(config);
    if (!robot.ok() || !cell.ok() || !planner.ok()) {
      w.error = absl::StrCat("loading: ", robot.status().ToString(), " ", cell.status().ToString(),
                             " ", planner.status().ToString());
      return;
    }
    w.robot = std::make_unique<model::RobotModel>(std::move(*robot));
    w.arm = w.robot->groups().at("arm");
    w.X_world_base_bin = cell->FindStation("bin")->X_W_base;
    w.service = std::make_unique<MotionService>(*w.registry);
    w.service->Attach(std::move(*planner));
    w.info.service = "motion";
    auto server = common::CellServer::Start(
        "127.0.0.1:0", {common::Registered<mpb::MotionPlanner>(w.service.get())}, &w.server_metrics,
        &w.info);
    if (!server.ok()) {
      w.error = server.status().ToString();
      return;
    }
    w.server = std::move(*server);
    w.stub = mpb::MotionPlanner::NewStub(common::MakeChannel(w.server->address()));
  }

  void SetUp() override { ASSERT_TRUE(world->error.empty()) << world->error; }

  mpb::MotionPlanner::Stub& stub() { return *world->stub; }
  const model::RobotModel& robot() { return *world->robot; }

  Eigen::VectorXd Named(const std::string& pose) { return robot().named_poses().at(pose); }

  /// Every actuated joint at `q`.
  cpb::JointState FullState(const Eigen::VectorXd& q) {
    cpb::JointState s;
    const auto& names = robot().actuated_joints();
    for (size_t i = 0; i < names.size(); ++i) {
      s.add_names(names[i]);
      s.add_positions(q[static_cast<int>(i)]);
    }
    return s;
  }

  /// The arm group's joints at `q` (full actuated vector).
  cpb::JointState ArmState(const Eigen::VectorXd& q) {
    cpb::JointState s;
    const auto& names = robot().actuated_joints();
    for (const std::string& joint : world->arm) {
      const int i = static_cast<int>(std::find(names.begin(), names.end(), joint) - names.begin());
      s.add_names(joint);
      s.add_positions(q[i]);
    }
    return s;
  }

  mpb::PlanningScene BinScene() {
    mpb::PlanningScene scene;
    ToProto(world->X_world_base_bin, scene.mutable_x_world_base());
    return scene;
  }

  mpb::PlanToJointsRequest HomeToBinView() {
    mpb::PlanToJointsRequest r;
    r.set_group("arm");
    *r.mutable_start() = FullState(Named("home"));
    *r.mutable_goal() = ArmState(Named("bin_view"));
    *r.mutable_scene() = BinScene();
    r.mutable_options()->set_seed(3);
    r.mutable_options()->set_timeout_s(20);
    return r;
  }

  static common::CallOptions Long() { return {std::chrono::milliseconds(120000)}; }

  template <typename Request, typename Response>
  using Method = grpc::Status (mpb::MotionPlanner::Stub::*)(grpc::ClientContext*, const Request&,
                                                            Response*);

  /// Expects `request` refused with INVALID_ARGUMENT and every fragment in the message.
  template <typename Request, typename Response>
  void ExpectInvalid(Method<Request, Response> method, const Request& request,
                     const std::vector<std::string>& fragments) {
    auto response = Call(stub(), method, request, Long());
    ASSERT_FALSE(response.ok()) << "accepted: " << response->ShortDebugString().substr(0, 300);
    EXPECT_EQ(response.status().code(), absl::StatusCode::kInvalidArgument) << response.status();
    for (const std::string& f : fragments) {
      EXPECT_THAT(std::string(response.status().message()), HasSubstr(f));
    }
  }

  void ExpectInvalidPlan(const mpb::PlanToJointsRequest& request,
                         const std::vector<std::string>& fragments) {
    ExpectInvalid(&mpb::MotionPlanner::Stub::PlanToJoints, request, fragments);
  }

  std::string Scrape() {
    return prometheus::TextSerializer().Serialize(world->registry->Collect());
  }
};

/// Largest |a - b| of a trajectory point against the arm joints of `q`.
inline double MaxError(const google::protobuf::RepeatedField<double>& positions,
                       const google::protobuf::RepeatedPtrField<std::string>& names,
                       const model::RobotModel& robot, const Eigen::VectorXd& q) {
  double worst = 0;
  const auto& all = robot.actuated_joints();
  for (int j = 0; j < names.size(); ++j) {
    const int i = static_cast<int>(std::find(all.begin(), all.end(), names[j]) - all.begin());
    worst = std::max(worst, std::abs(positions[j] - q[i]));
  }
  return worst;
}

}  // namespace cell::motion::test
