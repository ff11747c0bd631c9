// Part accounting: ids, the bin's estimate, one part per gripper and fixture, returns to the bin,
// delivery, and refusals that change nothing.
#include "services/supervisor/core/part_ledger.h"

#include "gmock/gmock.h"
#include "gtest/gtest.h"

namespace cell::supervisor {
namespace {

using ::testing::HasSubstr;

TEST(PartLedgerTest, FollowsAPartFromTheBinToDelivery) {
  PartLedger l(20);
  const absl::StatusOr<std::string> id = l.TakeFromBin("bracket");
  ASSERT_TRUE(id.ok());
  EXPECT_EQ(*id, "b1-p01");
  EXPECT_EQ(l.Count(Location::kBin), 19);
  EXPECT_EQ(l.At(Location::kGripper)->stage, Stage::kBlank);
  ASSERT_TRUE(l.Move(Location::kGripper, Location::kFixture, Stage::kBlank).ok());
  ASSERT_TRUE(l.SetStage(Location::kFixture, Stage::kMachined).ok());
  ASSERT_TRUE(l.Move(Location::kFixture, Location::kGripper).ok());
  ASSERT_TRUE(l.Move(Location::kGripper, Location::kConveyor).ok());
  l.DeliverConveyor();
  EXPECT_EQ(l.Count(Location::kDelivered), 1);
  EXPECT_EQ(l.parts()[0].stage, Stage::kMachined);
  EXPECT_EQ(l.lost(), 0);
  EXPECT_EQ(*l.TakeFromBin("bracket"), "b1-p02");
  l.NewBin(20);
  ASSERT_TRUE(l.Move(Location::kGripper, Location::kFixture).ok());
  EXPECT_EQ(*l.TakeFromBin("bracket"), "b2-p01");
}

TEST(PartLedgerTest, RefusesWhatCannotBeAndChangesNothing) {
  PartLedger l(2);
  ASSERT_TRUE(l.TakeFromBin("bracket").ok());
  const absl::StatusOr<std::string> twice = l.TakeFromBin("bracket");
  EXPECT_EQ(twice.status().code(), absl::StatusCode::kFailedPrecondition);
  EXPECT_THAT(twice.status().message(), HasSubstr("b1-p01"));
  EXPECT_EQ(l.Count(Location::kBin), 1);
  const absl::Status empty = l.Move(Location::kFixture, Location::kConveyor);
  EXPECT_EQ(empty.code(), absl::StatusCode::kFailedPrecondition);
  EXPECT_THAT(empty.message(), HasSubstr("fixture"));
  ASSERT_TRUE(l.Move(Location::kGripper, Location::kFixture).ok());
  ASSERT_TRUE(l.TakeFromBin("bracket").ok());
  const absl::Status occupied = l.Move(Location::kGripper, Location::kFixture);
  EXPECT_EQ(occupied.code(), absl::StatusCode::kFailedPrecondition);
  EXPECT_EQ(l.Count(Location::kGripper), 1);
  EXPECT_EQ(l.Count(Location::kFixture), 1);
}

TEST(PartLedgerTest, APartThatSlippedBackIsABinPartAgainAndALostOneCounts) {
  PartLedger l(5);
  ASSERT_TRUE(l.TakeFromBin("bracket").ok());
  ASSERT_TRUE(l.ReturnGripperPartToBin().ok());
  EXPECT_EQ(l.Count(Location::kBin), 5);
  EXPECT_TRUE(l.parts().empty());
  ASSERT_TRUE(l.TakeFromBin("bracket").ok());
  ASSERT_TRUE(l.Move(Location::kGripper, Location::kFloor).ok());
  EXPECT_EQ(l.lost(), 1);
}

}  // namespace
}  // namespace cell::supervisor
