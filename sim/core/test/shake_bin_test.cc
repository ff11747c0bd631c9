// RobotSim::ShakeBin on a settled bin of brackets: the pile is re-disturbed and settles again,
// every part stays in the bin, the robot does not move; refused while the robot reaches into
// the bin or for bad parameters, and then nothing moves.
#include <algorithm>
#include <cmath>

#include "gmock/gmock.h"
#include "gtest/gtest.h"
#include "sim/core/robot_sim.h"
#include "sim/core/test/sim_test_util.h"

namespace cell::sim {
namespace {

using ::testing::HasSubstr;

std::unique_ptr<RobotSim> MakeSim(int parts) {
  RobotSimOptions o = testing::TestOptions();
  o.default_parts = {{"bracket", parts}};
  auto sim = RobotSim::Create(o);
  EXPECT_TRUE(sim.ok()) << sim.status();
  return sim.ok() ? std::move(*sim) : nullptr;
}

double MaxMove(const GroundTruth& a, const GroundTruth& b, int* moved_1cm) {
  double worst = 0.0;
  *moved_1cm = 0;
  for (size_t i = 0; i < a.parts.size() && i < b.parts.size(); ++i) {
    const double d = (a.parts[i].X_W_part.translation() - b.parts[i].X_W_part.translation()).norm();
    worst = std::max(worst, d);
    *moved_1cm += d > 0.01;
  }
  return worst;
}

TEST(ShakeBinTest, RedisturbsThePileAndEveryPartStaysInTheBin) {
  auto sim = MakeSim(12);
  ASSERT_TRUE(sim);
  ResetCommand r;
  r.seed = 7;
  ASSERT_TRUE(sim->Reset(r).ok());
  const GroundTruth before = sim->Truth();
  const Eigen::VectorXd q_before = sim->Snapshot().q;
  auto shaken = sim->ShakeBin(ShakeParams{}, [] { return false; });
  ASSERT_TRUE(shaken.ok()) << shaken.status();
  EXPECT_NEAR(shaken->shake_s, ShakeParams{}.duration_s, 0.01);
  EXPECT_TRUE(shaken->settled) << "still moving after " << shaken->settle_s << " s";
  EXPECT_EQ(shaken->parts_in_bin, 12);
  const GroundTruth after = sim->Truth();
  int moved = 0;
  const double worst = MaxMove(before, after, &moved);
  std::printf("shake: %d of 12 parts moved > 1 cm (most %.0f mm), settled in %.2f s\n", moved,
              1e3 * worst, shaken->settle_s);
  EXPECT_GE(moved, 4) << "a shake must re-disturb the pile";
  for (const PartTruthValue& p : after.parts) {
    EXPECT_EQ(p.location, PartLocationKind::kBin) << p.id;
  }
  EXPECT_EQ(after.robot_collisions, before.robot_collisions);
  EXPECT_LT((sim->Snapshot().q - q_before).cwiseAbs().maxCoeff(), 1e-3);
  // The same seed shakes the same way.
  auto again = MakeSim(12);
  ASSERT_TRUE(again && again->Reset(r).ok());
  ASSERT_TRUE(again->ShakeBin(ShakeParams{}, [] { return false; }).ok());
  for (size_t i = 0; i < after.parts.size(); ++i) {
    EXPECT_EQ(again->Truth().parts[i].X_W_part.translation(),
              after.parts[i].X_W_part.translation());
  }
}

TEST(ShakeBinTest, RefusedForBadParametersOrAGripperInTheBinAndNothingMoves) {
  auto sim = MakeSim(4);
  ASSERT_TRUE(sim);
  ResetCommand r;
  r.seed = 3;
  ASSERT_TRUE(sim->Reset(r).ok());
  const GroundTruth before = sim->Truth();
  ShakeParams bad;
  bad.amplitude_m = 0.1;
  auto refused = sim->ShakeBin(bad, [] { return false; });
  EXPECT_EQ(refused.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_THAT(refused.status().message(), HasSubstr("amplitude_m"));

  // The tcp 5 cm above the rim, over the bin's middle.
  const model::Bin& bin = sim->cell().bin;
  Eigen::Isometry3d X_W_tcp = bin.X_W_bin;
  X_W_tcp.translation().z() += bin.inner_size.z() + 0.05;
  X_W_tcp.linear() = Eigen::AngleAxisd(M_PI, Eigen::Vector3d::UnitY()).toRotationMatrix();
  const Eigen::Isometry3d X_base_tcp = sim->Truth().X_W_base.inverse() * X_W_tcp;
  const auto q = testing::SolveIk(sim->robot(), X_base_tcp, sim->Snapshot().q);
  ASSERT_TRUE(q.has_value());
  ASSERT_TRUE(sim->TeleportArm(*q).ok());
  refused = sim->ShakeBin(ShakeParams{}, [] { return false; });
  EXPECT_EQ(refused.status().code(), absl::StatusCode::kFailedPrecondition);
  EXPECT_THAT(refused.status().message(), HasSubstr("above the rim"));
  for (size_t i = 0; i < before.parts.size(); ++i) {
    EXPECT_LT(
        (sim->Truth().parts[i].X_W_part.translation() - before.parts[i].X_W_part.translation())
            .norm(),
        1e-4);
  }
}

}  // namespace
}  // namespace cell::sim

namespace cell::sim {
namespace {

// While the bin shakes, nothing may move the robot (it could be driven into the shaking bin).
// A call that stops waiting leaves the shake running: it ends as the simulation steps on.
TEST(ShakeBinTest, TheRobotStaysStillWhileTheBinShakes) {
  auto sim = MakeSim(4);
  ASSERT_TRUE(sim);
  ResetCommand r;
  r.seed = 5;
  ASSERT_TRUE(sim->Reset(r).ok());
  const Eigen::VectorXd q = sim->Snapshot().q;
  auto shaken = sim->ShakeBin(ShakeParams{}, [] { return true; });  // stops waiting at once
  EXPECT_EQ(shaken.status().code(), absl::StatusCode::kDeadlineExceeded);
  const absl::Status moved = sim->TeleportArm(q);
  EXPECT_EQ(moved.code(), absl::StatusCode::kFailedPrecondition);
  EXPECT_THAT(moved.message(), HasSubstr("the bin is shaking"));
  EXPECT_EQ(sim->Walk("cnc", 1.0, [] { return false; }).status().code(),
            absl::StatusCode::kFailedPrecondition);
  sim->AdvanceForTest(ShakeParams{}.duration_s + 0.1);
  EXPECT_TRUE(sim->TeleportArm(q).ok());  // after the shake
}

}  // namespace
}  // namespace cell::sim
