#pragma once
// The supervisor's event log: every event gets the next sequence number and is kept in a ring
// buffer of bounded size, from which any number of readers (WatchEvents streams, the gateway,
// `cellctl watch`) read at their own pace. A reader that falls behind the buffer gets the
// oldest events still held with `gap` set on the first one, never a block on the writer.
//
// Thread safety: thread-safe.

#include <cstddef>
#include <cstdint>
#include <deque>
#include <functional>
#include <vector>

#include "absl/base/thread_annotations.h"
#include "absl/synchronization/mutex.h"
#include "absl/time/time.h"
#include "services/supervisor/core/supervisor_types.h"

namespace cell::supervisor {

class EventLog {
 public:
  /// Keeps the last `capacity` events (>= 1).
  explicit EventLog(size_t capacity = 4096);

  /// Appends an event and wakes the readers; returns its sequence number (from 1).
  uint64_t Publish(EventBody body, const Stamp& stamp);

  /// Events with sequence > `after`, at most `max_events`, oldest first. Waits until there is
  /// one, `stop()` returns true (checked every `poll`), or `timeout` passes; an empty result
  /// then. When events after `after` were already dropped, the first returned one has `gap`.
  std::vector<Event> Read(uint64_t after, size_t max_events, absl::Duration timeout,
                          const std::function<bool()>& stop = {},
                          absl::Duration poll = absl::Milliseconds(50)) const;

  /// Sequence number of the newest event (0 before the first).
  uint64_t last_sequence() const;

 private:
  const size_t capacity_;
  mutable absl::Mutex mu_;
  std::deque<Event> events_ ABSL_GUARDED_BY(mu_);
  uint64_t last_ ABSL_GUARDED_BY(mu_) = 0;
};

}  // namespace cell::supervisor
