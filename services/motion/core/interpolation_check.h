#pragma once
// Exact limit check of a sampled trajectory as the robot executes it: consecutive samples
// (t, q, qd, qdd) are joined by the quintic Hermite polynomial of sim/core/trajectory.cc
// (TrajectorySampler), and the largest |velocity|, |acceleration| and |jerk| of every
// polynomial on its interval are found analytically (endpoints and interior critical points,
// the roots of the next derivative, bracketed on monotone pieces).
//
// Thread safety: free functions on values.

#include "Eigen/Core"
#include "absl/status/status.h"
#include "services/motion/core/lower_bound.h"
#include "services/motion/core/timed_trajectory.h"

namespace cell::motion {

/// Per joint, the largest |qd|, |qdd| and |qddd| of the interpolated trajectory.
struct InterpolationPeaks {
  Eigen::VectorXd velocity, acceleration, jerk;
};

/// Peaks of the quintic interpolation. Precondition: a structurally valid trajectory (sizes
/// match, >= 1 sample, strictly increasing times).
InterpolationPeaks ComputeInterpolationPeaks(const TimedTrajectory& trajectory);

/// OK when the robot's quintic interpolation of `trajectory` respects every limit, allowing a
/// relative `relative_tolerance` and the floating-point roundoff of the interpolation formula
/// (a few ulps of the joint's largest |q| on the trajectory divided by dt^k: at dt = 8 ms and
/// |q| <= 3 rad about 2e-10 rad/s, 2e-7 rad/s², 1e-4 rad/s³). INVALID_ARGUMENT for malformed
/// trajectories (sizes, NaN, times), FAILED_PRECONDITION naming joint, quantity, value, limit and
/// time interval otherwise. `worst_ratio` (optional) receives the largest |value| / (limit (1 +
/// relative_tolerance) + roundoff floor) over joints, quantities and intervals: <= 1 means every
/// limit holds (below 1 it may be an upper bound rather than the exact ratio: cheap bounds stand in
/// for peaks that are clearly within the limits).
absl::Status CheckInterpolatedLimits(const TimedTrajectory& trajectory,
                                     const KinematicLimits& limits,
                                     double relative_tolerance = 1e-9,
                                     double* worst_ratio = nullptr);

}  // namespace cell::motion
