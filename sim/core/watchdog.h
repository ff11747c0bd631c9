#pragma once
// Heartbeat watchdog of the robot side: armed by the first heartbeat of a supervisor, trips
// when no heartbeat arrived for `timeout` of WALL time (the network, not the simulation, is
// what goes silent), until disarmed gracefully or a heartbeat arrives again after the
// retreat. Uses std::chrono::steady_clock time points passed in, so tests control the clock.
//
// Thread safety: thread-safe (heartbeats arrive on gRPC threads, checks on the sim thread).

#include <chrono>
#include <mutex>
#include <string>

namespace cell::sim {

class HeartbeatWatchdog {
 public:
  using Clock = std::chrono::steady_clock;
  explicit HeartbeatWatchdog(std::chrono::milliseconds timeout = std::chrono::milliseconds(500))
      : timeout_(timeout) {}

  void Beat(const std::string& client, Clock::time_point now);
  /// Graceful end of supervision (the client says goodbye): no trip afterwards.
  void Disarm(Clock::time_point now);
  /// True exactly once per silence: the first check past the timeout.
  bool CheckTripped(Clock::time_point now);

  bool armed() const;
  bool tripped() const;
  std::chrono::milliseconds timeout() const { return timeout_; }
  /// Wall time since the last heartbeat, for reports.
  std::chrono::milliseconds Silence(Clock::time_point now) const;

 private:
  const std::chrono::milliseconds timeout_;
  mutable std::mutex mu_;
  bool armed_ = false;
  bool tripped_ = false;
  Clock::time_point last_beat_{};
  std::string client_;
};

}  // namespace cell::sim
