#include "services/supervisor/core/test/scripted_port.h"

#include <algorithm>

#include "absl/strings/str_cat.h"

namespace cell::supervisor::testing {

void ScriptedPort::ScriptPicks(std::vector<HoldOutcome> outcomes) {
  absl::MutexLock lock(&mu_);
  picks_.assign(outcomes.begin(), outcomes.end());
}

void ScriptedPort::ScriptGraspCounts(std::vector<int> counts) {
  absl::MutexLock lock(&mu_);
  grasp_counts_.assign(counts.begin(), counts.end());
}

void ScriptedPort::ScriptPlanFailures(int n) {
  absl::MutexLock lock(&mu_);
  plan_failures_ = n;
}

void ScriptedPort::ScriptLoadFailures(int n) {
  absl::MutexLock lock(&mu_);
  load_failures_ = n;
}

void ScriptedPort::SetDown(const std::string& service, bool down) {
  absl::MutexLock lock(&mu_);
  if (down) {
    down_.insert(service);
  } else {
    down_.erase(service);
  }
}

void ScriptedPort::SetEmergencyStop(bool pressed) {
  absl::MutexLock lock(&mu_);
  estop_ = pressed;
  if (pressed) reset_required_ = true;
}

void ScriptedPort::SetBinParts(int n) {
  absl::MutexLock lock(&mu_);
  bin_ = n;
}

void ScriptedPort::TakeDownAfter(const std::string& call, const std::string& service) {
  absl::MutexLock lock(&mu_);
  down_after_call_ = call;
  down_after_service_ = service;
}

void ScriptedPort::CloseGate(const std::string& call) {
  absl::MutexLock lock(&mu_);
  gate_ = call;
}

void ScriptedPort::WaitAtGate() {
  absl::MutexLock lock(&mu_);
  mu_.Await(absl::Condition(&at_gate_));
}

void ScriptedPort::OpenGate() {
  absl::MutexLock lock(&mu_);
  gate_.clear();
}

std::vector<std::string> ScriptedPort::Calls() const {
  absl::MutexLock lock(&mu_);
  return calls_;
}

int ScriptedPort::Count(const std::string& call) const {
  absl::MutexLock lock(&mu_);
  return static_cast<int>(std::count(calls_.begin(), calls_.end(), call));
}

std::vector<int> ScriptedPort::PlannedOptions() const {
  absl::MutexLock lock(&mu_);
  return planned_;
}

int ScriptedPort::bin_parts() const {
  absl::MutexLock lock(&mu_);
  return bin_;
}

int ScriptedPort::conveyor_parts() const {
  absl::MutexLock lock(&mu_);
  return conveyor_;
}

bool ScriptedPort::holding() const {
  absl::MutexLock lock(&mu_);
  return holding_;
}

bool ScriptedPort::fixture_part() const {
  absl::MutexLock lock(&mu_);
  return fixture_;
}

int ScriptedPort::cycles_started() const {
  absl::MutexLock lock(&mu_);
  return cycles_started_;
}

absl::Status ScriptedPort::Begin(const std::string& call, const std::string& service,
                                 double robot_s, bool moves) {
  calls_.push_back(call);
  if (!gate_.empty() && call == gate_) {
    at_gate_ = true;
    mu_.Await(absl::Condition(
        +[](std::string* gate) { return gate->empty(); }, &gate_));
    at_gate_ = false;
  }
  if (!service.empty() && down_.count(service) != 0) {
    return absl::UnavailableError(absl::StrCat(service, " unavailable: connection refused"));
  }
  if (moves && (estop_ || reset_required_)) {
    return absl::FailedPreconditionError("robot in a safety stop: emergency stop");
  }
  time_ += robot_s;
  if (!down_after_call_.empty() && call == down_after_call_) {
    down_.insert(down_after_service_);
    down_after_call_.clear();
  }
  return absl::OkStatus();
}

absl::StatusOr<StepReport> ScriptedPort::Walk(Station to, const StopFn&) {
  absl::MutexLock lock(&mu_);
  if (absl::Status st = Begin(absl::StrCat("Walk:", StationName(to)), "robot", 2.0, true);
      !st.ok()) {
    return st;
  }
  StepReport r;
  r.robot_s = 2.0;
  return r;
}

absl::StatusOr<LookReport> ScriptedPort::LookIntoBin(const std::function<void(int)>& on_step,
                                                     const StopFn&) {
  on_step(2);
  on_step(3);
  on_step(4);
  absl::MutexLock lock(&mu_);
  if (absl::Status st = Begin("LookIntoBin", "perception", 1.0, true); !st.ok()) return st;
  LookReport r;
  r.parts_found = bin_;
  r.parts_pickable = std::min(bin_, 5);
  r.compute_s = 0.1;
  return r;
}

absl::StatusOr<GraspReport> ScriptedPort::PlanGrasps(const StopFn&) {
  absl::MutexLock lock(&mu_);
  if (absl::Status st = Begin("PlanGrasps", "grasp", 0.0, false); !st.ok()) return st;
  int n = 3;
  if (!grasp_counts_.empty()) {
    n = grasp_counts_.front();
    grasp_counts_.pop_front();
  }
  GraspReport r;
  for (int i = 0; i < n; ++i) {
    GraspOption o;
    o.index = i;
    o.part_type = "bracket";
    o.p_base_tcp = Eigen::Vector3d(0.5 + 0.05 * i, 0.0, 0.2);
    o.score = 1.0 - 0.1 * i;
    r.options.push_back(o);
  }
  if (n == 0) r.reason = "NO_GRASP: every candidate collides";
  r.compute_s = 0.02;
  return r;
}

absl::StatusOr<StepReport> ScriptedPort::PlanPick(int option_index, const StopFn&) {
  absl::MutexLock lock(&mu_);
  if (absl::Status st = Begin("PlanPick", "motion", 0.0, false); !st.ok()) return st;
  planned_.push_back(option_index);
  StepReport r;
  r.compute_s = 0.2;
  if (plan_failures_ > 0) {
    --plan_failures_;
    r.ok = false;
    r.reason = "no path";
  }
  return r;
}

absl::StatusOr<PickReport> ScriptedPort::ExecutePick(const StopFn&) {
  absl::MutexLock lock(&mu_);
  if (absl::Status st = Begin("ExecutePick", "robot", 4.0, true); !st.ok()) return st;
  PickReport r;
  r.outcome = HoldOutcome::kHeld;
  if (!picks_.empty()) {
    r.outcome = picks_.front();
    picks_.pop_front();
  }
  if (r.outcome == HoldOutcome::kHeld) {
    --bin_;
    holding_ = true;
  } else {
    r.ok = false;
    r.reason = "gripper closed to 2 mm";
  }
  return r;
}

absl::StatusOr<StepReport> ScriptedPort::ShakeBin(const StopFn&) {
  absl::MutexLock lock(&mu_);
  if (absl::Status st = Begin("ShakeBin", "robot", 3.0, true); !st.ok()) return st;
  return StepReport{};
}

absl::StatusOr<MachineReport> ScriptedPort::Machine() {
  absl::MutexLock lock(&mu_);
  calls_.push_back("Machine");
  time_ += 0.05;
  MachineReport m;
  m.door_open = door_open_;
  m.clamp_closed = clamp_;
  if (machining_end_ >= 0 && time_ >= machining_end_) {
    machining_end_ = -1.0;
    machined_ = true;
  }
  m.machining = machining_end_ >= 0;
  m.remaining_s = m.machining ? machining_end_ - time_ : 0.0;
  m.done = machined_ && fixture_;
  m.cycles_started = cycles_started_;
  return m;
}

absl::StatusOr<StepReport> ScriptedPort::LocateFixture(const StopFn&) {
  absl::MutexLock lock(&mu_);
  if (absl::Status st = Begin("LocateFixture", "perception", 0.5, false); !st.ok()) return st;
  return StepReport{};
}

absl::StatusOr<StepReport> ScriptedPort::SetDoor(bool open, const StopFn&) {
  absl::MutexLock lock(&mu_);
  if (absl::Status st = Begin(open ? "OpenDoor" : "CloseDoor", "robot", 2.0, false); !st.ok()) {
    return st;
  }
  StepReport r;
  if (open && machining_end_ >= 0) {
    r.ok = false;
    r.reason = "the door cannot open while machining";
    return r;
  }
  door_open_ = open;
  return r;
}

absl::StatusOr<StepReport> ScriptedPort::SetClamp(bool closed) {
  absl::MutexLock lock(&mu_);
  if (absl::Status st = Begin(closed ? "Clamp" : "Unclamp", "robot", 0.5, false); !st.ok()) {
    return st;
  }
  clamp_ = closed;
  return StepReport{};
}

absl::StatusOr<PickReport> ScriptedPort::Unload(const StopFn&) {
  absl::MutexLock lock(&mu_);
  if (absl::Status st = Begin("Unload", "motion", 4.0, true); !st.ok()) return st;
  PickReport r;
  if (!fixture_ || clamp_ || !door_open_ || holding_) {
    r.ok = false;
    r.outcome = HoldOutcome::kNothingHeld;
    r.reason = "nothing to unload, clamp closed, door closed or gripper full";
    return r;
  }
  fixture_ = false;
  machined_ = false;
  holding_ = true;
  return r;
}

absl::StatusOr<StepReport> ScriptedPort::PlaceOnConveyor(const StopFn&) {
  absl::MutexLock lock(&mu_);
  if (absl::Status st = Begin("PlaceOnConveyor", "motion", 3.0, true); !st.ok()) return st;
  StepReport r;
  if (!holding_) {
    r.ok = false;
    r.reason = "nothing held";
    return r;
  }
  holding_ = false;
  ++conveyor_;
  return r;
}

absl::StatusOr<StepReport> ScriptedPort::Load(const StopFn&) {
  absl::MutexLock lock(&mu_);
  if (absl::Status st = Begin("Load", "motion", 4.0, true); !st.ok()) return st;
  StepReport r;
  if (!holding_ || fixture_ || !door_open_) {
    r.ok = false;
    r.reason = "nothing held, fixture occupied or door closed";
    return r;
  }
  if (load_failures_ > 0) {
    --load_failures_;
    r.ok = false;
    r.reason = "insertion blocked 2 mm above the seat";
    return r;
  }
  holding_ = false;
  fixture_ = true;
  return r;
}

absl::StatusOr<StepReport> ScriptedPort::PressCycleStart(const StopFn&) {
  absl::MutexLock lock(&mu_);
  if (absl::Status st = Begin("PressCycleStart", "robot", 1.0, true); !st.ok()) return st;
  StepReport r;
  if (door_open_ || !clamp_ || !fixture_) {
    r.ok = false;
    r.reason = "cycle start refused: door open, clamp open or fixture empty";
    return r;
  }
  machining_end_ = time_ + kMachiningS;
  ++cycles_started_;
  return r;
}

absl::StatusOr<StepReport> ScriptedPort::MoveToSafePose(const StopFn&) {
  absl::MutexLock lock(&mu_);
  if (absl::Status st = Begin("MoveToSafePose", "robot", 1.5, true); !st.ok()) return st;
  return StepReport{};
}

absl::Status ScriptedPort::StopMotion() {
  absl::MutexLock lock(&mu_);
  calls_.push_back("StopMotion");
  return absl::OkStatus();
}

absl::StatusOr<bool> ScriptedPort::Holding() {
  absl::MutexLock lock(&mu_);
  return holding_;
}

absl::StatusOr<double> ScriptedPort::RobotTime() {
  absl::MutexLock lock(&mu_);
  time_ += 0.01;  // the robot's clock runs
  return time_;
}

absl::StatusOr<SafetyReport> ScriptedPort::Safety() {
  absl::MutexLock lock(&mu_);
  SafetyReport r;
  r.emergency_stop = estop_;
  r.reset_required = reset_required_;
  r.message = estop_ ? "emergency stop pressed" : "";
  r.robot_time_s = time_;
  return r;
}

absl::Status ScriptedPort::ResetSafety(const std::string& user) {
  absl::MutexLock lock(&mu_);
  calls_.push_back(absl::StrCat("ResetSafety:", user));
  if (estop_) return absl::FailedPreconditionError("emergency stop still pressed");
  reset_required_ = false;
  return absl::OkStatus();
}

bool ScriptedPort::Healthy(std::vector<std::string>* down) {
  absl::MutexLock lock(&mu_);
  down->assign(down_.begin(), down_.end());
  return down_.empty();
}

}  // namespace cell::supervisor::testing
