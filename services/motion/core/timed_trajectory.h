#pragma once
// A time-parameterized joint trajectory as the motion service returns it: samples with exact
// positions, velocities and accelerations that the robot joins by quintic Hermite
// interpolation (sim/core/trajectory.h TrajectorySampler), plus what the parameterization
// reports about where it left the given path.
//
// Units: rad, rad/s, rad/s² (m for prismatic joints), s from the trajectory start.
// Thread safety: plain value.

#include <vector>

#include "Eigen/Core"

namespace cell::motion {

/// One place where the trajectory leaves the given polyline: a blended corner, or the start
/// when the robot was moving (it first brakes along its start velocity).
struct BlendReport {
  int waypoint = 0;        ///< index in the given path (0 for the start)
  double t_begin = 0.0;    ///< s, the trajectory is on the given polyline outside
  double t_end = 0.0;      ///<    [t_begin, t_end] of every report
  double overlap = 0.0;    ///< s, time during which the two adjacent motions superpose
  double deviation = 0.0;  ///< rad, largest joint-space (Euclidean) distance to the polyline
};

struct TimedTrajectory {
  std::vector<double> t;  ///< strictly increasing, t[0] = 0, t.back() = duration
  std::vector<Eigen::VectorXd> q, qd, qdd;
  /// Corners (and the start) where the trajectory leaves the given polyline (kWaypoints).
  std::vector<BlendReport> blends;
  /// rad, largest joint-space distance of the trajectory (interpolated as the robot does) from
  /// the given polyline: max of the blend deviations (kWaypoints), or of the fitted curve
  /// (kDense).
  double path_deviation = 0.0;
  /// kDense: uniform time dilation applied to the S-curve along the fitted curve (>= 0).
  double time_dilation = 1.0;

  double duration() const { return t.empty() ? 0.0 : t.back(); }
};

}  // namespace cell::motion
