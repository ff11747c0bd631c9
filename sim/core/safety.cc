#include "sim/core/safety.h"

#include "absl/strings/str_cat.h"

namespace cell::sim {
namespace {

SafetyCause ActiveCause(const SafetyInputs& in) {
  if (in.estop_pressed) return SafetyCause::kEmergencyStop;
  if (in.light_curtain_interrupted) return SafetyCause::kLightCurtain;
  if (in.door_interlock_open) return SafetyCause::kDoorInterlock;
  return SafetyCause::kNone;
}

}  // namespace

const char* SafetyCauseName(SafetyCause cause) {
  switch (cause) {
    case SafetyCause::kNone:
      return "none";
    case SafetyCause::kEmergencyStop:
      return "emergency stop";
    case SafetyCause::kLightCurtain:
      return "light curtain interrupted";
    case SafetyCause::kDoorInterlock:
      return "door interlock open";
    case SafetyCause::kWatchdog:
      return "heartbeat watchdog";
  }
  return "?";
}

bool SafetyController::Update(const SafetyInputs& inputs, double sim_time) {
  const SafetyCause active = ActiveCause(inputs);
  // Latching: a stop stays until Reset(); a more severe cause (e-stop) replaces a lesser one.
  if (active != SafetyCause::kNone &&
      (cause_ == SafetyCause::kNone || active == SafetyCause::kEmergencyStop)) {
    if (cause_ != active) {
      if (cause_ == SafetyCause::kNone) {
        stopped_at_ = sim_time;
        ++stop_count_;
      }
      cause_ = active;
    }
  }
  return stopped();
}

absl::Status SafetyController::Reset(const std::string& operator_id, const SafetyInputs& inputs) {
  if (operator_id.empty()) {
    return absl::InvalidArgumentError("operator_id is empty: a reset names the person");
  }
  const SafetyCause active = ActiveCause(inputs);
  if (active != SafetyCause::kNone) {
    return absl::FailedPreconditionError(
        absl::StrCat("cannot reset: ", SafetyCauseName(active), " is still active"));
  }
  cause_ = SafetyCause::kNone;
  last_reset_by_ = operator_id;
  return absl::OkStatus();
}

}  // namespace cell::sim
