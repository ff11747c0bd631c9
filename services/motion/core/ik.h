#pragma once
// Numerical inverse kinematics of a planning group on the Kinematics tree, and Yoshikawa's
// manipulability measure.
//
// Solver: Levenberg-Marquardt on the 6D pose error with the error-dependent damping of
// Sugihara, "Solvability-unconcerned inverse kinematics by the Levenberg-Marquardt method"
// (IEEE T-RO 2011): (Jᵀ W J + (E + w_N) I) Δq = Jᵀ W e with E = ½ eᵀ W e, plus classic LM step
// rejection (a step that does not lower E is retried with more damping). Joint limits are
// enforced by projection: joints at a limit that the step pushes outwards are frozen and the
// step re-solved over the others, then every step is clamped into [lower, upper]. An attempt
// that stops making progress (repeated rejections, or E not falling by 20 % in 10 iterations)
// is abandoned early. The first attempt starts at the seed, further attempts at uniformly random
// group configurations from a std::mt19937_64 seeded with IkOptions::seed, so results are
// deterministic. Used for ComputeIk, goal poses and every ~2 mm of a Cartesian line (from the
// previous point as seed: a few iterations, ~2-3 µs for 7-8 joints; from a random seed
// ~15-25 µs median). For Cartesian continuity pass restarts = 0: a restart may jump to another
// branch of the solution set.
//
// Thread safety: free functions; concurrent calls are safe (the Kinematics is only read). The
// `accept` and `stop` callbacks run on the calling thread.

#include <cstdint>
#include <functional>
#include <vector>

#include "Eigen/Core"
#include "Eigen/Geometry"
#include "services/motion/core/kinematics.h"

namespace cell::motion {

/// Yoshikawa's manipulability sqrt(det(J Jᵀ)) of a rows x n Jacobian (rows <= n, e.g. the 6 x n
/// geometric Jacobian of Kinematics::Jacobian). 0 when J has fewer columns than rows or is rank
/// deficient (a singular configuration). Units follow J (m and rad mixed for a 6 x n Jacobian).
double Manipulability(const Eigen::MatrixXd& J);

struct IkOptions {
  double position_tolerance = 1e-4;  ///< m, |p_target - p_tip|
  double rotation_tolerance = 1e-3;  ///< rad, angle of R_target R_tipᵀ
  int restarts = 16;                 ///< random restarts after the attempt from the seed
  int max_solutions = 1;             ///< stop once this many distinct solutions are found (>= 1)
  uint64_t seed = 1;                 ///< of the restart sampler
  int max_iterations = 100;          ///< LM iterations per attempt (rejected steps count)
  /// Two solutions whose group joints differ by less than this (Euclidean norm, rad or m) are
  /// the same solution; only the first one found is kept.
  double distinct_distance = 1e-2;
  /// Optional filter on a converged solution (full q), e.g. collision-free; false discards it.
  std::function<bool(const Eigen::VectorXd&)> accept;
  /// Optional: checked before every restart; true ends the search with what was found so far
  /// (deadlines and cancellation).
  std::function<bool()> stop;
};

struct IkSolution {
  Eigen::VectorXd q;                ///< full q (non-group joints as in the seed), within limits
  double manipulability = 0.0;      ///< of the 6 x group Jacobian of the tip at q
  double distance_from_seed = 0.0;  ///< Euclidean norm over the group joints
  double position_error = 0.0;      ///< m
  double rotation_error = 0.0;      ///< rad
};

/// Solves X_base_tip(q) = X_base_tip over the joints of `group` (q indices; the others stay at
/// `seed`) for the origin frame of `tip_link` (index in robot().links()), target in the root
/// frame. Group joints of the seed outside their limits are clamped first. Returns up to
/// options.max_solutions distinct solutions within the joint limits and the tolerances that
/// `accept` did not reject, sorted by distance_from_seed (closest first); empty when none was
/// found (unreachable target, all attempts stuck at limits, or `stop`).
/// Preconditions (CELL_DEMAND): seed.size() == kinematics.num_positions(), group indices and
/// tip_link in range, group not empty.
std::vector<IkSolution> SolveIk(const Kinematics& kinematics, const std::vector<int>& group,
                                int tip_link, const Eigen::Isometry3d& X_base_tip,
                                const Eigen::VectorXd& seed, const IkOptions& options);

/// Pose error [p_target - p; log(R_target Rᵀ)] (rotation vector, root frame) of X towards
/// X_target: the residual SolveIk drives to zero.
Eigen::Matrix<double, 6, 1> PoseError(const Eigen::Isometry3d& X,
                                      const Eigen::Isometry3d& X_target);

}  // namespace cell::motion
