// The event log: sequence numbers, readers at their own pace, the gap flag for a reader that fell
// behind the ring buffer, and a blocked reader woken by a new event or its stop predicate.
#include "services/supervisor/core/event_log.h"

#include <atomic>
#include <thread>

#include "gtest/gtest.h"

namespace cell::supervisor {
namespace {

StepChanged StepEvent(Step s) { return StepChanged{1, s, 0.0}; }

TEST(EventLogTest, SequencesFromOneAndReadersGetWhatFollowsTheirPosition) {
  EventLog log(8);
  EXPECT_EQ(log.last_sequence(), 0u);
  EXPECT_EQ(log.Publish(StepEvent(Step::kWalkToBin), Stamp{}), 1u);
  EXPECT_EQ(log.Publish(StepEvent(Step::kMoveToView), Stamp{}), 2u);
  const std::vector<Event> all = log.Read(0, 10, absl::ZeroDuration());
  ASSERT_EQ(all.size(), 2u);
  EXPECT_EQ(all[0].sequence, 1u);
  EXPECT_FALSE(all[0].gap);
  EXPECT_EQ(KindOf(all[1].body), EventKind::kStepChanged);
  const std::vector<Event> after = log.Read(1, 10, absl::ZeroDuration());
  ASSERT_EQ(after.size(), 1u);
  EXPECT_EQ(std::get<StepChanged>(after[0].body).step, Step::kMoveToView);
  EXPECT_TRUE(log.Read(2, 10, absl::ZeroDuration()).empty());
}

TEST(EventLogTest, AReaderBehindTheBufferGetsTheOldestHeldWithAGap) {
  EventLog log(4);
  for (int i = 0; i < 10; ++i) log.Publish(StepEvent(Step::kPick), Stamp{});
  const std::vector<Event> e = log.Read(2, 100, absl::ZeroDuration());
  ASSERT_EQ(e.size(), 4u);
  EXPECT_EQ(e.front().sequence, 7u);
  EXPECT_TRUE(e.front().gap);
  EXPECT_FALSE(e.back().gap);
  const std::vector<Event> in_time = log.Read(7, 100, absl::ZeroDuration());
  ASSERT_EQ(in_time.size(), 3u);
  EXPECT_FALSE(in_time.front().gap);
  EXPECT_EQ(log.Read(0, 2, absl::ZeroDuration()).size(), 2u) << "max_events";
}

TEST(EventLogTest, ABlockedReaderWakesOnPublishOrItsStop) {
  EventLog log;
  std::atomic<bool> got{false};
  std::thread reader([&] {
    const std::vector<Event> e = log.Read(0, 10, absl::Seconds(60));
    got = e.size() == 1;
  });
  log.Publish(StepEvent(Step::kPick), Stamp{});
  reader.join();
  EXPECT_TRUE(got);
  std::atomic<bool> stop{false};
  std::thread stopped([&] {
    EXPECT_TRUE(log.Read(1, 10, absl::Seconds(60), [&] { return stop.load(); }).empty());
  });
  stop = true;
  stopped.join();
}

}  // namespace
}  // namespace cell::supervisor
