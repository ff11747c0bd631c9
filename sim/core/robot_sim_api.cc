// RobotSim: the Robot API entry points (thread-safe, called from gRPC threads).
#include <cmath>

#include "absl/strings/str_cat.h"
#include "services/common/core/status_macros.h"
#include "sim/core/physics/world.h"
#include "sim/core/robot_sim.h"
#include "sim/core/robot_sim_internal.h"

namespace cell::sim {
namespace {

bool ValidId(const std::string& id) {
  if (id.size() > 64) return false;
  for (char c : id) {
    if (!(std::isalnum(static_cast<unsigned char>(c)) || c == '_' || c == '.' || c == '-')) {
      return false;
    }
  }
  return true;
}

}  // namespace

SafetySnapshot RobotSim::SafetyLocked() const {
  SafetySnapshot s;
  s.stopped = safety_.stopped();
  s.cause = safety_.cause();
  s.inputs = safety_inputs_;
  s.stopped_at = safety_.stopped_at();
  s.watchdog_armed = watchdog_.armed();
  s.watchdog_tripped = watchdog_.tripped();
  s.retreating = retreating_;
  s.reason = safety_.stopped() ? SafetyCauseName(safety_.cause()) : retreat_reason_;
  return s;
}

void RobotSim::PublishSafetyLocked() {
  SafetySnapshot s = SafetyLocked();
  std::lock_guard<std::mutex> lock(published_mu_);
  published_safety_ = std::move(s);
  published_time_ = world_->time();
}

SafetySnapshot RobotSim::PublishedSafety(double* sim_time) const {
  SafetySnapshot s;
  {
    std::lock_guard<std::mutex> lock(published_mu_);
    s = published_safety_;
    if (sim_time != nullptr) *sim_time = published_time_;
  }
  s.watchdog_armed = watchdog_.armed();
  s.watchdog_tripped = watchdog_.tripped();
  return s;
}

RobotSnapshot RobotSim::Snapshot() const {
  std::lock_guard<std::mutex> lock(mu_);
  RobotSnapshot s;
  s.sim_time = world_->time();
  s.joint_names = robot_->actuated_joints();
  s.q = world_->JointPositions();
  s.qd = world_->JointVelocities();
  s.tau = last_tau_;
  s.temperature = thermal_->temperatures();
  const int finger = IndexOf(s.joint_names, "finger_left");
  if (finger >= 0) s.gripper_width = 2 * s.q[finger];
  s.gripper_force = gripper_->measured_force;
  s.object_held = gripper_->holding;
  s.X_W_base_odometry = X_W_base_odometry_;
  if (auto tcp = robot_->ForwardKinematics(s.q, "tcp"); tcp.ok()) s.X_base_tcp = *tcp;
  s.station = station_;
  s.safety = SafetyLocked();
  s.walking = walk_ != nullptr && walk_->active;
  s.moving = trajectory_ != nullptr || s.walking;
  if (trajectory_ != nullptr) s.trajectory_id = trajectory_->id;
  s.dynamics_model = controller_->has_dynamics_model();
  s.payload = controller_->payload();
  return s;
}

absl::StatusOr<std::string> RobotSim::StartTrajectory(const JointTrajectory& trajectory,
                                                      const ExecutionOptions& options) {
  if (!ValidId(options.id)) {
    return absl::InvalidArgumentError(
        absl::StrCat("trajectory_id '", options.id, "' must match [A-Za-z0-9_.-]{0,64}"));
  }
  if (!(options.speed_scaling > 0 && options.speed_scaling <= 1)) {
    return absl::InvalidArgumentError(
        absl::StrCat("speed_scaling = ", options.speed_scaling, " must lie in (0, 1]"));
  }
  if (!(options.progress_rate_hz > 0 && options.progress_rate_hz <= options_.control_rate_hz)) {
    return absl::InvalidArgumentError(absl::StrCat("progress_rate_hz = ", options.progress_rate_hz,
                                                   " must lie in (0, ", options_.control_rate_hz,
                                                   "]"));
  }
  for (double v : {options.start_tolerance, options.path_tolerance, options.goal_tolerance,
                   options.goal_time_tolerance_s}) {
    if (!std::isfinite(v) || v < 0) {
      return absl::InvalidArgumentError(
          absl::StrCat("tolerances must be finite and >= 0, got ", v));
    }
  }
  CELL_RETURN_IF_ERROR(ValidateTrajectory(*robot_, trajectory));
  const std::vector<int> indices = JointIndices(*robot_, trajectory);
  const int finger = IndexOf(robot_->actuated_joints(), "finger_left");
  for (size_t k = 0; k < indices.size(); ++k) {
    if (indices[k] == finger) {
      return absl::InvalidArgumentError(absl::StrCat(
          "trajectory.joint_names[", k, "] 'finger_left' is driven by the Gripper call"));
    }
  }

  std::lock_guard<std::mutex> lock(mu_);
  if (safety_.stopped()) {
    return absl::FailedPreconditionError(absl::StrCat(
        "safety stop (", SafetyCauseName(safety_.cause()), "): reset required before moving"));
  }
  if (retreating_) {
    return absl::FailedPreconditionError("the robot is retreating after a heartbeat timeout");
  }
  if (trajectory_ != nullptr) {
    return absl::FailedPreconditionError(
        absl::StrCat("trajectory '", trajectory_->id, "' is running"));
  }
  if (walk_ != nullptr && walk_->active) {
    return absl::FailedPreconditionError("the robot is walking");
  }
  if (shaker_.active()) return absl::FailedPreconditionError("the bin is shaking");
  const Eigen::VectorXd q = world_->JointPositions();
  const double tolerance =
      options.start_tolerance > 0 ? options.start_tolerance : options_.start_tolerance;
  for (size_t k = 0; k < indices.size(); ++k) {
    const double d = trajectory.points.front().positions[k] - q[indices[k]];
    if (std::abs(d) > tolerance) {
      return absl::FailedPreconditionError(absl::StrCat(
          "trajectory.points[0].positions[", k, "] (", trajectory.joint_names[k],
          ") = ", trajectory.points.front().positions[k], " is ", std::abs(d),
          " from the current position ", q[indices[k]], " (start tolerance ", tolerance, ")"));
    }
  }
  auto a = std::make_unique<ActiveTrajectory>(trajectory);
  a->id = options.id.empty() ? absl::StrCat("traj-", ++trajectory_counter_) : options.id;
  a->indices = indices;
  a->options = options;
  a->q_start = q_hold_;
  a->start_time = world_->time();
  a->duration = a->sampler.duration() / options.speed_scaling;
  a->progress.id = a->id;
  a->progress.joint_names = trajectory.joint_names;
  a->progress.duration = a->duration;
  a->next_progress = world_->time();
  finished_.erase(a->id);
  path_history_.clear();  // the watchdog retreat retraces only the trajectory that runs
  const std::string id = a->id;
  trajectory_ = std::move(a);
  return id;
}

absl::StatusOr<std::optional<ExecutionProgress>> RobotSim::WaitProgress(const std::string& id,
                                                                        uint64_t after_sequence,
                                                                        const StopPredicate& stop) {
  std::unique_lock<std::mutex> lock(mu_);
  while (true) {
    if (trajectory_ != nullptr && trajectory_->id == id) {
      if (trajectory_->progress.sequence > after_sequence) return {trajectory_->progress};
    } else if (auto it = finished_.find(id); it != finished_.end()) {
      return {it->second};
    } else {
      return absl::NotFoundError(absl::StrCat("trajectory '", id, "' is not known"));
    }
    if (stop() || (!running_ && options_.start_thread)) return {std::nullopt};
    if (!options_.start_thread) {
      lock.unlock();
      AdvanceForTest(0.01);
      lock.lock();
    } else {
      progress_cv_.wait_for(lock, std::chrono::milliseconds(20));
    }
  }
}

std::string RobotSim::CancelTrajectory(const std::string& id) {
  std::lock_guard<std::mutex> lock(mu_);
  if (trajectory_ == nullptr || (!id.empty() && trajectory_->id != id) || trajectory_->retreat) {
    return "";
  }
  trajectory_->cancel_requested = true;
  return trajectory_->id;
}

absl::StatusOr<GripperResult> RobotSim::Gripper(const GripperCommand& c,
                                                const StopPredicate& stop) {
  const int finger = IndexOf(robot_->actuated_joints(), "finger_left");
  if (finger < 0) return absl::FailedPreconditionError("the robot has no gripper");
  const model::JointLimits& l = robot_->FindJoint("finger_left")->limits;
  const double width_max = 2 * l.upper, width_min = 2 * l.lower;
  if (!std::isfinite(c.width) || c.width < width_min - 1e-9 || c.width > width_max + 1e-9) {
    return absl::InvalidArgumentError(
        absl::StrCat("width = ", c.width, " m outside [", width_min, ", ", width_max, "]"));
  }
  if (!std::isfinite(c.speed) || c.speed <= 0 || c.speed > 2 * l.velocity + 1e-9) {
    return absl::InvalidArgumentError(
        absl::StrCat("speed = ", c.speed, " m/s outside (0, ", 2 * l.velocity, "]"));
  }
  if (!std::isfinite(c.force) || c.force <= 0 || c.force > l.effort + 1e-9) {
    return absl::InvalidArgumentError(
        absl::StrCat("force = ", c.force, " N outside (0, ", l.effort, "]"));
  }
  std::unique_lock<std::mutex> lock(mu_);
  if (safety_.stopped()) {
    return absl::FailedPreconditionError(
        absl::StrCat("safety stop (", SafetyCauseName(safety_.cause()), "): reset required"));
  }
  GripperState& g = *gripper_;
  g.command = c;
  g.active = true;
  g.started = world_->time();
  g.target = c.width / 2;
  g.ramp = world_->JointPositions()[finger];
  g.force_limit = c.force;
  g.stalled_for = 0.0;
  const uint64_t generation = ++g.generation;
  while (gripper_->generation == generation) {
    if (stop()) return absl::DeadlineExceededError("gripper call ended before the fingers stopped");
    if (!options_.start_thread) {
      lock.unlock();
      AdvanceForTest(0.01);
      lock.lock();
    } else {
      progress_cv_.wait_for(lock, std::chrono::milliseconds(20));
    }
  }
  return gripper_->result;
}

}  // namespace cell::sim
