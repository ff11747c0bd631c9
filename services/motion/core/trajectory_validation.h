#pragma once
// Internal: exact validation of time-parameterized trajectories, as the robot will execute
// them (quintic interpolation between points when accelerations are given, cubic Hermite when
// only velocities are, chord slopes otherwise; the simulator's TrajectorySampler does the same).
//
// Between two checked states no robot point moves more than `step`: each interval between
// trajectory points is subdivided using the collision model's displacement bound applied to a
// bound of each joint's travel within the interval (its largest speed from the interpolating
// polynomial's derivative, sampled densely with a safety factor).
//
// Thread safety: free functions.
#include <vector>

#include "Eigen/Core"
#include "services/motion/core/state_checker.h"
#include "services/motion/core/time_parameterization.h"

namespace cell::motion::internal {

/// Piecewise polynomial through trajectory points (group joints).
class PiecewiseTrajectory {
 public:
  /// `qd` / `qdd` may be empty (derived). Times strictly increasing.
  PiecewiseTrajectory(std::vector<double> t, std::vector<Eigen::VectorXd> q,
                      std::vector<Eigen::VectorXd> qd, std::vector<Eigen::VectorXd> qdd);
  explicit PiecewiseTrajectory(const TimedTrajectory& trajectory);

  double duration() const { return t_.empty() ? 0.0 : t_.back(); }
  int intervals() const { return static_cast<int>(coefficients_.size()); }
  double interval_start(int i) const { return t_[i]; }
  double interval_end(int i) const { return t_[i + 1]; }
  /// Position, velocity, acceleration, jerk at t (clamped to the duration).
  void Evaluate(double t, Eigen::VectorXd* q, Eigen::VectorXd* qd = nullptr,
                Eigen::VectorXd* qdd = nullptr, Eigen::VectorXd* qddd = nullptr) const;
  /// Largest |velocity| per joint within interval i (dense sampling plus a margin).
  Eigen::VectorXd MaxSpeed(int i) const;

 private:
  int Find(double t) const;
  std::vector<double> t_;
  std::vector<Eigen::MatrixXd> coefficients_;  ///< per interval: joints x 6 (c0..c5)
  Eigen::VectorXd end_;
};

struct TrajectoryCheck {
  bool free = true;
  double time_s = 0.0;  ///< first collision
  Contact contact;
  long states = 0;
};

/// Checks the whole trajectory against `checker` (group joints over its template) at `step`.
TrajectoryCheck CheckTrajectoryCollisions(StateChecker& checker, const PiecewiseTrajectory& traj,
                                          double step);

}  // namespace cell::motion::internal
