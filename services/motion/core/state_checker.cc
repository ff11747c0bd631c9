#include "services/motion/core/state_checker.h"

#include <algorithm>
#include <cmath>
#include <utility>

namespace cell::motion::internal {

StateChecker::StateChecker(const Kinematics& kinematics, LinkPosePredicate is_free,
                           DisplacementBoundFn displacement_bound, Eigen::VectorXd q_template,
                           std::vector<int> group)
    : kinematics_(kinematics),
      is_free_(std::move(is_free)),
      displacement_bound_(std::move(displacement_bound)),
      q_template_(std::move(q_template)),
      group_(std::move(group)) {
  q_scratch_ = q_template_;
  dq_scratch_ = Eigen::VectorXd::Zero(q_template_.size());
  kinematics_.LinkPoses(q_template_, &poses_);
}

Eigen::VectorXd StateChecker::Full(const Eigen::VectorXd& q_group) const {
  Eigen::VectorXd q = q_template_;
  for (size_t i = 0; i < group_.size(); ++i) q[group_[i]] = q_group[static_cast<int>(i)];
  return q;
}

Eigen::VectorXd StateChecker::GroupOf(const Eigen::VectorXd& q_full) const {
  Eigen::VectorXd g(group_.size());
  for (size_t i = 0; i < group_.size(); ++i) g[static_cast<int>(i)] = q_full[group_[i]];
  return g;
}

bool StateChecker::IsFree(const Eigen::VectorXd& q_group, Contact* contact) {
  for (size_t i = 0; i < group_.size(); ++i) q_scratch_[group_[i]] = q_group[static_cast<int>(i)];
  ++checks_;
  kinematics_.LinkPoses(q_scratch_, &poses_);
  return is_free_(poses_, contact);
}

bool StateChecker::IsFreeFull(const Eigen::VectorXd& q_full, Contact* contact) {
  ++checks_;
  kinematics_.LinkPoses(q_full, &poses_);
  return is_free_(poses_, contact);
}

int StateChecker::Intervals(const Eigen::VectorXd& a, const Eigen::VectorXd& b, double step) const {
  Eigen::VectorXd dq = Eigen::VectorXd::Zero(q_template_.size());
  for (size_t i = 0; i < group_.size(); ++i) {
    dq[group_[i]] = b[static_cast<int>(i)] - a[static_cast<int>(i)];
  }
  const double d = displacement_bound_(dq);
  if (!(d > 0.0)) return 1;
  return std::max(1, static_cast<int>(std::ceil(d / step)));
}

bool StateChecker::MotionFree(const Eigen::VectorXd& a, const Eigen::VectorXd& b, double step,
                              bool skip_ends, double* fraction, Contact* contact) {
  const int n = Intervals(a, b, step);
  Eigen::VectorXd q(a.size());
  auto check = [&](int k) {
    const double s = static_cast<double>(k) / n;
    q = a + s * (b - a);
    if (IsFree(q, contact)) return true;
    if (fraction != nullptr) *fraction = s;
    return false;
  };
  if (!skip_ends) {
    if (!check(0) || !check(n)) return false;
  }
  if (n < 2) return true;
  // Bisection order over the interior states 1..n-1 (as OMPL's DiscreteMotionValidator).
  std::vector<std::pair<int, int>> queue;
  queue.reserve(static_cast<size_t>(n));
  queue.emplace_back(1, n - 1);
  for (size_t head = 0; head < queue.size(); ++head) {
    const auto [lo, hi] = queue[head];
    if (lo > hi) continue;
    const int mid = (lo + hi) / 2;
    if (!check(mid)) {
      // Report the earliest collision along the edge when a caller wants the fraction.
      if (fraction != nullptr) {
        for (int k = lo; k < mid; ++k) {
          if (!check(k)) return false;
        }
        check(mid);
      }
      return false;
    }
    queue.emplace_back(lo, mid - 1);
    queue.emplace_back(mid + 1, hi);
  }
  return true;
}

}  // namespace cell::motion::internal
