#include "services/supervisor/core/event_log.h"

#include <algorithm>
#include <utility>

#include "services/common/core/status_macros.h"

namespace cell::supervisor {

EventLog::EventLog(size_t capacity) : capacity_(capacity) { CELL_DEMAND(capacity >= 1); }

uint64_t EventLog::Publish(EventBody body, const Stamp& stamp) {
  absl::MutexLock lock(&mu_);
  Event e;
  e.sequence = ++last_;
  e.stamp = stamp;
  e.body = std::move(body);
  events_.push_back(std::move(e));
  while (events_.size() > capacity_) events_.pop_front();
  return last_;
}

std::vector<Event> EventLog::Read(uint64_t after, size_t max_events, absl::Duration timeout,
                                  const std::function<bool()>& stop, absl::Duration poll) const {
  const absl::Time deadline = absl::Now() + timeout;
  absl::MutexLock lock(&mu_);
  auto ready = [this, after]() ABSL_EXCLUSIVE_LOCKS_REQUIRED(mu_) { return last_ > after; };
  while (!ready()) {
    const absl::Time now = absl::Now();
    if (now >= deadline || (stop && stop())) return {};
    const absl::Time until = std::min(deadline, now + poll);
    mu_.AwaitWithDeadline(absl::Condition(&ready), until);
  }
  std::vector<Event> out;
  if (events_.empty()) return out;
  const uint64_t first = events_.front().sequence;
  const uint64_t from = std::max(after + 1, first);
  for (uint64_t s = from; s <= last_ && out.size() < max_events; ++s) {
    out.push_back(events_[static_cast<size_t>(s - first)]);
  }
  if (!out.empty() && from > after + 1) out.front().gap = true;
  return out;
}

uint64_t EventLog::last_sequence() const {
  absl::MutexLock lock(&mu_);
  return last_;
}

}  // namespace cell::supervisor
