#pragma once
// Time-parameterized joint trajectories as the robot receives them: validation of everything
// that came from the network (names, counts, NaN, limits, time stamps) and sampling at the
// control rate by piecewise-quintic (positions, velocities, accelerations given) or cubic
// Hermite interpolation (velocities given) between points.
//
// Units: rad, rad/s, rad/s² (m for prismatic joints); time in s from the trajectory start.
// Thread safety: plain values; Sampler is immutable after construction.

#include <string>
#include <vector>

#include "Eigen/Core"
#include "absl/status/status.h"
#include "services/common/model/robot_model.h"

namespace cell::sim {

struct TrajectoryPoint {
  double time_from_start = 0.0;
  std::vector<double> positions;
  std::vector<double> velocities;     ///< empty or one per joint
  std::vector<double> accelerations;  ///< empty or one per joint
};

struct JointTrajectory {
  std::vector<std::string> joint_names;
  std::vector<TrajectoryPoint> points;
};

/// Checks a trajectory against the robot: known, distinct, actuated joint names; one value per
/// joint in every point; finite values; positions within limits; |velocity| within limits;
/// strictly increasing times from >= 0. INVALID_ARGUMENT naming the field and the value, e.g.
/// "trajectory.points[3].positions[2] (arm_joint_2) = 3.4 rad outside [-2.9, 2.9]".
absl::Status ValidateTrajectory(const model::RobotModel& robot, const JointTrajectory& trajectory);

/// Index in RobotModel::actuated_joints() of each trajectory joint (validated trajectory).
std::vector<int> JointIndices(const model::RobotModel& robot, const JointTrajectory& trajectory);

struct JointSample {
  Eigen::VectorXd q;
  Eigen::VectorXd qd;
  Eigen::VectorXd qdd;
};

class TrajectorySampler {
 public:
  /// `trajectory` must be valid. A single point is a hold at that point.
  explicit TrajectorySampler(const JointTrajectory& trajectory);
  double duration() const { return duration_; }
  /// Desired state at time t (clamped to [0, duration]).
  JointSample Sample(double t) const;

 private:
  struct Segment {
    double t0 = 0.0, t1 = 0.0;
    Eigen::MatrixXd coefficients;  ///< rows: joints, cols: c0..c5 in τ = t - t0
  };
  std::vector<Segment> segments_;
  Eigen::VectorXd hold_;
  double duration_ = 0.0;
};

}  // namespace cell::sim
