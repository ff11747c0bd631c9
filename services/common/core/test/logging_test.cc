#include "services/common/core/logging.h"

#include "gmock/gmock.h"
#include "gtest/gtest.h"

namespace cell::common {
namespace {

TEST(LoggingTest, ParsesEveryLevelAndRejectsOthersByValue) {
  for (const char* name : {"trace", "debug", "info", "warn", "error", "critical", "off"}) {
    auto level = ParseLogLevel(name);
    ASSERT_TRUE(level.ok()) << name;
    EXPECT_EQ(LogLevelName(*level), name);
  }
  auto bad = ParseLogLevel("loud");
  EXPECT_EQ(bad.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_THAT(bad.status().message(), ::testing::HasSubstr("'loud'"));
}

TEST(LoggingTest, SetupRejectsUnknownFormat) {
  EXPECT_TRUE(SetupLogging("test", "info", "json").ok());
  EXPECT_TRUE(SetupLogging("test", "warn", "text").ok());
  EXPECT_EQ(spdlog::default_logger()->level(), spdlog::level::warn);
  EXPECT_EQ(SetupLogging("test", "info", "xml").code(), absl::StatusCode::kInvalidArgument);
}

}  // namespace
}  // namespace cell::common
