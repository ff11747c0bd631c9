// The Supervisor service through a loopback channel over the real supervisor core and a
// scripted cell (core/test/scripted_port.h): bad requests refused with the field named and
// nothing moved, a run of cycles driven and watched through the API, the metrics it exports,
// and UNIMPLEMENTED for what is not built.
#include <memory>
#include <sstream>
#include <thread>

#include "cell/supervisor/v1/supervisor.grpc.pb.h"
#include "gmock/gmock.h"
#include "grpcpp/grpcpp.h"
#include "gtest/gtest.h"
#include "prometheus/text_serializer.h"
#include "services/supervisor/core/test/scripted_port.h"
#include "services/supervisor/grpc/supervisor_service.h"

namespace cell::supervisor {
namespace {

using ::testing::HasSubstr;
namespace pb = cell::supervisor::v1;

class SupervisorGrpcTest : public ::testing::Test {
 protected:
  void SetUp() override {
    SupervisorConfig config;
    config.safety_poll = absl::Milliseconds(5);
    config.health_poll = absl::Milliseconds(20);
    core_ = std::make_unique<Supervisor>(config, &port_);
    registry_ = std::make_shared<prometheus::Registry>();
    service_ = std::make_unique<SupervisorService>(*core_, *registry_);
    grpc::ServerBuilder builder;
    int port = 0;
    builder.AddListeningPort("127.0.0.1:0", grpc::InsecureServerCredentials(), &port);
    builder.RegisterService(service_.get());
    server_ = builder.BuildAndStart();
    ASSERT_NE(server_, nullptr);
    stub_ = pb::Supervisor::NewStub(
        grpc::CreateChannel(absl::StrCat("127.0.0.1:", port), grpc::InsecureChannelCredentials()));
  }
  void TearDown() override {
    service_->Shutdown();
    server_->Shutdown(std::chrono::system_clock::now() + std::chrono::seconds(2));
  }

  grpc::Status Command(pb::PackmlCommand c, const std::string& user,
                       pb::SendCommandResponse* out = nullptr) {
    grpc::ClientContext ctx;
    pb::SendCommandRequest r;
    r.set_command(c);
    r.set_user(user);
    pb::SendCommandResponse response;
    const grpc::Status st = stub_->SendCommand(&ctx, r, &response);
    if (out != nullptr) *out = response;
    return st;
  }
  pb::CellStatus Status() {
    grpc::ClientContext ctx;
    pb::GetStatusResponse r;
    EXPECT_TRUE(stub_->GetStatus(&ctx, pb::GetStatusRequest(), &r).ok());
    return r.status();
  }
  std::string Metrics() {
    std::ostringstream out;
    prometheus::TextSerializer().Serialize(out, registry_->Collect());
    return out.str();
  }

