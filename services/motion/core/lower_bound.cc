#include "services/motion/core/lower_bound.h"

#include <algorithm>
#include <cmath>

#include "absl/strings/str_cat.h"
#include "services/common/core/status_macros.h"

namespace cell::motion {

absl::Status ValidateLimits(const KinematicLimits& limits, int dof) {
  const std::pair<const char*, const Eigen::VectorXd*> fields[] = {
      {"velocity", &limits.velocity},
      {"acceleration", &limits.acceleration},
      {"jerk", &limits.jerk}};
  for (const auto& [name, v] : fields) {
    if (v->size() != dof) {
      return absl::InvalidArgumentError(absl::StrCat(
          "limits.", name, " has ", v->size(), " entries, expected ", dof, " (one per joint)"));
    }
    for (int i = 0; i < dof; ++i) {
      if (!std::isfinite((*v)[i]) || !((*v)[i] > 0.0)) {
        return absl::InvalidArgumentError(
            absl::StrCat("limits.", name, "[", i, "] = ", (*v)[i], " must be finite and > 0"));
      }
    }
  }
  return absl::OkStatus();
}

double RestToRestMinimumTime(double distance, double v_max, double a_max, double j_max) {
  const double d = std::abs(distance);
  if (d == 0.0) return 0.0;
  const double a2j = a_max * a_max / j_max;
  auto tau = [&](double v) {
    return v <= a2j ? 2 * std::sqrt(v / j_max) : v / a_max + a_max / j_max;
  };
  if (d >= v_max * tau(v_max)) return d / v_max + tau(v_max);
  if (d >= 2 * a_max * a_max * a_max / (j_max * j_max)) {
    const double vp = (-a2j + std::sqrt(a2j * a2j + 4 * a_max * d)) / 2;
    return 2 * (vp / a_max + a_max / j_max);
  }
  return 4 * std::cbrt(d / (2 * j_max));
}

double RestToRestLowerBound(const Eigen::VectorXd& qa, const Eigen::VectorXd& qb,
                            const KinematicLimits& limits) {
  CELL_DEMAND(qa.size() == qb.size());
  CELL_DEMAND(ValidateLimits(limits, static_cast<int>(qa.size())).ok());
  double t = 0.0;
  for (int i = 0; i < qa.size(); ++i) {
    t = std::max(t, RestToRestMinimumTime(qb[i] - qa[i], limits.velocity[i], limits.acceleration[i],
                                          limits.jerk[i]));
  }
  return t;
}

}  // namespace cell::motion
