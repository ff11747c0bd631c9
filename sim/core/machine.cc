#include "sim/core/machine.h"

#include <algorithm>

namespace cell::sim {

absl::Status MachineModel::SetDoor(bool open) {
  if (open && machining_ == Machining::kRunning) {
    return absl::FailedPreconditionError("the CNC door stays closed while machining runs");
  }
  if (open && door_ != DoorMotion::kOpen) door_ = DoorMotion::kOpening;
  if (!open && door_ != DoorMotion::kClosed) door_ = DoorMotion::kClosing;
  return absl::OkStatus();
}

absl::Status MachineModel::SetClamp(bool closed) {
  if (!closed && machining_ == Machining::kRunning) {
    return absl::FailedPreconditionError("the fixture clamp cannot open while machining runs");
  }
  clamp_closed_ = closed;
  return absl::OkStatus();
}

absl::Status MachineModel::PressCycleStart(double sim_time) {
  if (door_ != DoorMotion::kClosed) {
    return absl::FailedPreconditionError("cycle start refused: the CNC door is not closed");
  }
  if (!clamp_closed_) {
    return absl::FailedPreconditionError("cycle start refused: the fixture clamp is open");
  }
  if (machining_ == Machining::kRunning) {
    return absl::FailedPreconditionError("cycle start refused: machining already runs");
  }
  machining_ = Machining::kRunning;
  machining_ends_ = sim_time + params_.machining_time_s;
  ++cycles_started_;
  return absl::OkStatus();
}

void MachineModel::Step(double sim_time, double dt) {
  const double step = params_.door_speed * dt;
  if (door_ == DoorMotion::kOpening) {
    door_opening_ = std::min(params_.door_travel, door_opening_ + step);
    if (door_opening_ >= params_.door_travel) door_ = DoorMotion::kOpen;
  } else if (door_ == DoorMotion::kClosing) {
    door_opening_ = std::max(0.0, door_opening_ - step);
    if (door_opening_ <= 0.0) door_ = DoorMotion::kClosed;
  }
  if (machining_ == Machining::kRunning && sim_time >= machining_ends_) {
    machining_ = Machining::kDone;
  }
}

double MachineModel::machining_remaining_s(double sim_time) const {
  return machining_ == Machining::kRunning ? std::max(0.0, machining_ends_ - sim_time) : 0.0;
}

}  // namespace cell::sim
