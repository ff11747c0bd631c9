#include "sim/core/machine.h"

#include "gtest/gtest.h"

namespace cell::sim {
namespace {

void Advance(MachineModel& m, double& t, double seconds) {
  for (double end = t + seconds; t < end; t += 0.002) m.Step(t, 0.002);
}

TEST(MachineModelTest, DoorTakesItsTravelOverSpeed) {
  MachineModel m({.door_travel = 0.6, .door_speed = 0.4, .machining_time_s = 5});
  double t = 0;
  ASSERT_TRUE(m.SetDoor(true).ok());
  Advance(m, t, 1.0);
  EXPECT_EQ(m.door(), DoorMotion::kOpening);
  EXPECT_NEAR(m.door_opening(), 0.4, 0.01);
  Advance(m, t, 0.6);
  EXPECT_EQ(m.door(), DoorMotion::kOpen);
  EXPECT_DOUBLE_EQ(m.door_opening(), 0.6);
}

TEST(MachineModelTest, CycleStartNeedsDoorClosedAndClampClosedAndLocksTheDoor) {
  MachineModel m({.door_travel = 0.6, .door_speed = 0.4, .machining_time_s = 5});
  double t = 0;
  EXPECT_EQ(m.PressCycleStart(t).code(), absl::StatusCode::kFailedPrecondition);
  ASSERT_TRUE(m.SetClamp(true).ok());
  ASSERT_TRUE(m.PressCycleStart(t).ok());
  EXPECT_EQ(m.machining(), Machining::kRunning);
  EXPECT_EQ(m.SetDoor(true).code(), absl::StatusCode::kFailedPrecondition);
  EXPECT_EQ(m.SetClamp(false).code(), absl::StatusCode::kFailedPrecondition);
  Advance(m, t, 5.01);
  EXPECT_EQ(m.machining(), Machining::kDone);
  EXPECT_TRUE(m.SetDoor(true).ok());
  ASSERT_TRUE(m.SetDoor(false).ok());
  EXPECT_EQ(m.PressCycleStart(t).code(), absl::StatusCode::kFailedPrecondition)
      << "door still moving";
}

}  // namespace
}  // namespace cell::sim
