#pragma once
// Per-joint kinematic limits and the rest-to-rest time-optimal lower bound of docs/targets.md
// ("Motion planning"): every joint moved independently by its own time-optimal jerk-limited
// profile; a synchronized motion can never be faster than the slowest of them.
//
// Units: rad, rad/s, rad/s², rad/s³ (m, m/s, ... for prismatic joints); seconds.
// Thread safety: free functions on values.

#include "Eigen/Core"
#include "absl/status/status.h"

namespace cell::motion {

/// Symmetric per-joint limits |qd_i| <= velocity[i], |qdd_i| <= acceleration[i],
/// |qddd_i| <= jerk[i]; every entry finite and > 0.
struct KinematicLimits {
  Eigen::VectorXd velocity;
  Eigen::VectorXd acceleration;
  Eigen::VectorXd jerk;
};

/// OK when the three vectors have `dof` entries, each finite and > 0; INVALID_ARGUMENT naming
/// the entry otherwise, e.g. "limits.jerk[2] = 0 must be finite and > 0".
absl::Status ValidateLimits(const KinematicLimits& limits, int dof);

/// Time-optimal rest-to-rest duration (s) for a distance D >= 0 under limits V, A, J > 0.
/// With tau(v) = 2 sqrt(v/J) if v <= A²/J, else v/A + A/J:
///   D >= V tau(V):   T = D/V + tau(V)
///   D >= 2 A³/J²:    T = 2 (v_p/A + A/J),  v_p = (-A²/J + sqrt(A⁴/J² + 4 A D)) / 2
///   otherwise:       T = 4 (D / (2J))^(1/3)
double RestToRestMinimumTime(double distance, double v_max, double a_max, double j_max);

/// max_i RestToRestMinimumTime(|qb_i - qa_i|, V_i, A_i, J_i): the lower bound of the duration
/// of any motion from rest at qa to rest at qb. Preconditions (checked, abort): qa, qb and the
/// limits have the same size; the limits pass ValidateLimits.
double RestToRestLowerBound(const Eigen::VectorXd& qa, const Eigen::VectorXd& qb,
                            const KinematicLimits& limits);

}  // namespace cell::motion
