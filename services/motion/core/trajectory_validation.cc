#include "services/motion/core/trajectory_validation.h"

#include <algorithm>
#include <cmath>
#include <utility>

namespace cell::motion::internal {

PiecewiseTrajectory::PiecewiseTrajectory(const TimedTrajectory& trajectory)
    : PiecewiseTrajectory(trajectory.t, trajectory.q, trajectory.qd, trajectory.qdd) {}

PiecewiseTrajectory::PiecewiseTrajectory(std::vector<double> t, std::vector<Eigen::VectorXd> q,
                                         std::vector<Eigen::VectorXd> qd,
                                         std::vector<Eigen::VectorXd> qdd)
    : t_(std::move(t)) {
  if (q.empty()) return;
  const int n = static_cast<int>(q.front().size());
  end_ = q.back();
  const size_t m = q.size();
  auto slope = [&](size_t i) -> Eigen::VectorXd {
    if (i < qd.size() && qd[i].size() == n) return qd[i];
    if (i == 0 || i + 1 == m) return Eigen::VectorXd::Zero(n);
    return (q[i + 1] - q[i - 1]) / (t_[i + 1] - t_[i - 1]);
  };
  auto accel = [&](size_t i) -> Eigen::VectorXd {
    if (i < qdd.size() && qdd[i].size() == n) return qdd[i];
    return Eigen::VectorXd::Zero(n);
  };
  for (size_t p = 0; p + 1 < m; ++p) {
    const double h = t_[p + 1] - t_[p];
    const Eigen::VectorXd v0 = slope(p), v1 = slope(p + 1), a0 = accel(p), a1 = accel(p + 1);
    Eigen::MatrixXd c(n, 6);
    const double h2 = h * h, h3 = h2 * h, h4 = h3 * h, h5 = h4 * h;
    for (int j = 0; j < n; ++j) {
      const double d = q[p + 1][j] - q[p][j] - v0[j] * h - a0[j] * h2 / 2;
      const double dv = v1[j] - v0[j] - a0[j] * h;
      const double da = a1[j] - a0[j];
      c(j, 0) = q[p][j];
      c(j, 1) = v0[j];
      c(j, 2) = a0[j] / 2;
      c(j, 3) = (20 * d - 8 * dv * h + da * h2) / (2 * h3);
      c(j, 4) = (-30 * d + 14 * dv * h - 2 * da * h2) / (2 * h4);
      c(j, 5) = (12 * d - 6 * dv * h + da * h2) / (2 * h5);
    }
    coefficients_.push_back(std::move(c));
  }
}

int PiecewiseTrajectory::Find(double t) const {
  if (coefficients_.empty()) return -1;
  auto it = std::upper_bound(t_.begin(), t_.end(), t);
  int i = static_cast<int>(it - t_.begin()) - 1;
  return std::clamp(i, 0, static_cast<int>(coefficients_.size()) - 1);
}

void PiecewiseTrajectory::Evaluate(double t, Eigen::VectorXd* q, Eigen::VectorXd* qd,
                                   Eigen::VectorXd* qdd, Eigen::VectorXd* qddd) const {
  const int i = Find(t);
  if (i < 0) {
    *q = end_;
    const Eigen::VectorXd zero = Eigen::VectorXd::Zero(end_.size());
    if (qd) *qd = zero;
    if (qdd) *qdd = zero;
    if (qddd) *qddd = zero;
    return;
  }
  const double tau = std::clamp(t, t_[i], t_[i + 1]) - t_[i];
  const Eigen::MatrixXd& c = coefficients_[i];
  const double t2 = tau * tau, t3 = t2 * tau, t4 = t3 * tau, t5 = t4 * tau;
  *q = c.col(0) + c.col(1) * tau + c.col(2) * t2 + c.col(3) * t3 + c.col(4) * t4 + c.col(5) * t5;
  if (qd) {
    *qd = c.col(1) + 2 * c.col(2) * tau + 3 * c.col(3) * t2 + 4 * c.col(4) * t3 + 5 * c.col(5) * t4;
  }
  if (qdd) *qdd = 2 * c.col(2) + 6 * c.col(3) * tau + 12 * c.col(4) * t2 + 20 * c.col(5) * t3;
  if (qddd) *qddd = 6 * c.col(3) + 24 * c.col(4) * tau + 60 * c.col(5) * t2;
}

Eigen::VectorXd PiecewiseTrajectory::MaxSpeed(int i) const {
  const Eigen::MatrixXd& c = coefficients_[i];
  const double h = t_[i + 1] - t_[i];
  Eigen::VectorXd best = Eigen::VectorXd::Zero(c.rows());
  Eigen::VectorXd jerk_max = Eigen::VectorXd::Zero(c.rows());
  constexpr int kSamples = 8;
  for (int s = 0; s <= kSamples; ++s) {
    const double tau = h * s / kSamples, t2 = tau * tau, t3 = t2 * tau, t4 = t3 * tau;
    const Eigen::VectorXd v =
        c.col(1) + 2 * c.col(2) * tau + 3 * c.col(3) * t2 + 4 * c.col(4) * t3 + 5 * c.col(5) * t4;
    const Eigen::VectorXd a =
        2 * c.col(2) + 6 * c.col(3) * tau + 12 * c.col(4) * t2 + 20 * c.col(5) * t3;
    best = best.cwiseMax(v.cwiseAbs());
    jerk_max = jerk_max.cwiseMax(a.cwiseAbs());
  }
  // Between samples |v| can exceed the sampled maximum by at most max|a| * (h / kSamples) / 2
  // plus a second-order term; double the first-order margin to cover it.
  return best + jerk_max * (h / kSamples);
}

TrajectoryCheck CheckTrajectoryCollisions(StateChecker& checker, const PiecewiseTrajectory& traj,
                                          double step) {
  TrajectoryCheck out;
  const long before = checker.checks();
  Eigen::VectorXd q, full_dq;
  auto check_at = [&](double t) {
    traj.Evaluate(t, &q);
    Contact c;
    if (!checker.IsFree(q, &c)) {
      out.free = false;
      out.time_s = t;
      out.contact = c;
      return false;
    }
    return true;
  };
  if (!check_at(0.0)) return out;
  for (int i = 0; i < traj.intervals(); ++i) {
    const double t0 = traj.interval_start(i), t1 = traj.interval_end(i);
    const Eigen::VectorXd travel = traj.MaxSpeed(i) * (t1 - t0);
    // Displacement bound of the interval's travel, via a straight edge of that size.
    const Eigen::VectorXd zero = Eigen::VectorXd::Zero(travel.size());
    const int n = checker.Intervals(zero, travel, step);
    for (int k = 1; k <= n; ++k) {
      if (!check_at(t0 + (t1 - t0) * k / n)) {
        out.states = checker.checks() - before;
        return out;
      }
    }
  }
  out.states = checker.checks() - before;
  return out;
}

}  // namespace cell::motion::internal
