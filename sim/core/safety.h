#pragma once
// The robot-side safety controller (architecture.md §7): e-stop, light curtain and door
// interlock cause a stop within one control period; the brakes hold arm and part; motion is
// allowed again only after an explicit reset by a person, and only when the cause is gone.
// It never depends on the network or the supervisor.
//
// Thread safety: not thread-safe; owned by the simulation thread.

#include <string>

#include "absl/status/status.h"

namespace cell::sim {

enum class SafetyCause { kNone, kEmergencyStop, kLightCurtain, kDoorInterlock, kWatchdog };

const char* SafetyCauseName(SafetyCause cause);

struct SafetyInputs {
  bool estop_pressed = false;
  bool light_curtain_interrupted = false;
  bool door_interlock_open = false;  ///< fence gate interlock
};

class SafetyController {
 public:
  /// Called every control period with the current inputs and sim time. Returns true when the
  /// robot must be (or stay) stopped with the brakes on.
  bool Update(const SafetyInputs& inputs, double sim_time);

  /// A person resets after the cause is removed. FAILED_PRECONDITION naming the cause when an
  /// input is still active; OK (and nothing to do) when not stopped.
  absl::Status Reset(const std::string& operator_id, const SafetyInputs& inputs);

  bool stopped() const { return cause_ != SafetyCause::kNone; }
  SafetyCause cause() const { return cause_; }
  double stopped_at() const { return stopped_at_; }
  const std::string& last_reset_by() const { return last_reset_by_; }
  int stop_count() const { return stop_count_; }

 private:
  SafetyCause cause_ = SafetyCause::kNone;
  double stopped_at_ = 0.0;
  int stop_count_ = 0;
  std::string last_reset_by_;
};

}  // namespace cell::sim
