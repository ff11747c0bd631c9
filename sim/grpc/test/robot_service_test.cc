// The simulator's gRPC adapter through a real loopback server (CellServer on 127.0.0.1:0):
// every bad input of issue 3 item 10 is refused with its code and a message naming the field,
// and nothing moves. The sim is stepped by the test (no sim thread), so "nothing moved" is
// exact: the joint state and the base pose before and after are equal, and no trajectory or
// walk was started.
#include <atomic>
#include <cmath>
#include <cstdlib>
#include <functional>
#include <limits>
#include <optional>
#include <thread>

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

namespace cpb = ::cell::common::v1;
namespace rpb = ::cell::robot::v1;
namespace spb = ::cell::sim::v1;
using common::Call;
using ::testing::HasSubstr;

RobotSimOptions TestOptions() {
  const char* dir = std::getenv("CELL_SOURCE_DIR");
  const std::string root = dir != nullptr ? dir : ".";
  RobotSimOptions o;
  o.urdf_path = root + "/sim/assets/robot/humanoid.urdf";
  o.limits_path = root + "/sim/assets/robot/limits.yaml";
  o.cell_path = root + "/sim/assets/cell/cell.yaml";
  o.parts_dir = root + "/sim/assets/parts";
  o.randomization_path = root + "/sim/config/randomization.yaml";
  o.start_thread = false;  // the test steps the sim: nothing moves unless it says so
  o.randomize = false;
  o.default_parts = {};  // an empty bin: bad input needs no parts
  o.render_threads = 1;
  return o;
}

/// What must not change when a request is refused.
struct Still {
  std::vector<double> q;
  double gripper_width = 0;
  std::string odometry, truth_base, station, trajectory_id;
};

class RobotServiceTest : public ::testing::Test {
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

  RobotSim& sim() { return *handle_.sim(); }

  rpb::RobotState State() {
    auto state = Call(*robot_stub_, &rpb::Robot::Stub::GetJointState, {});
    EXPECT_TRUE(state.ok()) << state.status();
    return state.ok() ? *state : rpb::RobotState();
  }

  Still Capture() {
    const rpb::RobotState s = State();
    auto truth = Call(*sim_stub_, &spb::SimControl::Stub::GetGroundTruth, {});
    EXPECT_TRUE(truth.ok()) << truth.status();
    return {{s.joints().positions().begin(), s.joints().positions().end()},
            s.gripper().width(),
            s.x_world_base_odometry().SerializeAsString(),
            truth.ok() ? truth->x_world_base().SerializeAsString() : "",
            s.station_id(),
            s.trajectory_id()};
  }

  /// Nothing moved since `before` (the test did not step the sim, so the state is exactly
  /// equal), and nothing was started that would move it once the sim steps.
  void ExpectStill(const Still& before) {
    const Still after = Capture();
    EXPECT_EQ(after.q, before.q);
    EXPECT_EQ(after.gripper_width, before.gripper_width);
    EXPECT_EQ(after.odometry, before.odometry);
    EXPECT_EQ(after.truth_base, before.truth_base);
    EXPECT_EQ(after.station, before.station);
    EXPECT_EQ(after.trajectory_id, "");
    auto cancel = Call(*robot_stub_, &rpb::Robot::Stub::CancelTrajectory, {});
    ASSERT_TRUE(cancel.ok()) << cancel.status();
    EXPECT_FALSE(cancel->was_running()) << cancel->trajectory_id();
    EXPECT_FALSE(sim().Snapshot().moving);
  }

  /// A valid trajectory of the arm joints from the current state: 0.3 rad towards the middle
  /// of each joint's range in 1 s, through a point at 0.5 s, with velocities.
  rpb::ExecuteTrajectoryRequest ValidRequest() {
    auto info = Call(*robot_stub_, &rpb::Robot::Stub::GetRobotInfo, {});
    EXPECT_TRUE(info.ok()) << info.status();
    const rpb::RobotState state = State();
    rpb::ExecuteTrajectoryRequest request;
    request.set_trajectory_id("test-move");
    cpb::JointTrajectory* t = request.mutable_trajectory();
    for (const std::string& name : state.joints().names()) t->add_joint_names(name);
    for (double s : {0.0, 0.5, 1.0}) {
      cpb::JointTrajectoryPoint* p = t->add_points();
      p->set_time_from_start_s(s);
      for (int j = 0; j < state.joints().positions_size(); ++j) {
        const rpb::JointInfo& l = info->joints(j);
        const double q = state.joints().positions(j);
        const double d = q < (l.position_min() + l.position_max()) / 2 ? 0.3 : -0.3;
        p->add_positions(q + s * d);
        p->add_velocities(s == 0.5 ? 1.5 * d : 0.0);
      }
    }
    return request;
  }

