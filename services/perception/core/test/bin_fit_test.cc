// RefineBin on the simulator's wrist camera: from a prior off by 2.5 cm and 2 deg it recovers
// the true bin pose where walls of both directions are in view, the observable part of it where
// only the long walls are, and keeps the prior (saying why) where only the floor is.
#include <chrono>
#include <cstdio>

#include "gmock/gmock.h"
#include "gtest/gtest.h"
#include "services/perception/core/scene.h"
#include "services/perception/core/test/scene_sim_util.h"

namespace cell::perception {
namespace {

using testing::Capture;
using ::testing::HasSubstr;
using testing::MakeSim;
using testing::Perturbed;
using testing::PoseError;

struct View {
  std::string joint;
  double delta;
};

absl::StatusOr<OrganizedCloud> TrueCloud(const testing::SimFrame& f) {
  return DepthToCloud(f.image, f.true_intrinsics, f.X_B_C_true, f.min_depth, f.max_depth);
}

TEST(RefineBinTest, RecoversTheBinFromAPriorOffByCentimetres) {
  auto sim = MakeSim(true);
  ASSERT_TRUE(sim);
  int cases = 0, refined = 0;
  // Views from the bin view turned toward a corner: both directions of walls in view.
  for (const View& view :
       {View{"waist_yaw", -0.25}, View{"arm_joint_3", -0.25}, View{"arm_joint_6", 0.25}}) {
    for (uint64_t seed : {1, 2, 3}) {
      auto f = Capture(*sim, seed, "bin_view", view.joint, view.delta);
      ASSERT_TRUE(f.ok()) << f.status();
      auto cloud = TrueCloud(*f);
      ASSERT_TRUE(cloud.ok());
      const double sign = seed % 2 == 0 ? -1.0 : 1.0;
      BinRegion prior = f->bin_true;
      prior.X_B_bin = Perturbed(f->bin_true.X_B_bin, sign * 0.020, 0.015, sign * 2 * M_PI / 180);
      const auto t0 = std::chrono::steady_clock::now();
      const BinFit fit = RefineBin(*cloud, prior);
      const auto t1 = std::chrono::steady_clock::now();
      const auto [dp, dr] = PoseError(fit.X_B_bin, f->bin_true.X_B_bin);
      std::printf("%s %+.2f seed %d: error %.3f mm %.4f deg, %.1f ms | %s\n", view.joint.c_str(),
                  view.delta, static_cast<int>(seed), dp * 1e3, dr * 180 / M_PI,
                  std::chrono::duration<double, std::milli>(t1 - t0).count(), fit.message.c_str());
      ++cases;
      if (!fit.refined) {
        // Allowed rarely (too few wall points to trust), never a wrong pose.
        EXPECT_TRUE(fit.X_B_bin.isApprox(prior.X_B_bin));
        continue;
      }
      ++refined;
      EXPECT_TRUE(fit.x_refined && fit.y_refined) << fit.message;
      EXPECT_LT(dp, 0.002) << view.joint << " seed " << seed << ": " << fit.message;
      EXPECT_LT(dr, 0.2 * M_PI / 180) << view.joint << " seed " << seed << ": " << fit.message;
      EXPECT_LT(fit.rmse, 0.001);
      EXPECT_GT(fit.inliers, 1000);
    }
  }
  EXPECT_GE(refined, cases - 1) << "refined " << refined << " of " << cases;
}

TEST(RefineBinTest, LongWallsOnlyHoldTheOtherTranslation) {
  auto sim = MakeSim(true);
  ASSERT_TRUE(sim);
  auto f = Capture(*sim, 1, "bin_view", "arm_joint_1", -0.25);  // the -x wall, no y wall
  ASSERT_TRUE(f.ok()) << f.status();
  auto cloud = TrueCloud(*f);
  ASSERT_TRUE(cloud.ok());
  BinRegion prior = f->bin_true;
  prior.X_B_bin = Perturbed(f->bin_true.X_B_bin, 0.02, 0.015, 2 * M_PI / 180);
  const BinFit fit = RefineBin(*cloud, prior);
  ASSERT_TRUE(fit.refined) << fit.message;
  EXPECT_TRUE(fit.x_refined);
  EXPECT_FALSE(fit.y_refined);
  EXPECT_THAT(fit.message, HasSubstr("y held at the prior"));
  const Eigen::Isometry3d d = f->bin_true.X_B_bin.inverse() * fit.X_B_bin;
  EXPECT_LT(std::abs(d.translation().x()), 0.002) << fit.message;
  EXPECT_LT(std::abs(d.translation().z()), 0.001) << fit.message;
  EXPECT_LT(Eigen::AngleAxisd(d.linear()).angle(), 0.2 * M_PI / 180) << fit.message;
  // y stays where the prior put it (15 mm off, along the prior's turned axes).
  EXPECT_GT(std::abs(d.translation().y()), 0.01) << fit.message;
}

TEST(RefineBinTest, FloorOnlyKeepsThePriorAndSaysWhy) {
  auto sim = MakeSim(true);
  ASSERT_TRUE(sim);
  for (uint64_t seed : {1, 2}) {
    // The bin view looks down at the middle of the bin: floor and parts, no wall.
    auto f = Capture(*sim, seed, "bin_view");
    ASSERT_TRUE(f.ok()) << f.status();
    auto cloud = TrueCloud(*f);
    ASSERT_TRUE(cloud.ok());
    BinRegion prior = f->bin_prior;  // the robot's belief (odometry), then off by 2.5 cm, 2 deg
    prior.X_B_bin = Perturbed(f->bin_prior.X_B_bin, 0.02, -0.015, 2 * M_PI / 180);
    const BinFit fit = RefineBin(*cloud, prior);
    EXPECT_FALSE(fit.refined) << fit.message;
    EXPECT_THAT(fit.message, HasSubstr("too little of the bin in view"));
    EXPECT_THAT(fit.message, HasSubstr("no wall"));
    EXPECT_TRUE(fit.X_B_bin.isApprox(prior.X_B_bin));
    ASSERT_TRUE(fit.floor_seen);
    const double true_offset = (prior.X_B_bin.inverse() * f->bin_true.X_B_bin).translation().z();
    std::printf("seed %d: floor offset %.3f mm, true %.3f mm | %s\n", static_cast<int>(seed),
                fit.floor_offset * 1e3, true_offset * 1e3, fit.message.c_str());
    EXPECT_NEAR(fit.floor_offset, true_offset, 0.0005);
  }
}

TEST(RefineBinTest, EmptyOrBadInputKeepsThePrior) {
  BinRegion prior;
  prior.inner_size = Eigen::Vector3d(0.4, 0.6, 0.2);
  prior.X_B_bin.translation() = Eigen::Vector3d(0.4, 0, 0.1);
  OrganizedCloud empty;
  BinFit fit = RefineBin(empty, prior);
  EXPECT_FALSE(fit.refined);
  EXPECT_TRUE(fit.X_B_bin.isApprox(prior.X_B_bin));
  EXPECT_THAT(fit.message, HasSubstr("cloud"));
  prior.inner_size.x() = 0;
  fit = RefineBin(empty, prior);
  EXPECT_FALSE(fit.refined);
  EXPECT_THAT(fit.message, HasSubstr("inner_size"));
}

}  // namespace
}  // namespace cell::perception
