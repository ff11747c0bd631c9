#include "sim/core/watchdog.h"

namespace cell::sim {

void HeartbeatWatchdog::Beat(const std::string& client, Clock::time_point now) {
  std::lock_guard<std::mutex> lock(mu_);
  armed_ = true;
  tripped_ = false;
  last_beat_ = now;
  client_ = client;
}

void HeartbeatWatchdog::Disarm(Clock::time_point now) {
  std::lock_guard<std::mutex> lock(mu_);
  armed_ = false;
  tripped_ = false;
  last_beat_ = now;
}

bool HeartbeatWatchdog::CheckTripped(Clock::time_point now) {
  std::lock_guard<std::mutex> lock(mu_);
  if (!armed_ || tripped_) return false;
  if (now - last_beat_ < timeout_) return false;
  tripped_ = true;
  return true;
}

bool HeartbeatWatchdog::armed() const {
  std::lock_guard<std::mutex> lock(mu_);
  return armed_;
}

bool HeartbeatWatchdog::tripped() const {
  std::lock_guard<std::mutex> lock(mu_);
  return tripped_;
}

std::chrono::milliseconds HeartbeatWatchdog::Silence(Clock::time_point now) const {
  std::lock_guard<std::mutex> lock(mu_);
  return std::chrono::duration_cast<std::chrono::milliseconds>(now - last_beat_);
}

}  // namespace cell::sim