  testing::ScriptedPort port_;
  std::unique_ptr<Supervisor> core_;
  std::shared_ptr<prometheus::Registry> registry_;
  std::unique_ptr<SupervisorService> service_;
  std::unique_ptr<grpc::Server> server_;
  std::unique_ptr<pb::Supervisor::Stub> stub_;
};

TEST_F(SupervisorGrpcTest, BadRequestsNameTheFieldAndMoveNothing) {
  grpc::Status st = Command(pb::PACKML_COMMAND_UNSPECIFIED, "test:alice");
  EXPECT_EQ(st.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_THAT(st.error_message(), HasSubstr("command"));
  st = Command(static_cast<pb::PackmlCommand>(77), "test:alice");
  EXPECT_EQ(st.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_THAT(st.error_message(), HasSubstr("77"));
  st = Command(pb::PACKML_COMMAND_RESET, "");
  EXPECT_EQ(st.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_THAT(st.error_message(), HasSubstr("user"));
  st = Command(pb::PACKML_COMMAND_START, "test:alice");
  EXPECT_EQ(st.error_code(), grpc::StatusCode::FAILED_PRECONDITION);
  EXPECT_THAT(st.error_message(), HasSubstr("STOPPED"));
  {
    grpc::ClientContext ctx;
    pb::SetModeRequest r;
    pb::SetModeResponse out;
    st = stub_->SetMode(&ctx, r, &out);
    EXPECT_EQ(st.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
    EXPECT_THAT(st.error_message(), HasSubstr("mode"));
  }
  {
    grpc::ClientContext ctx;
    pb::WatchEventsRequest r;
    r.add_kinds(pb::EVENT_KIND_ALARM);
    r.add_kinds(pb::EVENT_KIND_UNSPECIFIED);
    auto reader = stub_->WatchEvents(&ctx, r);
    pb::Event e;
    EXPECT_FALSE(reader->Read(&e));
    st = reader->Finish();
    EXPECT_EQ(st.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
    EXPECT_THAT(st.error_message(), HasSubstr("kinds[1]"));
  }
  {
    grpc::ClientContext ctx;
    pb::AcknowledgeAlarmRequest r;
    r.set_alarm_id("a-424242");
    r.set_user("test:alice");
    pb::AcknowledgeAlarmResponse out;
    st = stub_->AcknowledgeAlarm(&ctx, r, &out);
    EXPECT_EQ(st.error_code(), grpc::StatusCode::NOT_FOUND);
    EXPECT_THAT(st.error_message(), HasSubstr("a-424242"));
  }
  {
    grpc::ClientContext ctx;
    pb::RunCyclesRequest r;
    r.set_cycles(3);
    pb::RunCyclesResponse out;
    st = stub_->RunCycles(&ctx, r, &out);
    EXPECT_EQ(st.error_code(), grpc::StatusCode::FAILED_PRECONDITION);
    EXPECT_THAT(st.error_message(), HasSubstr("IDLE"));
  }
  EXPECT_EQ(Status().state(), pb::PACKML_STATE_STOPPED);
  EXPECT_TRUE(port_.Calls().empty()) << "nothing moved";
}

TEST_F(SupervisorGrpcTest, ARunDrivenAndWatchedThroughTheApi) {
  // A watcher from the start: a status snapshot first, then state changes and cycle results.
  grpc::ClientContext watch;
  pb::WatchEventsRequest w;
  w.set_send_status_first(true);
  w.add_kinds(pb::EVENT_KIND_STATE_CHANGED);
  w.add_kinds(pb::EVENT_KIND_CYCLE_RESULT);
  auto reader = stub_->WatchEvents(&watch, w);
  pb::Event first;
  ASSERT_TRUE(reader->Read(&first));
  ASSERT_TRUE(first.has_status());
  EXPECT_EQ(first.status().state(), pb::PACKML_STATE_STOPPED);

  pb::SendCommandResponse reset;
  ASSERT_TRUE(Command(pb::PACKML_COMMAND_RESET, "test:alice", &reset).ok());
  EXPECT_EQ(reset.previous_state(), pb::PACKML_STATE_STOPPED);
  EXPECT_EQ(reset.state(), pb::PACKML_STATE_RESETTING);
  std::vector<pb::Event> seen;
  auto read_until = [&](pb::PackmlState state) {
    pb::Event e;
    while (reader->Read(&e)) {
      seen.push_back(e);
      if (e.has_state_changed() && e.state_changed().state() == state) return true;
    }
    return false;
  };
  ASSERT_TRUE(read_until(pb::PACKML_STATE_IDLE));
  {
    grpc::ClientContext ctx;
    pb::RunCyclesRequest r;
    r.set_cycles(2);
    r.set_user("test:alice");
    pb::RunCyclesResponse out;
    ASSERT_TRUE(stub_->RunCycles(&ctx, r, &out).ok());
    EXPECT_EQ(out.run_id(), "run-0001");
  }
  ASSERT_TRUE(read_until(pb::PACKML_STATE_COMPLETE));
  watch.TryCancel();
  (void)reader->Finish();

  int cycles = 0;
  for (const pb::Event& e : seen) {
    EXPECT_TRUE(e.has_state_changed() || e.has_cycle_result()) << e.DebugString();
    if (e.has_cycle_result()) {
      ++cycles;
      EXPECT_EQ(e.cycle_result().result(), pb::CYCLE_RESULT_KIND_SUCCEEDED);
      EXPECT_GT(e.cycle_result().duration_s(), 0.0);
    }
  }
  EXPECT_EQ(cycles, 2);
  const pb::CellStatus s = Status();
  EXPECT_EQ(s.state(), pb::PACKML_STATE_COMPLETE);
  EXPECT_EQ(s.counters().cycles_succeeded(), 2u);
  EXPECT_EQ(s.counters().parts_processed(), 2u);
  EXPECT_EQ(s.parts().parts_lost(), 0u);
  EXPECT_EQ(s.run().cycles_done(), 2u);
  bool bin_counted = false;
  for (const pb::LocationCount& c : s.parts().counts()) {
    if (c.location() == common::v1::PART_LOCATION_BIN) bin_counted = c.count() == 18;
  }
  EXPECT_TRUE(bin_counted);

  // The metrics thread catches up with the events.
  std::string text;
  for (int i = 0; i < 100; ++i) {
    text = Metrics();
    if (text.find("cell_cycles_total{result=\"succeeded\"} 2") != std::string::npos &&
        text.find("cell_packml_state 17") != std::string::npos) {
      break;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  EXPECT_THAT(text, HasSubstr("cell_cycles_total{result=\"succeeded\"} 2"));
  EXPECT_THAT(text, HasSubstr("cell_packml_state 17"));
  EXPECT_THAT(text, HasSubstr("cell_cycle_duration_seconds_count{part_type=\"bracket\"} 2"));
  EXPECT_THAT(text, HasSubstr("cell_picks_total{reason=\"none\",result=\"succeeded\"} 2"));
  EXPECT_THAT(text, HasSubstr("cell_cycle_compute_seconds_count{stage=\"plan_pick\"} 2"));
  EXPECT_THAT(text, HasSubstr("cell_parts{location=\"bin\"} 18"));
}

TEST_F(SupervisorGrpcTest, WhatIsNotBuiltAnswersUnimplementedNamingIt) {
  grpc::ClientContext ctx;
  pb::ValidateTaskPlanRequest r;
  r.set_plan_json("{}");
  pb::ValidateTaskPlanResponse out;
  const grpc::Status st = stub_->ValidateTaskPlan(&ctx, r, &out);
  EXPECT_EQ(st.error_code(), grpc::StatusCode::UNIMPLEMENTED);
  EXPECT_THAT(st.error_message(), HasSubstr("task plans"));
}

}  // namespace
}  // namespace cell::supervisor
