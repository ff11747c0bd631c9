// The payload setting with a real load: a bracket gripped from the bin (the physics carries its
// 2.3 kg) and held still, with and without its payload declared (RobotSim::SetPayload).
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <optional>

#include "gtest/gtest.h"
#include "sim/core/test/scripted_pick_fixture.h"

namespace cell::sim {
namespace {

using testing::ScriptedPickTest;

// A really gripped bracket (2.3 kg, the physics carries it) held 25 cm above the bin: with its
// payload declared the arm holds still on target; without, it sags by the weight's torque
// over the controller's stiffness; declared in the middle of a hold, the next steps correct it.
TEST_F(ScriptedPickTest, HeldPartSagsOnlyWithoutItsPayload) {
  ResetCommand reset;
  reset.seed = 3;
  reset.parts = {{"bracket", 3}};
  ASSERT_TRUE(sim_->Reset(reset).ok());
  const model::PartType& bracket = *sim_->parts().Find("bracket");
  Grip(false);
  const std::optional<PickChoice> pick = ChoosePick(bracket);
  ASSERT_TRUE(pick.has_value());
  ASSERT_TRUE(PickAndLift(bracket, *pick));
  ASSERT_TRUE(sim_->Snapshot().payload.has_value());
  const Eigen::VectorXd q_hold = Q();

  const double with = SteadyError(q_hold);
  const std::optional<Payload> declared = sim_->Snapshot().payload;
  ASSERT_TRUE(sim_->SetPayload(std::nullopt).ok());
  const double without = SteadyError(q_hold);
  std::printf("steady joint error holding the bracket: %.5f rad with its payload, %.5f without\n",
              with, without);
  EXPECT_LT(with, 0.003);
  EXPECT_GT(without, 0.008);

  // Declared while a hold runs: applied from the next control step.
  ExecutionOptions options;
  options.goal_tolerance = 1e-9;
  options.goal_time_tolerance_s = 2.0;
  auto id = sim_->StartTrajectory(testing::ArmMove(sim_->robot(), Q(), {q_hold}, 1.0), options);
  ASSERT_TRUE(id.ok()) << id.status();
  sim_->AdvanceForTest(1.5);
  auto now = sim_->WaitProgress(*id, 0, [] { return false; });
  ASSERT_TRUE(now.ok() && now->has_value()) << now.status();
  double sag = 0.0;
  for (double e : (*now)->joint_error) sag = std::max(sag, std::abs(e));
  EXPECT_GT(sag, 0.008) << "sagged before the payload is declared";
  ASSERT_TRUE(sim_->SetPayload(declared).ok());
  // No sample is newer than the largest sequence: this waits for the end.
  auto last = sim_->WaitProgress(*id, std::numeric_limits<uint64_t>::max(), [] { return false; });
  ASSERT_TRUE(last.ok() && last->has_value()) << last.status();
  ASSERT_TRUE((*last)->done);
  double mid = 0.0;
  for (double e : (*last)->joint_error) mid = std::max(mid, std::abs(e));
  EXPECT_LT(mid, 0.003) << "declared mid-hold";
  EXPECT_EQ(Check("held")[PartLocationKind::kGripper], 1);
}

}  // namespace
}  // namespace cell::sim
