#pragma once
// Internal: the two path kinds of TimeParameterize (time_parameterization.h). Inputs are
// validated by the caller; `plan` are the limits the motion is planned with (the real limits
// reduced by kLimitMargin), `limits` the real ones.

#include <cstdint>
#include <vector>

#include "Eigen/Core"
#include "absl/status/statusor.h"
#include "services/motion/core/lower_bound.h"
#include "services/motion/core/time_parameterization.h"
#include "services/motion/core/timed_trajectory.h"

namespace cell::motion::internal {

/// Relative reduction of the limits during planning, so that the roundoff of the robot's
/// interpolation formula never crosses the real limits.
inline constexpr double kLimitMargin = 1e-6;

/// Consecutive points closer than this (max-norm, rad) are one point; a start velocity
/// below it (max-norm, rad/s) is rest.
inline constexpr double kDuplicate = 1e-12;

/// Largest number of samples of a trajectory (66 min at 8 ms).
inline constexpr int64_t kMaxSamples = 500000;

/// True when the start velocity is not rest.
bool Moving(const TimingOptions& options);

/// FAILED_PRECONDITION when `samples` is over kMaxSamples.
absl::Status CheckSampleCount(int64_t samples, double sample_dt);

KinematicLimits ScaledLimits(const KinematicLimits& limits, double factor);

/// Indices of the points kept after removing consecutive duplicates; the first and the last
/// point are always kept (an interior point within kDuplicate of the last one is replaced).
std::vector<int> DistinctPoints(const std::vector<Eigen::VectorXd>& path);

/// kWaypoints: superposed S-curves with blended corners (and the braking term). Interior
/// points within kDuplicate of the segment between their neighbours are dropped (colinear).
absl::StatusOr<TimedTrajectory> TimeWaypoints(const std::vector<Eigen::VectorXd>& path,
                                              const KinematicLimits& plan,
                                              const TimingOptions& options, bool blend);

/// kDense: quintic B-spline fit, S-curve along it and uniform time dilation.
absl::StatusOr<TimedTrajectory> TimeDense(const std::vector<Eigen::VectorXd>& path,
                                          const KinematicLimits& plan,
                                          const KinematicLimits& limits,
                                          const TimingOptions& options);

}  // namespace cell::motion::internal
