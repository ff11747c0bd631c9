#include "services/common/grpc/metrics.h"

#include "gmock/gmock.h"
#include "gtest/gtest.h"
#include "prometheus/text_serializer.h"
#include "services/common/core/logging.h"
#include "services/common/grpc/client.h"
#include "services/common/grpc/server.h"

namespace cell::common {
namespace {

using ::testing::HasSubstr;

std::string Scrape(prometheus::Registry& registry) {
  prometheus::TextSerializer serializer;
  return serializer.Serialize(registry.Collect());
}

TEST(MetricsTest, InterceptorCountsEveryCallByMethodAndCode) {
  ASSERT_TRUE(SetupLogging("test", "warn", "text").ok());
  auto registry = std::make_shared<prometheus::Registry>();
  ServerMetrics metrics(registry);
  ProcessInfo info;
  auto server = CellServer::Start("127.0.0.1:0", {}, &metrics, &info);
  ASSERT_TRUE(server.ok()) << server.status();
  auto stub = cell::admin::v1::Admin::NewStub(MakeChannel((*server)->address()));
  ASSERT_TRUE(Call(*stub, &cell::admin::v1::Admin::Stub::GetInfo, {}).ok());
  ASSERT_TRUE(Call(*stub, &cell::admin::v1::Admin::Stub::GetInfo, {}).ok());
  cell::admin::v1::SetLogLevelRequest bad;
  bad.set_level("nope");
  ASSERT_FALSE(Call(*stub, &cell::admin::v1::Admin::Stub::SetLogLevel, bad).ok());

  const std::string text = Scrape(*registry);
  EXPECT_THAT(text, HasSubstr("grpc_server_handled_total{code=\"OK\",method=\"/cell.admin.v1."
                              "Admin/GetInfo\"} 2"));
  EXPECT_THAT(text, HasSubstr("grpc_server_handled_total{code=\"INVALID_ARGUMENT\",method=\"/"
                              "cell.admin.v1.Admin/SetLogLevel\"} 1"));
  EXPECT_THAT(text, HasSubstr("grpc_server_handling_seconds_count{method=\"/cell.admin.v1."
                              "Admin/GetInfo\"} 2"));
}

TEST(MetricsTest, ExposerBindsAFreePortAndReportsIt) {
  auto registry = std::make_shared<prometheus::Registry>();
  std::string bound;
  auto exposer = StartExposer("127.0.0.1:0", registry, &bound);
  ASSERT_TRUE(exposer.ok()) << exposer.status();
  EXPECT_THAT(bound, HasSubstr("127.0.0.1:"));
  EXPECT_NE(bound, "127.0.0.1:0");
  // The same port again cannot be bound: a clear UNAVAILABLE, not a crash.
  std::string again;
  auto second = StartExposer(bound, registry, &again);
  EXPECT_EQ(second.status().code(), absl::StatusCode::kUnavailable);
}

TEST(MetricsTest, StatusCodeNames) {
  EXPECT_STREQ(StatusCodeName(0), "OK");
  EXPECT_STREQ(StatusCodeName(3), "INVALID_ARGUMENT");
  EXPECT_STREQ(StatusCodeName(12), "UNIMPLEMENTED");
  EXPECT_STREQ(StatusCodeName(16), "UNAUTHENTICATED");
  EXPECT_STREQ(StatusCodeName(99), "UNKNOWN");
}

}  // namespace
}  // namespace cell::common
