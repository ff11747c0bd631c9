#include "tools/cell-bench/report.h"

#include <cstdio>
#include <fstream>

#include "gtest/gtest.h"

namespace cell::bench {
namespace {

TEST(PercentileTest, NearestRank) {
  EXPECT_EQ(Percentile({}, 0.5), 0.0);
  EXPECT_EQ(Percentile({7}, 0.95), 7.0);
  EXPECT_EQ(Percentile({5, 1, 4, 2, 3}, 0.5), 3.0);
  EXPECT_EQ(Percentile({5, 1, 4, 2, 3}, 1.0), 5.0);
  EXPECT_EQ(Percentile({5, 1, 4, 2, 3}, 0.0), 1.0);
  std::vector<double> hundred;
  for (int i = 1; i <= 100; ++i) hundred.push_back(i);
  EXPECT_EQ(Percentile(hundred, 0.95), 95.0);
}

TEST(ReportTest, WritesOneJsonObjectWithTheKeys) {
  Report report("rpc");
  report.Set("calls", 10);
  report.Set("rpc_us_p50", 42.5);
  report.Set("calls", 11);
  const std::string path = ::testing::TempDir() + "/report_test.json";
  ASSERT_TRUE(report.Emit(path).ok());
  std::ifstream in(path);
  const nlohmann::json j = nlohmann::json::parse(in);
  EXPECT_EQ(j["suite"], "rpc");
  EXPECT_EQ(j["calls"], 11);
  EXPECT_DOUBLE_EQ(j["rpc_us_p50"].get<double>(), 42.5);
  std::remove(path.c_str());
}

TEST(ReportTest, UnwritableFileIsAnError) {
  Report report("rpc");
  EXPECT_EQ(report.Emit("/nonexistent-dir/x.json").code(), absl::StatusCode::kUnavailable);
}

}  // namespace
}  // namespace cell::bench
