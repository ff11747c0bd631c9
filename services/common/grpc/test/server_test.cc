// The common server through a real loopback channel: health, Admin, status mapping, deadlines.
#include "services/common/grpc/server.h"

#include "gmock/gmock.h"
#include "grpc/health/v1/health.grpc.pb.h"
#include "gtest/gtest.h"
#include "services/common/core/logging.h"
#include "services/common/grpc/client.h"

namespace cell::common {
namespace {

using ::grpc::health::v1::Health;
using ::grpc::health::v1::HealthCheckRequest;
using ::grpc::health::v1::HealthCheckResponse;
using ::testing::HasSubstr;

class ServerTest : public ::testing::Test {
 protected:
  void SetUp() override {
    ASSERT_TRUE(SetupLogging("test", "warn", "text").ok());
    info_.service = "test-service";
    auto server = CellServer::Start("127.0.0.1:0", {}, &metrics_, &info_);
    ASSERT_TRUE(server.ok()) << server.status();
    server_ = std::move(*server);
    channel_ = MakeChannel(server_->address());
  }

  HealthCheckResponse::ServingStatus HealthOf(const std::string& service) {
    auto stub = Health::NewStub(channel_);
    HealthCheckRequest request;
    request.set_service(service);
    auto response = Call(*stub, &Health::Stub::Check, request);
    EXPECT_TRUE(response.ok()) << response.status();
    return response.ok() ? response->status() : HealthCheckResponse::UNKNOWN;
  }

  ServerMetrics metrics_{std::make_shared<prometheus::Registry>()};
  ProcessInfo info_;
  std::unique_ptr<CellServer> server_;
  std::shared_ptr<grpc::Channel> channel_;
};

TEST_F(ServerTest, HealthIsNotServingUntilLoadedThenServing) {
  EXPECT_EQ(HealthOf(""), HealthCheckResponse::NOT_SERVING);
  EXPECT_EQ(HealthOf("cell.admin.v1.Admin"), HealthCheckResponse::NOT_SERVING);
  server_->SetServing(true);
  EXPECT_EQ(HealthOf(""), HealthCheckResponse::SERVING);
  EXPECT_EQ(HealthOf("cell.admin.v1.Admin"), HealthCheckResponse::SERVING);
}

TEST_F(ServerTest, GetInfoReportsTheBoundAddress) {
  auto stub = cell::admin::v1::Admin::NewStub(channel_);
  auto info = Call(*stub, &cell::admin::v1::Admin::Stub::GetInfo, {});
  ASSERT_TRUE(info.ok()) << info.status();
  EXPECT_EQ(info->service(), "test-service");
  EXPECT_EQ(info->grpc_address(), server_->address());
  EXPECT_NE(info->grpc_address(), "127.0.0.1:0");
  EXPECT_EQ(info->health(), "NOT_SERVING");
  EXPECT_GT(info->pid(), 0);
}

TEST_F(ServerTest, SetLogLevelRejectsAMalformedLevelNamingTheFieldAndChangesNothing) {
  auto stub = cell::admin::v1::Admin::NewStub(channel_);
  cell::admin::v1::SetLogLevelRequest request;
  request.set_level("loud");
  auto reply = Call(*stub, &cell::admin::v1::Admin::Stub::SetLogLevel, request);
  ASSERT_EQ(reply.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_THAT(reply.status().message(), HasSubstr("level"));
  EXPECT_THAT(reply.status().message(), HasSubstr("'loud'"));
  EXPECT_EQ(spdlog::default_logger()->level(), spdlog::level::warn);

  request.set_level("error");
  reply = Call(*stub, &cell::admin::v1::Admin::Stub::SetLogLevel, request);
  ASSERT_TRUE(reply.ok()) << reply.status();
  EXPECT_EQ(reply->previous_level(), "warn");
  EXPECT_EQ(spdlog::default_logger()->level(), spdlog::level::err);
}

TEST_F(ServerTest, ShutdownTurnsHealthOffAndRefusesCalls) {
  server_->SetServing(true);
  server_->Shutdown(std::chrono::system_clock::now() + std::chrono::seconds(1));
  EXPECT_FALSE(info_.serving.load());
  auto stub = cell::admin::v1::Admin::NewStub(channel_);
  auto info = Call(*stub, &cell::admin::v1::Admin::Stub::GetInfo, {},
                   {.timeout = std::chrono::milliseconds(500)});
  EXPECT_FALSE(info.ok());
}

TEST(ClientTest, EveryCallCarriesItsDeadline) {
  // Nothing listens on a port we just saw free; with wait_for_ready the call can only end by
  // its deadline.
  auto channel = MakeChannel("127.0.0.1:1");
  auto stub = cell::admin::v1::Admin::NewStub(channel);
  auto info = Call(*stub, &cell::admin::v1::Admin::Stub::GetInfo, {},
                   {.timeout = std::chrono::milliseconds(200), .wait_for_ready = true});
  EXPECT_EQ(info.status().code(), absl::StatusCode::kDeadlineExceeded);
}

TEST(StatusTest, CodesAndMessagesMapBothWays) {
  const absl::Status s = absl::FailedPreconditionError("cell is held");
  const grpc::Status g = ToGrpcStatus(s);
  EXPECT_EQ(g.error_code(), grpc::StatusCode::FAILED_PRECONDITION);
  EXPECT_EQ(g.error_message(), "cell is held");
  EXPECT_EQ(FromGrpcStatus(g), s);
  EXPECT_TRUE(ToGrpcStatus(absl::OkStatus()).ok());
}

}  // namespace
}  // namespace cell::common
