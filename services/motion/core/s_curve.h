#pragma once
// One-dimensional jerk-limited motion profiles: the time-optimal rest-to-rest "S-curve" (seven
// phases of constant jerk +j, 0, -j, 0, -j, 0, +j) and the jerk-limited braking ramp (velocity
// to rest, three phases -j, 0, +j). Both exist in two flavours:
//  - optimal: the exact time-optimal profile under velocity V, acceleration A and jerk J limits
//    (closed form, the same case split as the lower bound in docs/targets.md);
//  - quantized: the fastest profile of the same family whose phase durations are all integer
//    multiples of a time quantum h. Its jerk switch times then lie on the sampling grid, so a
//    superposition of such profiles is a cubic polynomial on every grid interval and the
//    robot's quintic Hermite interpolation between grid samples reproduces it exactly.
//
// Ruckig (Berscheid & Kröger 2021) solves the general case; it is not packaged in Debian and
// these two rest-to-rest / to-rest cases have closed forms, so they are written here.
//
// Units: any consistent length unit (rad, m, or a normalized path parameter), seconds.
// Thread safety: plain immutable values.

#include <cstdint>

namespace cell::motion {

/// Position, velocity, acceleration and jerk of a 1-D motion at one instant.
struct MotionState {
  double p = 0.0;
  double v = 0.0;
  double a = 0.0;
  double j = 0.0;
};

/// Symmetric rest-to-rest profile from 0 to `distance`: jerk +jerk for jerk_time, 0 for
/// accel_time, -jerk for jerk_time, cruise for cruise_time, then the mirror image.
struct SCurve {
  double distance = 0.0;
  double jerk = 0.0;
  double jerk_time = 0.0;
  double accel_time = 0.0;
  double cruise_time = 0.0;
  /// Phase counts when quantized (jerk_time = n_jerk * quantum, ...); 0 when not quantized.
  int64_t n_jerk = 0, n_accel = 0, n_cruise = 0;

  double duration() const { return 4 * jerk_time + 2 * accel_time + cruise_time; }
  /// Duration of the acceleration phase (equal to the deceleration phase).
  double ramp_duration() const { return 2 * jerk_time + accel_time; }
  double peak_acceleration() const { return jerk * jerk_time; }
  double peak_velocity() const { return jerk * jerk_time * (jerk_time + accel_time); }
  /// State at time t; t <= 0 gives rest at 0, t >= duration() rest at `distance` (exactly).
  /// The second half is evaluated as the mirror image of the first, so the profile is exactly
  /// symmetric and ends exactly at `distance`.
  MotionState Evaluate(double t) const;
};

/// The exact time-optimal rest-to-rest profile for distance D >= 0 under limits V, A, J > 0.
/// Its duration equals RestToRestMinimumTime(D, V, A, J) (lower_bound.h).
SCurve OptimalSCurve(double distance, double v_max, double a_max, double j_max);

/// The fastest rest-to-rest profile whose phase durations are multiples of `quantum` > 0 and
/// whose peak jerk, acceleration and velocity are within the limits. Any distance > 0 takes at
/// least 4 quanta. Its duration is at most the optimal one plus 7 quanta (usually 1-3).
SCurve QuantizedSCurve(double distance, double v_max, double a_max, double j_max, double quantum);

/// Braking from velocity 1 (unit, scale it by the real start velocity) and zero acceleration
/// to rest: jerk -jerk for jerk_time, 0 for accel_time, +jerk for jerk_time. The velocity stays
/// in [0, 1] and the travelled distance is ramp_duration() / 2.
struct BrakingRamp {
  double jerk = 0.0;
  double jerk_time = 0.0;
  double accel_time = 0.0;
  int64_t n_jerk = 0, n_accel = 0;

  double duration() const { return 2 * jerk_time + accel_time; }
  double distance() const { return duration() / 2; }
  /// State at time t; t <= 0 gives (0, 1, 0, 0), t >= duration() rest at distance().
  MotionState Evaluate(double t) const;
};

/// Time-optimal unit braking ramp under acceleration A and jerk J limits (> 0).
BrakingRamp OptimalBrakingRamp(double a_max, double j_max);

/// Fastest unit braking ramp with phase durations that are multiples of `quantum` > 0.
BrakingRamp QuantizedBrakingRamp(double a_max, double j_max, double quantum);

}  // namespace cell::motion
