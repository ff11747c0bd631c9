#include "services/motion/core/time_parameterization.h"

#include <cmath>
#include <string>

#include "absl/strings/str_cat.h"
#include "services/common/core/status_macros.h"
#include "services/motion/core/timing_internal.h"

namespace cell::motion {
namespace {

absl::Status ValidateInputs(const std::vector<Eigen::VectorXd>& path, const KinematicLimits& limits,
                            const TimingOptions& options) {
  if (path.empty()) return absl::InvalidArgumentError("path is empty (needs >= 1 point)");
  const int dof = static_cast<int>(path.front().size());
  if (dof == 0) return absl::InvalidArgumentError("path[0] has no joint values");
  for (size_t p = 0; p < path.size(); ++p) {
    if (path[p].size() != dof) {
      return absl::InvalidArgumentError(
          absl::StrCat("path[", p, "] has ", path[p].size(), " joint values, path[0] has ", dof));
    }
    for (int i = 0; i < dof; ++i) {
      if (!std::isfinite(path[p][i])) {
        return absl::InvalidArgumentError(
            absl::StrCat("path[", p, "][", i, "] = ", path[p][i], " is not finite"));
      }
    }
  }
  CELL_RETURN_IF_ERROR(ValidateLimits(limits, dof));
  if (!std::isfinite(options.sample_dt) || options.sample_dt < 1e-3 || options.sample_dt > 1.0) {
    return absl::InvalidArgumentError(
        absl::StrCat("sample_dt = ", options.sample_dt, " s must be in [0.001, 1]"));
  }
  const Eigen::VectorXd& v0 = options.start_velocity;
  if (v0.size() != 0) {
    if (v0.size() != dof) {
      return absl::InvalidArgumentError(
          absl::StrCat("start_velocity has ", v0.size(), " values, expected ", dof, " or none"));
    }
    for (int i = 0; i < dof; ++i) {
      if (!std::isfinite(v0[i])) {
        return absl::InvalidArgumentError(
            absl::StrCat("start_velocity[", i, "] = ", v0[i], " is not finite"));
      }
      if (std::abs(v0[i]) > limits.velocity[i] * (1 + 1e-9)) {
        return absl::InvalidArgumentError(absl::StrCat("start_velocity[", i, "] = ", v0[i],
                                                       " exceeds the velocity limit ",
                                                       limits.velocity[i]));
      }
    }
  }
  if (!options.corner_scale.empty()) {
    if (options.corner_scale.size() != path.size()) {
      return absl::InvalidArgumentError(
          absl::StrCat("corner_scale has ", options.corner_scale.size(), " values, expected ",
                       path.size(), " (one per path point) or none"));
    }
    for (size_t p = 0; p < path.size(); ++p) {
      const double c = options.corner_scale[p];
      if (!(c >= 0.0 && c <= 1.0)) {
        return absl::InvalidArgumentError(
            absl::StrCat("corner_scale[", p, "] = ", c, " must be in [0, 1]"));
      }
    }
  }
  if (!(options.dense_tolerance > 0.0) || !std::isfinite(options.dense_tolerance)) {
    return absl::InvalidArgumentError(
        absl::StrCat("dense_tolerance = ", options.dense_tolerance, " rad must be finite and > 0"));
  }
  return absl::OkStatus();
}

}  // namespace

absl::StatusOr<TimedTrajectory> TimeParameterize(const std::vector<Eigen::VectorXd>& path,
                                                 const KinematicLimits& limits,
                                                 const TimingOptions& options) {
  CELL_RETURN_IF_ERROR(ValidateInputs(path, limits, options));
  const KinematicLimits plan = internal::ScaledLimits(limits, 1 - internal::kLimitMargin);
  if (options.kind == PathKind::kDense) {
    CELL_ASSIGN_OR_RETURN(TimedTrajectory out, internal::TimeDense(path, plan, limits, options));
    CELL_RETURN_IF_ERROR(CheckInterpolatedLimits(out, limits));
    return out;
  }
  // The overlap checks are exact, so the first attempt passes; the others are a safety net
  // (never return a trajectory over the limits): no blending, then lower limits.
  std::string failure;
  const struct {
    bool blend;
    double factor;
  } attempts[] = {{options.blend, 1.0}, {false, 1.0}, {false, 0.99}, {false, 0.9}};
  for (const auto& attempt : attempts) {
    CELL_ASSIGN_OR_RETURN(
        TimedTrajectory out,
        internal::TimeWaypoints(path, internal::ScaledLimits(plan, attempt.factor), options,
                                attempt.blend));
    const absl::Status check = CheckInterpolatedLimits(out, limits);
    if (check.ok()) return out;
    if (failure.empty()) failure = std::string(check.message());
  }
  return absl::InternalError(
      absl::StrCat("time parameterization violates a limit after sampling: ", failure));
}

}  // namespace cell::motion
