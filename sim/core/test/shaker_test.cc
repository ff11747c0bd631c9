// The bin shaker's motion law and its limits.
#include "sim/core/shaker.h"

#include <algorithm>
#include <cmath>

#include "gmock/gmock.h"
#include "gtest/gtest.h"

namespace cell::sim {
namespace {

using ::testing::HasSubstr;

TEST(ShakerTest, StartsAndEndsAtRestStaysBoundedAndNeverSinksIntoTheTable) {
  const ShakeParams p;
  ASSERT_TRUE(ValidateShake(p).ok());
  EXPECT_EQ(ShakeOffset(p, 0.0), Eigen::Vector3d::Zero());
  EXPECT_EQ(ShakeOffset(p, p.duration_s), Eigen::Vector3d::Zero());
  EXPECT_LT(ShakeOffset(p, 1e-3).norm(), 1e-6);  // the envelope starts it gently
  EXPECT_LT(ShakeOffset(p, p.duration_s - 1e-3).norm(), 1e-6);
  double peak_xy = 0.0, peak_z = 0.0, min_z = 1.0, peak_up_accel = 0.0;
  const double h = 1e-4;
  for (double t = h; t < p.duration_s - h; t += h) {
    const Eigen::Vector3d o = ShakeOffset(p, t);
    peak_xy = std::max(peak_xy, o.head<2>().norm());
    peak_z = std::max(peak_z, o.z());
    min_z = std::min(min_z, o.z());
    const double a_z =
        (ShakeOffset(p, t + h).z() - 2 * o.z() + ShakeOffset(p, t - h).z()) / (h * h);
    peak_up_accel = std::max(peak_up_accel, a_z);
  }
  EXPECT_LE(peak_xy, p.amplitude_m + 1e-12);
  EXPECT_GT(peak_xy, 0.8 * p.amplitude_m);
  EXPECT_LE(peak_z, 0.5 * p.amplitude_m + 1e-12);
  EXPECT_GE(min_z, 0.0);
  EXPECT_GT(peak_up_accel, 9.81) << "the bump must make the parts hop";
}

TEST(ShakerTest, StepGivesOffsetsWhileShakingAndOneFinalZero) {
  BinShaker s;
  EXPECT_FALSE(s.Step(0.0).has_value());
  ShakeParams p;
  p.duration_s = 0.1;
  s.Start(p, 10.0);
  EXPECT_TRUE(s.active());
  EXPECT_EQ(s.shakes(), 1);
  const auto mid = s.Step(10.05);
  ASSERT_TRUE(mid.has_value());
  EXPECT_GT(mid->norm(), 0.0);
  const auto end = s.Step(10.11);
  ASSERT_TRUE(end.has_value());
  EXPECT_EQ(*end, Eigen::Vector3d::Zero());
  EXPECT_FALSE(s.active());
  EXPECT_FALSE(s.Step(10.2).has_value());
}

TEST(ShakerTest, OutOfRangeParametersAreRefusedByName) {
  ShakeParams p;
  p.amplitude_m = 0.05;
  EXPECT_THAT(ValidateShake(p).message(), HasSubstr("amplitude_m = 0.05"));
  p = {};
  p.amplitude_m = std::nan("");
  EXPECT_EQ(ValidateShake(p).code(), absl::StatusCode::kInvalidArgument);
  p = {};
  p.frequency_hz = 0.2;
  EXPECT_THAT(ValidateShake(p).message(), HasSubstr("frequency_hz = 0.2"));
  p = {};
  p.duration_s = 0.0;
  EXPECT_THAT(ValidateShake(p).message(), HasSubstr("duration_s = 0"));
  p.duration_s = 60;
  EXPECT_EQ(ValidateShake(p).code(), absl::StatusCode::kInvalidArgument);
}

}  // namespace
}  // namespace cell::sim
