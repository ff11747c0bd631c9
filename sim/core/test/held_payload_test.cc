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

// The pads' elastomer patch holds a torque about the closing axis: a gripped bracket whose hand
// turns 57° about the closing axis, so its weight pulls off the contact, stays where the grasp
// put it (seed 3: 0.29°, 0.3 mm). With point contacts only (no patch) it turned 1.75° and
// slid 1.5 mm here, and in `cell-bench grasp` parts gripped on the round boss swung tens of
// degrees in the jaws during transfers.
TEST_F(ScriptedPickTest, AGrippedPartStaysPutWhenTheHandTurnsAboutTheClosingAxis) {
  ResetCommand reset;
  reset.seed = 3;
  reset.parts = {{"bracket", 3}};
  ASSERT_TRUE(sim_->Reset(reset).ok());
  const model::PartType& bracket = *sim_->parts().Find("bracket");
  Grip(false);
  const std::optional<PickChoice> pick = ChoosePick(bracket);
  ASSERT_TRUE(pick.has_value());
  ASSERT_TRUE(PickAndLift(bracket, *pick));
  auto in_hand = [this]() -> std::optional<Eigen::Isometry3d> {
    for (const PartTruthValue& p : sim_->Truth().parts) {
      if (p.location == PartLocationKind::kGripper) return p.X_tcp_part;
    }
    return std::nullopt;
  };
  const std::optional<Eigen::Isometry3d> before = in_hand();
  ASSERT_TRUE(before.has_value());
  const Eigen::Isometry3d X_B_T = sim_->Snapshot().X_base_tcp;
  const Eigen::Isometry3d X_B_T_turned = X_B_T * Eigen::AngleAxisd(1.0, Eigen::Vector3d::UnitY());
  const std::optional<Eigen::VectorXd> q_turned =
      testing::SolveIk(sim_->robot(), X_B_T_turned, Q());
  ASSERT_TRUE(q_turned.has_value()) << "no IK for the turned hand";
  const ExecutionProgress p =
      testing::Execute(*sim_, testing::ArmMove(sim_->robot(), Q(), {*q_turned}, 2.0));
  sim_->AdvanceForTest(2.0);
  const std::optional<Eigen::Isometry3d> after = in_hand();
  ASSERT_TRUE(after.has_value()) << "the part fell out: " << p.message;
  const Eigen::Isometry3d moved = before->inverse() * *after;
  const double deg = Eigen::AngleAxisd(moved.linear()).angle() * 180.0 / M_PI;
  const double mm = 1e3 * moved.translation().norm();
  std::printf("part in the hand after turning it 57 deg: %.2f deg, %.2f mm\n", deg, mm);
  EXPECT_LT(deg, 1.0);
  EXPECT_LT(mm, 1.0);
}

}  // namespace
}  // namespace cell::sim
