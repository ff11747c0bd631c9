#include "services/motion/core/ik.h"

#include <algorithm>
#include <cmath>
#include <random>
#include <utility>

#include "Eigen/Cholesky"
#include "services/common/core/status_macros.h"

namespace cell::motion {
namespace {

// Weight of the rotation rows against the position rows in E = ½ eᵀ W e: one radian counts like
// 0.3 m, about the reach of a forearm, so neither part dominates the early steps.
constexpr double kRotationWeight = 0.09;
// Constant part w_N of the damping (Sugihara); keeps H positive definite at singularities.
constexpr double kBaseDamping = 1e-6;
// An attempt is abandoned after this many consecutive rejected steps (stuck at a joint limit or
// in a local minimum): a restart is cheaper than crawling.
constexpr int kMaxRejections = 6;
// Also abandoned when E does not fall below kStagnationRatio times its value of
// kStagnationWindow iterations before (crawling along a limit or in a shallow valley); near a
// solution LM converges quadratically, so this never stops a converging attempt.
constexpr int kStagnationWindow = 10;
constexpr double kStagnationRatio = 0.8;

// State and preallocated scratch of one SolveIk call.
class LmSolver {
 public:
  LmSolver(const Kinematics& kin, const std::vector<int>& group, int tip,
           const Eigen::Isometry3d& X_target, const IkOptions& options)
      : kin_(kin),
        group_(group),
        tip_(tip),
        X_target_(X_target),
        options_(options),
        llt_(static_cast<Eigen::Index>(group.size())) {
    const int k = static_cast<int>(group.size());
    J_.resize(6, k);
    H_.resize(k, k);
    g_.resize(k);
    dq_.resize(k);
  }

  // Runs LM from *q (group joints already within limits). Returns true when converged; *q is
  // the last accepted configuration either way.
  bool Solve(Eigen::VectorXd* q, Eigen::VectorXd* q_scratch) {
    Eigen::Isometry3d X;
    kin_.Jacobian(*q, tip_, group_, &J_, &X);
    Eigen::Matrix<double, 6, 1> e = PoseError(X, X_target_);
    double E = Energy(e);
    double extra = 0.0;  // LM damping added after rejected steps
    int rejections = 0;
    bool jacobian_current = true;
    double E_checkpoint = E;
    for (int it = 0; it < options_.max_iterations; ++it) {
      if (Converged(e)) return true;
      if (it > 0 && it % kStagnationWindow == 0) {
        if (E > kStagnationRatio * E_checkpoint) return false;
        E_checkpoint = E;
      }
      if (!jacobian_current) kin_.Jacobian(*q, tip_, group_, &J_, nullptr);
      jacobian_current = true;
      Eigen::Matrix<double, 6, 1> We = e;
      We.tail<3>() *= kRotationWeight;
      g_.noalias() = J_.transpose() * We;
      H_.noalias() = J_.topRows<3>().transpose() * J_.topRows<3>();
      H_.noalias() += kRotationWeight * (J_.bottomRows<3>().transpose() * J_.bottomRows<3>());
      H_.diagonal().array() += E + kBaseDamping + extra;
      llt_.compute(H_);
      dq_ = llt_.solve(g_);
      // Joints at a limit that the step pushes further out are frozen and the step re-solved
      // over the others (an active-set projection), so clamping does not eat the step.
      bool frozen = false;
      for (size_t c = 0; c < group_.size(); ++c) {
        const int i = group_[c];
        if (((*q)[i] <= kin_.lower()[i] && dq_[c] < 0) ||
            ((*q)[i] >= kin_.upper()[i] && dq_[c] > 0)) {
          H_.row(c).setZero();
          H_.col(c).setZero();
          H_(c, c) = 1.0;
          g_[c] = 0.0;
          frozen = true;
        }
      }
      if (frozen) {
        llt_.compute(H_);
        dq_ = llt_.solve(g_);
      }
      *q_scratch = *q;
      for (size_t c = 0; c < group_.size(); ++c) {
        const int i = group_[c];
        (*q_scratch)[i] = std::clamp((*q)[i] + dq_[c], kin_.lower()[i], kin_.upper()[i]);
      }
      const Eigen::Matrix<double, 6, 1> e_new =
          PoseError(kin_.LinkPose(*q_scratch, tip_), X_target_);
      const double E_new = Energy(e_new);
      if (E_new < E) {
        std::swap(*q, *q_scratch);
        e = e_new;
        E = E_new;
        extra *= 0.1;
        rejections = 0;
        jacobian_current = false;  // q moved
      } else {
        extra = extra == 0.0 ? std::max(1e-4, E) : 10.0 * extra;
        if (++rejections >= kMaxRejections) break;
      }
    }
    return Converged(e);
  }