  /// Sends the request and expects it refused before any progress, with `code` and every
  /// fragment in the message; then that nothing moved.
  void ExpectRefused(const rpb::ExecuteTrajectoryRequest& request, grpc::StatusCode code,
                     const std::vector<std::string>& fragments) {
    const Still before = Capture();
    grpc::ClientContext context;
    context.set_deadline(std::chrono::system_clock::now() + std::chrono::seconds(10));
    auto reader = robot_stub_->ExecuteTrajectory(&context, request);
    rpb::ExecuteTrajectoryProgress progress;
    int messages = 0;
    while (reader->Read(&progress)) ++messages;
    const grpc::Status status = reader->Finish();
    EXPECT_EQ(messages, 0);
    EXPECT_EQ(status.error_code(), code) << status.error_message();
    for (const std::string& f : fragments) EXPECT_THAT(status.error_message(), HasSubstr(f));
    ExpectStill(before);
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

using Mutation = std::function<void(rpb::ExecuteTrajectoryRequest&)>;

cpb::JointTrajectoryPoint& Point(rpb::ExecuteTrajectoryRequest& r, int i) {
  return *r.mutable_trajectory()->mutable_points(i);
}

TEST_F(RobotServiceTest, TheValidTrajectoryOfTheBadInputTestsIsAcceptedAndStreamsToTheEnd) {
  rpb::ExecuteTrajectoryRequest request = ValidRequest();
  std::atomic<bool> done{false};
  std::thread stepper([&] {
    while (!done) {
      sim().AdvanceForTest(0.01);
      std::this_thread::yield();  // let the handler take the sim's lock
    }
  });
  grpc::ClientContext context;
  context.set_deadline(std::chrono::system_clock::now() + std::chrono::seconds(60));
  auto reader = robot_stub_->ExecuteTrajectory(&context, request);
  rpb::ExecuteTrajectoryProgress progress, last;
  int messages = 0;
  while (reader->Read(&progress)) {
    ++messages;
    last = progress;
  }
  const grpc::Status status = reader->Finish();
  done = true;
  stepper.join();
  ASSERT_TRUE(status.ok()) << status.error_message();
  EXPECT_GE(messages, 1);
  EXPECT_TRUE(last.done());
  // How well the arm tracked is the core's to test; the adapter reports the outcome it got.
  EXPECT_NE(last.outcome(), rpb::EXECUTION_OUTCOME_UNSPECIFIED) << last.message();
  EXPECT_EQ(last.trajectory_id(), "test-move");
  EXPECT_EQ(std::vector<std::string>(last.actual().names().begin(), last.actual().names().end()),
            std::vector<std::string>(request.trajectory().joint_names().begin(),
                                     request.trajectory().joint_names().end()));
  EXPECT_EQ(last.joint_error_size(), 8);
  EXPECT_GT(last.actual().stamp().robot_time_s(), 0.0);
  EXPECT_EQ(State().trajectory_id(), "");  // ended
}

TEST_F(RobotServiceTest, ACancelledExecuteCallCancelsItsTrajectory) {
  grpc::ClientContext context;
  context.set_deadline(std::chrono::system_clock::now() + std::chrono::seconds(30));
  auto reader = robot_stub_->ExecuteTrajectory(&context, ValidRequest());
  // The sim does not step, so the trajectory waits at t = 0 until the call is cancelled.
  const auto give_up = std::chrono::steady_clock::now() + std::chrono::seconds(10);
  while (State().trajectory_id() != "test-move" && std::chrono::steady_clock::now() < give_up) {
  }
  ASSERT_EQ(State().trajectory_id(), "test-move");
  context.TryCancel();
  rpb::ExecuteTrajectoryProgress progress;
  while (reader->Read(&progress)) {
  }
  EXPECT_EQ(reader->Finish().error_code(), grpc::StatusCode::CANCELLED);
  // The handler asked the core to stop the arm: the next control period ends the trajectory.
  auto ended = [this]() -> std::optional<ExecutionProgress> {
    auto p = sim().WaitProgress("test-move", std::numeric_limits<uint64_t>::max(),
                                [] { return true; });  // a look, no wait
    return p.ok() ? *p : std::nullopt;
  };
  // The handler notices the cancellation on its own thread (wall clock): step the sim and give
  // it time, up to 10 s.
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(10);
  while (!ended().has_value() && std::chrono::steady_clock::now() < deadline) {
    sim().AdvanceForTest(0.002);
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
  ASSERT_TRUE(ended().has_value());
  EXPECT_TRUE(ended()->done);
  EXPECT_EQ(ended()->outcome, ExecutionOutcome::kCancelled);
}

TEST_F(RobotServiceTest, NanAndInfiniteValuesAreRefusedNamingTheElement) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double inf = std::numeric_limits<double>::infinity();
  const std::vector<std::tuple<Mutation, std::vector<std::string>>> cases = {
      {[&](auto& r) { Point(r, 1).set_positions(2, nan); },
       {"trajectory.points[1].positions[2]", "not finite"}},
      {[&](auto& r) { Point(r, 1).set_velocities(3, inf); },
       {"trajectory.points[1].velocities[3]", "not finite"}},
      {[&](auto& r) { Point(r, 2).set_time_from_start_s(nan); },
       {"trajectory.points[2].time_from_start", "finite"}},
  };
  for (const auto& [mutate, fragments] : cases) {
    SCOPED_TRACE(fragments.front());
    rpb::ExecuteTrajectoryRequest request = ValidRequest();
    mutate(request);
    ExpectRefused(request, grpc::StatusCode::INVALID_ARGUMENT, fragments);
  }
}

TEST_F(RobotServiceTest, WrongJointCountsAreRefusedNamingTheArray) {
  const std::vector<std::tuple<Mutation, std::vector<std::string>>> cases = {
      {[](auto& r) { Point(r, 2).mutable_positions()->RemoveLast(); },
       {"trajectory.points[2].positions has 7 values, expected 8"}},
      {[](auto& r) { Point(r, 1).add_velocities(0.0); },
       {"trajectory.points[1].velocities has 9 values, expected 8"}},
      {[](auto& r) { r.mutable_trajectory()->mutable_joint_names()->RemoveLast(); },
       {"trajectory.points[0].positions has 8 values, expected 7"}},
      {[](auto& r) { r.mutable_trajectory()->clear_points(); }, {"trajectory.points is empty"}},
  };
  for (const auto& [mutate, fragments] : cases) {
    SCOPED_TRACE(fragments.front());
    rpb::ExecuteTrajectoryRequest request = ValidRequest();
    mutate(request);
    ExpectRefused(request, grpc::StatusCode::INVALID_ARGUMENT, fragments);
  }
}

TEST_F(RobotServiceTest, UnknownDuplicateAndGripperJointNamesAreRefused) {
  const std::vector<std::tuple<Mutation, std::vector<std::string>>> cases = {
      {[](auto& r) { r.mutable_trajectory()->set_joint_names(3, "elbow_joint"); },
       {"trajectory.joint_names[3] 'elbow_joint'", "not an actuated joint", "arm_joint_1"}},
      {[](auto& r) { r.mutable_trajectory()->set_joint_names(5, "arm_joint_1"); },
       {"trajectory.joint_names[5] 'arm_joint_1' appears twice"}},
      {[](auto& r) {
         r.mutable_trajectory()->set_joint_names(7, "finger_left");
         for (auto& p : *r.mutable_trajectory()->mutable_points()) {
           p.set_positions(7, 0.045);
           p.set_velocities(7, 0.0);
         }
       },
       {"trajectory.joint_names[7] 'finger_left'", "Gripper"}},
  };
  for (const auto& [mutate, fragments] : cases) {
    SCOPED_TRACE(fragments.front());
    rpb::ExecuteTrajectoryRequest request = ValidRequest();
    mutate(request);
    ExpectRefused(request, grpc::StatusCode::INVALID_ARGUMENT, fragments);
  }
}

TEST_F(RobotServiceTest, PositionsSpeedsAndAccelerationsOutsideTheLimitsAreRefused) {
  const std::vector<std::tuple<Mutation, std::vector<std::string>>> cases = {
      {[](auto& r) { Point(r, 1).set_positions(4, -0.5); },
       {"trajectory.points[1].positions[4] (arm_joint_4) = -0.5 outside [0, 2.4]"}},
      {[](auto& r) { Point(r, 2).set_positions(0, 2.6); },
       {"trajectory.points[2].positions[0] (waist_yaw) = 2.6 outside [-2.5, 2.5]"}},
      {[](auto& r) { Point(r, 1).set_velocities(0, 2.0); },
       {"trajectory.points[1].velocities[0] (waist_yaw) = 2", "exceeds the limit 1.5"}},
      {[](auto& r) {
         for (int j = 0; j < 8; ++j) Point(r, 1).add_accelerations(j == 1 ? 9.0 : 0.0);
       },
       {"trajectory.points[1].accelerations[1] (arm_joint_1) = 9", "exceeds the limit 8"}},
      {[](auto& r) { r.set_speed_scaling(1.5); }, {"speed_scaling = 1.5", "(0, 1]"}},
  };
  for (const auto& [mutate, fragments] : cases) {
    SCOPED_TRACE(fragments.front());
    rpb::ExecuteTrajectoryRequest request = ValidRequest();
    mutate(request);
    ExpectRefused(request, grpc::StatusCode::INVALID_ARGUMENT, fragments);
  }
}

TEST_F(RobotServiceTest, NonIncreasingTimeStampsAreRefused) {
  const std::vector<std::tuple<Mutation, std::vector<std::string>>> cases = {
      {[](auto& r) { Point(r, 2).set_time_from_start_s(0.5); },
       {"trajectory.points[2].time_from_start = 0.5 s is not after the previous point's 0.5 s"}},
      {[](auto& r) { Point(r, 2).set_time_from_start_s(0.25); },
       {"trajectory.points[2].time_from_start = 0.25 s is not after"}},
      {[](auto& r) { Point(r, 0).set_time_from_start_s(-0.1); },
       {"trajectory.points[0].time_from_start = -0.1 s must be finite and >= 0"}},
  };
  for (const auto& [mutate, fragments] : cases) {
    SCOPED_TRACE(fragments.front());
    rpb::ExecuteTrajectoryRequest request = ValidRequest();
    mutate(request);
    ExpectRefused(request, grpc::StatusCode::INVALID_ARGUMENT, fragments);
  }
}

TEST_F(RobotServiceTest, AFirstPointAwayFromTheArmIsAFailedPrecondition) {
  rpb::ExecuteTrajectoryRequest request = ValidRequest();
  Point(request, 0).set_positions(1, Point(request, 0).positions(1) + 0.2);
  ExpectRefused(request, grpc::StatusCode::FAILED_PRECONDITION,
                {"trajectory.points[0].positions[1] (arm_joint_1)", "start tolerance"});
}

TEST_F(RobotServiceTest, WalkToAnUnknownStationIsNotFoundNamingStationId) {
  const Still before = Capture();
  rpb::WalkRequest request;
  request.set_station_id("nowhere");
  auto reply = Call(*robot_stub_, &rpb::Robot::Stub::Walk, request);
  ASSERT_EQ(reply.status().code(), absl::StatusCode::kNotFound) << reply.status();
  EXPECT_THAT(reply.status().message(), HasSubstr("station_id 'nowhere'"));
  EXPECT_THAT(reply.status().message(), HasSubstr("bin"));  // lists the known stations
  ExpectStill(before);

  request.set_station_id("cnc");
  request.set_speed_scaling(2.0);
  reply = Call(*robot_stub_, &rpb::Robot::Stub::Walk, request);
  ASSERT_EQ(reply.status().code(), absl::StatusCode::kInvalidArgument) << reply.status();
  EXPECT_THAT(reply.status().message(), HasSubstr("speed_scaling = 2"));
  ExpectStill(before);
}

TEST_F(RobotServiceTest, GripperWithoutAnActionIsRefusedAndTheFingersStay) {
  const Still before = Capture();
  rpb::GripperRequest request;
  request.set_width(0.02);
  request.set_speed(0.05);
  request.set_force(50);
  auto reply = Call(*robot_stub_, &rpb::Robot::Stub::Gripper, request);
  ASSERT_EQ(reply.status().code(), absl::StatusCode::kInvalidArgument) << reply.status();
  EXPECT_THAT(reply.status().message(), HasSubstr("action = GRIPPER_ACTION_UNSPECIFIED"));
  ExpectStill(before);
}

TEST_F(RobotServiceTest, RobotInfoDescribesTheArmGripperStationsAndCamera) {
  auto info = Call(*robot_stub_, &rpb::Robot::Stub::GetRobotInfo, {});
  ASSERT_TRUE(info.ok()) << info.status();
  ASSERT_EQ(info->joints_size(), 8);
  EXPECT_EQ(info->joints(0).name(), "waist_yaw");
  EXPECT_EQ(info->joints(7).name(), "arm_joint_7");
  EXPECT_GT(info->joints(1).acceleration_max(), 0);
  EXPECT_NEAR(info->gripper().width_max(), 0.09, 1e-12);
  EXPECT_EQ(info->safe_pose_positions_size(), 8);
  EXPECT_EQ(info->model_digest().size(), 64u);
  ASSERT_EQ(info->cameras_size(), 1);
  EXPECT_EQ(info->cameras(0).camera_id(), "wrist");
  EXPECT_EQ(info->cameras(0).mount_frame(), "flange");
  EXPECT_EQ(info->cameras(0).intrinsics().width(), 640u);
  EXPECT_TRUE(info->simulated());
  bool bin = false;
  for (const auto& s : info->stations()) bin |= s.station_id() == "bin";
  EXPECT_TRUE(bin);
}

TEST_F(RobotServiceTest, DepthComesAsFloatMetresOrMillimetresWithTheScaleStated) {
  rpb::CaptureRgbdRequest request;
  request.set_camera_id("wrist");
  request.set_depth_encoding(cpb::IMAGE_ENCODING_DEPTH_U16_MM);
  auto mm = Call(*robot_stub_, &rpb::Robot::Stub::CaptureRgbd, request);
  ASSERT_TRUE(mm.ok()) << mm.status();
  const cpb::Image& depth = mm->frame().depth();
  EXPECT_EQ(depth.encoding(), cpb::IMAGE_ENCODING_DEPTH_U16_MM);
  EXPECT_EQ(depth.depth_scale(), 0.001);
  EXPECT_EQ(depth.data().size(), 2u * depth.width() * depth.height());
  EXPECT_EQ(mm->frame().color().data().size(), 3u * 640 * 480);
  EXPECT_EQ(mm->frame().intrinsics().distortion_coeffs_size(), 5);

  request.clear_depth_encoding();
  request.set_depth_only(true);
  auto m = Call(*robot_stub_, &rpb::Robot::Stub::CaptureRgbd, request);
  ASSERT_TRUE(m.ok()) << m.status();
  EXPECT_EQ(m->frame().depth().encoding(), cpb::IMAGE_ENCODING_DEPTH_F32_M);
  EXPECT_EQ(m->frame().depth().data().size(), 4u * 640 * 480);
  EXPECT_EQ(m->frame().color().width(), 0u);
  EXPECT_GT(m->frame().frame_id(), mm->frame().frame_id());

  request.set_depth_encoding(cpb::IMAGE_ENCODING_RGB8);
  auto bad = Call(*robot_stub_, &rpb::Robot::Stub::CaptureRgbd, request);
  EXPECT_EQ(bad.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_THAT(bad.status().message(), HasSubstr("depth_encoding = IMAGE_ENCODING_RGB8"));
  request.set_camera_id("head");
  bad = Call(*robot_stub_, &rpb::Robot::Stub::CaptureRgbd, request);
  EXPECT_EQ(bad.status().code(), absl::StatusCode::kNotFound);
  EXPECT_THAT(bad.status().message(), HasSubstr("camera_id 'head'"));
}

TEST_F(RobotServiceTest, ASecondHeartbeatStreamIsRefusedAndDisarmEndsSupervision) {
  grpc::ClientContext first_context;
  first_context.set_deadline(std::chrono::system_clock::now() + std::chrono::seconds(10));
  auto first = robot_stub_->Heartbeat(&first_context);
  rpb::HeartbeatRequest beat;
  beat.set_client_id("supervisor");
  beat.set_sequence(1);
  ASSERT_TRUE(first->Write(beat));
  rpb::HeartbeatResponse response;
  ASSERT_TRUE(first->Read(&response));
  EXPECT_EQ(response.sequence(), 1u);
  EXPECT_EQ(response.watchdog(), rpb::WATCHDOG_STATE_ARMED);
  EXPECT_TRUE(sim().watchdog_armed());

  grpc::ClientContext second_context;
  second_context.set_deadline(std::chrono::system_clock::now() + std::chrono::seconds(10));
  auto second = robot_stub_->Heartbeat(&second_context);
  second->Write(beat);
  EXPECT_FALSE(second->Read(&response));
  const grpc::Status refused = second->Finish();
  EXPECT_EQ(refused.error_code(), grpc::StatusCode::FAILED_PRECONDITION);
  EXPECT_THAT(refused.error_message(), HasSubstr("another heartbeat stream is open"));

  beat.set_sequence(2);
  beat.set_disarm(true);
  ASSERT_TRUE(first->Write(beat));
  ASSERT_TRUE(first->Read(&response));
  EXPECT_EQ(response.watchdog(), rpb::WATCHDOG_STATE_DISARMED);
  first->WritesDone();
  EXPECT_TRUE(first->Finish().ok());
  EXPECT_FALSE(sim().watchdog_armed());
}

TEST_F(RobotServiceTest, SimControlRefusesMismatchedFaultsAndUnknownNames) {
  spb::InjectFaultRequest fault;
  fault.set_type(spb::FAULT_TYPE_JOINT_OVERHEAT);
  fault.mutable_camera_dropout()->set_camera_id("wrist");
  auto reply = Call(*sim_stub_, &spb::SimControl::Stub::InjectFault, fault);
  EXPECT_EQ(reply.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_THAT(reply.status().message(), HasSubstr("camera_dropout does not match type"));
  fault.mutable_joint_overheat()->set_joint_name("elbow");
  fault.mutable_joint_overheat()->set_temperature_degc(80);
  reply = Call(*sim_stub_, &spb::SimControl::Stub::InjectFault, fault);
  EXPECT_EQ(reply.status().code(), absl::StatusCode::kNotFound);
  EXPECT_THAT(reply.status().message(), HasSubstr("joint_name 'elbow'"));
  fault.clear_type();
  reply = Call(*sim_stub_, &spb::SimControl::Stub::InjectFault, fault);
  EXPECT_EQ(reply.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_THAT(reply.status().message(), HasSubstr("type = FAULT_TYPE_UNSPECIFIED"));

  spb::ResetRequest reset;
  reset.mutable_randomization()->set_preset(spb::RANDOMIZATION_PRESET_NONE);
  reset.set_start_station_id("kitchen");
  auto reset_reply = Call(*sim_stub_, &spb::SimControl::Stub::Reset, reset);
  EXPECT_EQ(reset_reply.status().code(), absl::StatusCode::kNotFound);
  EXPECT_THAT(reset_reply.status().message(), HasSubstr("start_station_id 'kitchen'"));

  rpb::SetDynamicsModelRequest dynamics;
  dynamics.mutable_model()->set_model_id("7");
  dynamics.mutable_model()->add_joints()->set_joint_name("arm_joint_2");
  dynamics.mutable_model()->add_joints()->set_joint_name("arm_joint_2");
  auto dyn = Call(*robot_stub_, &rpb::Robot::Stub::SetDynamicsModel, dynamics);
  EXPECT_EQ(dyn.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_THAT(dyn.status().message(), HasSubstr("model.joints[1].joint_name 'arm_joint_2'"));
  EXPECT_EQ(State().dynamics_model_id(), "");
}

}  // namespace
}  // namespace cell::sim
