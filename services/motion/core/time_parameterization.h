#pragma once
// Time parameterization of joint-space paths under per-joint velocity, acceleration and jerk
// limits. Two kinds of path:
//
// kWaypoints (a free-space path of a few straight joint-space segments). Every segment gets
// the time-optimal jerk-limited rest-to-rest profile of its normalized parameter s in [0, 1]
// (limits V_s = min_i V_i / |d_i|, A_s, J_s alike), which is time-optimal along that straight
// line, and equals the per-joint lower bound when one joint limits all three. Corners are
// blended by superposition: the next segment starts during the previous one's deceleration
// (q(t) = q_0 + sum_k s_k(t - t_k) d_k). The overlap at every corner is the largest one (up to
// the shorter of the two ramps, times corner_scale) for which the summed velocity,
// acceleration and jerk are still within the limits, checked exactly; overlap 0 stops at the
// waypoint. The blend leaves the polyline; TimedTrajectory::blends reports each corner's
// window and largest deviation, and TimingOptions::corner_scale lets the caller ask for
// smaller blends at given corners (the planner validates the blended motion against collision
// and retries with smaller blends, 0 at worst, which follows the polyline exactly). Interior
// points on the straight line between their neighbours are no corners and are passed through.
//
// kDense (a Cartesian line: hundreds of points a few mm apart, nearly straight in joint space).
// A clamped quintic B-spline in cumulative chord length is fitted by least squares, with as
// few uniform knots as keep it within dense_tolerance of the points (it starts and ends
// exactly at the first and last point); the rest-to-rest S-curve of its parameter uses the
// limits divided by the largest |dq/ds|, and a uniform time dilation k (v/k, a/k², j/k³),
// computed from a dense sampling pass over the curvature terms with a 0.1 % margin, makes
// every limit hold (on curved paths a lower parameter speed limit is tried first when it beats
// the larger dilation). When no curve stays within dense_tolerance (a sharp corner among the
// points) the polyline is followed exactly instead, stopping at every point.
//
// Start velocity: a jerk-limited braking term along the start velocity (from v0 with zero
// acceleration to rest, synchronized over the joints, travelling v0 * T_brake / 2) is
// superposed on the motion; the first segment starts from where braking ends, goes straight to
// the second point and overlaps the braking like a corner blend. With corner_scale[0] = 0 (or
// blend = false) the robot brakes, comes straight back to the first point and then follows the
// polyline, so only the braking line leaves it. The start is reported as a blend of waypoint 0
// (window: until the first segment ends). kDense brakes, comes back to the first point and then
// follows the curve. The end is always at rest.
//
// Sampling. All jerk switch times are integer multiples of the sample period h, so the motion
// is a cubic on every interval [t_n, t_n+1] and the robot's quintic Hermite interpolation of
// the exact samples (sim/core/trajectory.h TrajectorySampler) reproduces it: limits hold for
// the interpolated motion, not only at the samples (kWaypoints exactly; kDense, whose curve is
// not polynomial in time, is checked with CheckInterpolatedLimits and dilated further when
// needed). Internally the limits are reduced by 1e-6 (relative) so that floating-point
// roundoff of the interpolation never crosses them. Every returned trajectory has passed
// CheckInterpolatedLimits (interpolation_check.h) before it is returned. Quantizing phase
// durations to h costs a few periods per segment over the continuous optimum.
//
// The 1-D profiles are the time-optimal "double S" velocity profile (Biagiotti & Melchiorri,
// "Trajectory Planning for Automatic Machines and Robots", 2008); corners are blended by
// overlapping consecutive point-to-point motions, as industrial controllers do. Ruckig
// (Berscheid & Kröger 2021), which does this in general, is not packaged in Debian.
//
// Units: rad, rad/s, rad/s², rad/s³ (m, m/s, ... for prismatic joints), s. Thread safety: a pure
// function of its arguments, safe to call concurrently.

#include <vector>

#include "Eigen/Core"
#include "absl/status/statusor.h"
#include "services/motion/core/interpolation_check.h"
#include "services/motion/core/lower_bound.h"
#include "services/motion/core/timed_trajectory.h"

namespace cell::motion {

enum class PathKind {
  kWaypoints,  ///< few waypoints, straight lines between (free-space path)
  kDense,      ///< densely interpolated curve (Cartesian), follow closely
};

struct TimingOptions {
  PathKind kind = PathKind::kWaypoints;
  /// s, in [1e-3, 1]: samples are exactly this far apart (the last one is the end).
  double sample_dt = 0.008;
  /// rad/s per joint at t = 0 (zero acceleration assumed), |v_i| <= V_i; empty = at rest.
  Eigen::VectorXd start_velocity;
  /// kWaypoints: blend corners (false = stop at every waypoint, exactly on the polyline).
  bool blend = true;
  /// kWaypoints: per index of the given path (empty = all 1), in [0, 1]: scales the largest
  /// overlap tried at that waypoint (0 = stop there). Index 0 scales the blend of the braking
  /// with the first segment when start_velocity is non-zero (0 = brake, come back to the first
  /// point, then follow the polyline). The last entry is unused.
  std::vector<double> corner_scale;
  /// kDense: rad, largest joint-space distance of the fitted curve from the given polyline
  /// (1e-4 rad is 0.1 mm at 1 m from the axis).
  double dense_tolerance = 1e-4;
};

/// Time-parameterizes `path` (>= 1 point; duplicate consecutive points, colinear points and
/// very short segments are tolerated) under `limits` (see the file comment). Returns samples
/// every options.sample_dt from 0 to the duration with exact positions, velocities and
/// accelerations; the end is at rest at path.back(), and the start at path.front() with
/// options.start_velocity. A single point (at rest) gives one sample at t = 0.
/// INVALID_ARGUMENT naming the value for: empty path, points of different sizes, non-finite
/// values, limits not finite and > 0 or of the wrong size, a start velocity of the wrong size,
/// non-finite or over its limit, sample_dt outside [1e-3, 1], corner_scale of the wrong size or
/// outside [0, 1], dense_tolerance <= 0. FAILED_PRECONDITION when the trajectory would need
/// more than 500000 samples (limits far too low for the path). INTERNAL if the final limit
/// check failed (a defect; never returned as a success).
absl::StatusOr<TimedTrajectory> TimeParameterize(const std::vector<Eigen::VectorXd>& path,
                                                 const KinematicLimits& limits,
                                                 const TimingOptions& options = {});

}  // namespace cell::motion