  // Errors and manipulability at q (final evaluation of a solution).
  IkSolution Evaluate(const Eigen::VectorXd& q, const Eigen::VectorXd& seed) {
    IkSolution s;
    s.q = q;
    Eigen::Isometry3d X;
    kin_.Jacobian(q, tip_, group_, &J_, &X);
    const Eigen::Matrix<double, 6, 1> e = PoseError(X, X_target_);
    s.position_error = e.head<3>().norm();
    s.rotation_error = e.tail<3>().norm();
    s.manipulability = Manipulability(J_);
    s.distance_from_seed = GroupDistance(q, seed);
    return s;
  }

  double GroupDistance(const Eigen::VectorXd& a, const Eigen::VectorXd& b) const {
    double d2 = 0.0;
    for (int i : group_) d2 += (a[i] - b[i]) * (a[i] - b[i]);
    return std::sqrt(d2);
  }

 private:
  bool Converged(const Eigen::Matrix<double, 6, 1>& e) const {
    return e.head<3>().norm() <= options_.position_tolerance &&
           e.tail<3>().norm() <= options_.rotation_tolerance;
  }
  static double Energy(const Eigen::Matrix<double, 6, 1>& e) {
    return 0.5 * (e.head<3>().squaredNorm() + kRotationWeight * e.tail<3>().squaredNorm());
  }

  const Kinematics& kin_;
  const std::vector<int>& group_;
  const int tip_;
  const Eigen::Isometry3d& X_target_;
  const IkOptions& options_;
  Eigen::MatrixXd J_, H_;
  Eigen::VectorXd g_, dq_;
  Eigen::LLT<Eigen::MatrixXd> llt_;
};

}  // namespace

double Manipulability(const Eigen::MatrixXd& J) {
  if (J.cols() < J.rows() || J.rows() == 0) return 0.0;
  const Eigen::LLT<Eigen::MatrixXd> llt(J * J.transpose());
  if (llt.info() != Eigen::Success) return 0.0;
  // det(J Jᵀ) = prod(diag(L))²; the square root is prod(diag(L)).
  const double m = llt.matrixLLT().diagonal().prod();
  return std::isfinite(m) && m > 0.0 ? m : 0.0;
}

Eigen::Matrix<double, 6, 1> PoseError(const Eigen::Isometry3d& X,
                                      const Eigen::Isometry3d& X_target) {
  Eigen::Matrix<double, 6, 1> e;
  e.head<3>() = X_target.translation() - X.translation();
  const Eigen::Matrix3d R = X_target.linear() * X.linear().transpose();
  Eigen::Quaterniond quat(R);
  if (quat.w() < 0) quat.coeffs() = -quat.coeffs();
  const double s = quat.vec().norm();
  if (s < 1e-12) {
    e.tail<3>() = 2.0 * quat.vec();
  } else {
    e.tail<3>() = (2.0 * std::atan2(s, quat.w()) / s) * quat.vec();
  }
  return e;
}

std::vector<IkSolution> SolveIk(const Kinematics& kinematics, const std::vector<int>& group,
                                int tip_link, const Eigen::Isometry3d& X_base_tip,
                                const Eigen::VectorXd& seed, const IkOptions& options) {
  CELL_DEMAND(seed.size() == kinematics.num_positions());
  CELL_DEMAND(tip_link >= 0 && tip_link < kinematics.num_links());
  CELL_DEMAND(!group.empty());
  for (int i : group) CELL_DEMAND(i >= 0 && i < kinematics.num_positions());
  const Eigen::VectorXd& lo = kinematics.lower();
  const Eigen::VectorXd& hi = kinematics.upper();

  LmSolver solver(kinematics, group, tip_link, X_base_tip, options);
  std::mt19937_64 rng(options.seed);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  std::vector<IkSolution> solutions;
  Eigen::VectorXd q = seed, scratch = seed;
  for (int attempt = 0; attempt <= std::max(0, options.restarts); ++attempt) {
    if (attempt > 0 && options.stop && options.stop()) break;
    q = seed;
    for (int i : group) {
      if (attempt == 0) {
        q[i] = std::clamp(seed[i], lo[i], hi[i]);
        continue;
      }
      // Continuous joints (infinite limits) sample one turn around the seed.
      const double a = std::isfinite(lo[i]) ? lo[i] : seed[i] - M_PI;
      const double b = std::isfinite(hi[i]) ? hi[i] : seed[i] + M_PI;
      q[i] = a + (b - a) * unit(rng);
    }
    if (!solver.Solve(&q, &scratch)) continue;
    bool duplicate = false;
    for (const IkSolution& s : solutions) {
      if (solver.GroupDistance(s.q, q) < options.distinct_distance) duplicate = true;
    }
    if (duplicate) continue;
    if (options.accept && !options.accept(q)) continue;
    solutions.push_back(solver.Evaluate(q, seed));
    if (static_cast<int>(solutions.size()) >= options.max_solutions) break;
  }
  std::stable_sort(solutions.begin(), solutions.end(),
                   [](const IkSolution& a, const IkSolution& b) {
                     return a.distance_from_seed < b.distance_from_seed;
                   });
  return solutions;
}

}  // namespace cell::motion
