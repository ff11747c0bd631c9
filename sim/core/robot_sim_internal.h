#pragma once
// Private state of RobotSim shared by its implementation files.

#include <map>
#include <string>

#include "sim/core/robot_sim.h"
#include "sim/core/trajectory.h"

namespace cell::sim {

struct RobotSim::ActiveTrajectory {
  explicit ActiveTrajectory(const JointTrajectory& t) : trajectory(t), sampler(t) {}
  std::string id;
  JointTrajectory trajectory;
  TrajectorySampler sampler;
  std::vector<int> indices;  ///< actuated index of each trajectory joint
  ExecutionOptions options;
  Eigen::VectorXd q_start;  ///< all actuated joints at start (others hold these)
  double start_time = 0.0;  ///< sim
  double duration = 0.0;    ///< sim seconds at the speed scaling
  double next_progress = 0.0;
  bool cancel_requested = false;
  bool retreat = false;
  ExecutionProgress progress;
  /// Strongest robot contact per pair during this trajectory (AddRobotContactsLocked), N.
  std::map<std::string, StrongestContact> contacts;
  Eigen::Isometry3d X_base_tcp_desired = Eigen::Isometry3d::Identity();
};

struct RobotSim::GripperState {
  bool active = false;
  GripperCommand command;
  double started = 0.0;
  double target = 0.0;  ///< finger joint target (half opening), m
  double ramp = 0.0;    ///< current ramped target, m
  double force_limit = 100.0;
  double stalled_for = 0.0;
  double squeeze = 0.0;  ///< closing force while an object blocks the jaws, N
  bool holding = false;
  uint64_t generation = 0;
  GripperResult result;
  double measured_force = 0.0;
};

struct RobotSim::WalkState {
  bool active = false;
  std::string target;
  Eigen::Isometry3d from = Eigen::Isometry3d::Identity();
  Eigen::Isometry3d to_true = Eigen::Isometry3d::Identity();
  Eigen::Isometry3d to_odometry = Eigen::Isometry3d::Identity();
  double start = 0.0;
  double duration = 0.0;
  uint64_t generation = 0;
  WalkResult result;
};

/// Index of `name` in `names` (e.g. RobotModel::actuated_joints()), -1 when absent.
inline int IndexOf(const std::vector<std::string>& names, const std::string& name) {
  for (size_t i = 0; i < names.size(); ++i) {
    if (names[i] == name) return static_cast<int>(i);
  }
  return -1;
}

/// Interpolates x, y, yaw (and z) between two base poses with a smooth 0→1 profile s.
Eigen::Isometry3d InterpolateBase(const Eigen::Isometry3d& a, const Eigen::Isometry3d& b, double s);

/// Angle of the rotation between two rotations, rad.
double RotationAngle(const Eigen::Matrix3d& a, const Eigen::Matrix3d& b);

}  // namespace cell::sim
