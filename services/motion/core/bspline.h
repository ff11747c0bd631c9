#pragma once
// Internal: clamped quintic B-spline curves in joint space on uniform knots over [0, length],
// and their least-squares fit to points at given parameters with the end points held exactly
// (Piegl & Tiller, "The NURBS Book", 1997: A2.1 span, A2.3 basis derivatives, §9.4.1 fit).
// Evaluation uses each knot interval's polynomial in the power basis (Horner).
// Thread safety: immutable after construction.

#include <vector>

#include "Eigen/Core"

namespace cell::motion::internal {

class QuinticBSpline {
 public:
  static constexpr int kDegree = 5;

  /// Least-squares fit of `points` at parameters `u` (increasing, u.front() = 0,
  /// u.back() = length > 0) with `intervals` >= 1 uniform knot intervals; the curve starts at
  /// points.front() and ends at points.back() exactly. A tiny third-difference penalty on the
  /// control points keeps intervals without data well posed.
  static QuinticBSpline Fit(const std::vector<double>& u,
                            const std::vector<Eigen::VectorXd>& points, int intervals);

  double length() const { return length_; }
  int intervals() const { return intervals_; }
  /// Position and derivatives d^k C / du^k for k = 1..3 at u (clamped to [0, length]).
  void Evaluate(double u, Eigen::VectorXd* c, Eigen::VectorXd* d1 = nullptr,
                Eigen::VectorXd* d2 = nullptr, Eigen::VectorXd* d3 = nullptr) const;

 private:
  void ToPowerBasis();

  double length_ = 0.0;
  int intervals_ = 1;
  std::vector<double> knots_;
  Eigen::MatrixXd control_;  ///< dof x (intervals + 5)
  /// Per knot interval r, columns 6 r .. 6 r + 5: C(u) = sum_k c_k (u - u_r)^k (fast evaluation).
  Eigen::MatrixXd power_;
};

}  // namespace cell::motion::internal
