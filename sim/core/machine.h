#pragma once
// The CNC machine's IO as the robot sees it: a sliding door (open/close takes travel/speed),
// the fixture clamp, the cycle-start button and the machining cycle, the outfeed conveyor.
// Like the real machine: cycle start is refused unless the door is closed and the clamp is
// closed; the door cannot be opened while machining; machining takes `machining_time_s`.
//
// Units: m, s (sim time). Thread safety: not thread-safe; owned by the simulation thread.

#include <string>

#include "absl/status/status.h"

namespace cell::sim {

enum class DoorMotion { kClosed, kOpening, kOpen, kClosing };
enum class Machining { kIdle, kRunning, kDone };

struct MachineParams {
  double door_travel = 0.6;  ///< m
  double door_speed = 0.4;   ///< m/s
  double machining_time_s = 20.0;
  double conveyor_speed = 0.2;  ///< m/s when running
};

class MachineModel {
 public:
  explicit MachineModel(const MachineParams& params) : params_(params) {}

  /// Commands; FAILED_PRECONDITION with the reason when the machine does not allow it.
  absl::Status SetDoor(bool open);
  absl::Status SetClamp(bool closed);
  absl::Status PressCycleStart(double sim_time);
  void SetConveyor(bool running) { conveyor_running_ = running; }
  /// Taking the finished part out acknowledges the cycle (Done → Idle).
  void AcknowledgeDone() {
    if (machining_ == Machining::kDone) machining_ = Machining::kIdle;
  }

  /// Advances door motion and the machining timer.
  void Step(double sim_time, double dt);

  double door_opening() const { return door_opening_; }  ///< m, 0 closed
  DoorMotion door() const { return door_; }
  bool clamp_closed() const { return clamp_closed_; }
  Machining machining() const { return machining_; }
  double machining_remaining_s(double sim_time) const;
  bool conveyor_running() const { return conveyor_running_; }
  double conveyor_speed() const { return conveyor_running_ ? params_.conveyor_speed : 0.0; }
  int cycles_started() const { return cycles_started_; }
  const MachineParams& params() const { return params_; }
  void set_machining_time(double s) { params_.machining_time_s = s; }

 private:
  MachineParams params_;
  double door_opening_ = 0.0;
  DoorMotion door_ = DoorMotion::kClosed;
  bool clamp_closed_ = false;
  Machining machining_ = Machining::kIdle;
  double machining_ends_ = 0.0;
  bool conveyor_running_ = false;
  int cycles_started_ = 0;
};

}  // namespace cell::sim
