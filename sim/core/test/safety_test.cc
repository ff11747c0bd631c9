#include <chrono>

#include "gmock/gmock.h"
#include "gtest/gtest.h"
#include "sim/core/safety.h"
#include "sim/core/watchdog.h"

namespace cell::sim {
namespace {

TEST(SafetyControllerTest, StopsLatchesAndNeedsAResetAfterTheCauseIsGone) {
  SafetyController s;
  SafetyInputs in;
  EXPECT_FALSE(s.Update(in, 0.0));
  in.light_curtain_interrupted = true;
  EXPECT_TRUE(s.Update(in, 1.0));
  EXPECT_EQ(s.cause(), SafetyCause::kLightCurtain);
  EXPECT_DOUBLE_EQ(s.stopped_at(), 1.0);
  in.light_curtain_interrupted = false;
  EXPECT_TRUE(s.Update(in, 1.1)) << "a stop latches until reset";
  EXPECT_EQ(s.Reset("", in).code(), absl::StatusCode::kInvalidArgument);
  EXPECT_TRUE(s.Reset("operator-7", in).ok());
  EXPECT_FALSE(s.stopped());
  EXPECT_EQ(s.last_reset_by(), "operator-7");
}

TEST(SafetyControllerTest, ResetIsRefusedWhileTheEstopIsPressed) {
  SafetyController s;
  SafetyInputs in;
  in.estop_pressed = true;
  s.Update(in, 0.0);
  const absl::Status r = s.Reset("operator", in);
  EXPECT_EQ(r.code(), absl::StatusCode::kFailedPrecondition);
  EXPECT_THAT(r.message(), ::testing::HasSubstr("emergency stop"));
  EXPECT_TRUE(s.stopped());
}

TEST(SafetyControllerTest, EstopOverridesALesserCause) {
  SafetyController s;
  SafetyInputs in;
  in.door_interlock_open = true;
  s.Update(in, 0.0);
  in.estop_pressed = true;
  s.Update(in, 0.5);
  EXPECT_EQ(s.cause(), SafetyCause::kEmergencyStop);
  EXPECT_DOUBLE_EQ(s.stopped_at(), 0.0);
  EXPECT_EQ(s.stop_count(), 1);
}

TEST(HeartbeatWatchdogTest, TripsOnceAfterTheTimeoutOnlyWhenArmed) {
  using namespace std::chrono_literals;
  HeartbeatWatchdog w(500ms);
  const auto t0 = HeartbeatWatchdog::Clock::now();
  EXPECT_FALSE(w.CheckTripped(t0 + 10s)) << "not armed before the first heartbeat";
  w.Beat("supervisor", t0);
  EXPECT_FALSE(w.CheckTripped(t0 + 499ms));
  EXPECT_TRUE(w.CheckTripped(t0 + 500ms));
  EXPECT_FALSE(w.CheckTripped(t0 + 600ms)) << "trips once per silence";
  EXPECT_TRUE(w.tripped());
  w.Beat("supervisor", t0 + 700ms);
  EXPECT_FALSE(w.tripped());
  w.Disarm(t0 + 800ms);
  EXPECT_FALSE(w.CheckTripped(t0 + 5s)) << "a graceful disarm never trips";
}

}  // namespace
}  // namespace cell::sim
