#include "services/motion/core/bspline.h"

#include <algorithm>
#include <cmath>

#include "Eigen/Sparse"
#include "Eigen/SparseCholesky"

namespace cell::motion::internal {
namespace {

constexpr int p = QuinticBSpline::kDegree;
constexpr double kPenalty = 1e-6;  // third-difference weight, relative to a unit data weight

// Knot span index (A2.1) on uniform clamped knots: knots[p + r] = length r / intervals.
int Span(double u, double length, int intervals) {
  const int r = static_cast<int>(std::floor(u / length * intervals));
  return p + std::clamp(r, 0, intervals - 1);
}

// Non-zero basis functions and their derivatives up to `n` at u (A2.3): ders[k][j] is the
// k-th derivative of N_{span - p + j}.
void BasisDerivatives(int span, double u, int n, const std::vector<double>& U,
                      double ders[p + 1][p + 1]) {
  double ndu[p + 1][p + 1], left[p + 1], right[p + 1], a[2][p + 1];
  ndu[0][0] = 1.0;
  for (int j = 1; j <= p; ++j) {
    left[j] = u - U[span + 1 - j];
    right[j] = U[span + j] - u;
    double saved = 0.0;
    for (int r = 0; r < j; ++r) {
      ndu[j][r] = right[r + 1] + left[j - r];
      const double temp = ndu[r][j - 1] / ndu[j][r];
      ndu[r][j] = saved + right[r + 1] * temp;
      saved = left[j - r] * temp;
    }
    ndu[j][j] = saved;
  }
  for (int j = 0; j <= p; ++j) ders[0][j] = ndu[j][p];
  for (int r = 0; r <= p; ++r) {
    int s1 = 0, s2 = 1;
    a[0][0] = 1.0;
    for (int k = 1; k <= n; ++k) {
      double d = 0.0;
      const int rk = r - k, pk = p - k;
      if (r >= k) {
        a[s2][0] = a[s1][0] / ndu[pk + 1][rk];
        d = a[s2][0] * ndu[rk][pk];
      }
      const int j1 = rk >= -1 ? 1 : -rk;
      const int j2 = r - 1 <= pk ? k - 1 : p - r;
      for (int j = j1; j <= j2; ++j) {
        a[s2][j] = (a[s1][j] - a[s1][j - 1]) / ndu[pk + 1][rk + j];
        d += a[s2][j] * ndu[rk + j][pk];
      }
      if (r <= pk) {
        a[s2][k] = -a[s1][k - 1] / ndu[pk + 1][r];
        d += a[s2][k] * ndu[r][pk];
      }
      ders[k][r] = d;
      std::swap(s1, s2);
    }
  }
  double factor = p;
  for (int k = 1; k <= n; ++k) {
    for (int j = 0; j <= p; ++j) ders[k][j] *= factor;
    factor *= (p - k);
  }
}

std::vector<double> UniformKnots(double length, int intervals) {
  std::vector<double> U(intervals + 2 * p + 1, length);
  for (int k = 0; k <= p; ++k) U[k] = 0.0;
  for (int r = 1; r < intervals; ++r) U[p + r] = length * r / intervals;
  return U;
}

}  // namespace

QuinticBSpline QuinticBSpline::Fit(const std::vector<double>& u,
                                   const std::vector<Eigen::VectorXd>& points, int intervals) {
  QuinticBSpline c;
  c.length_ = u.back();
  c.intervals_ = intervals;
  c.knots_ = UniformKnots(c.length_, intervals);
  const int nc = intervals + p;  // control points
  const int dof = static_cast<int>(points.front().size());
  const int nf = nc - 2;  // free control points 1 .. nc - 2
  c.control_.resize(dof, nc);
  c.control_.col(0) = points.front();
  c.control_.col(nc - 1) = points.back();

  std::vector<Eigen::Triplet<double>> triplets;
  Eigen::MatrixXd rhs = Eigen::MatrixXd::Zero(nf, dof);
  auto add = [&](int row, int col, double value) {
    // Normal equations over the free points; fixed columns move to the right-hand side.
    if (row < 1 || row > nc - 2) return;
    if (col == 0 || col == nc - 1) {
      rhs.row(row - 1) -= value * c.control_.col(col).transpose();
    } else {
      triplets.emplace_back(row - 1, col - 1, value);
    }
  };
  double ders[p + 1][p + 1];
  for (size_t i = 0; i < u.size(); ++i) {
    const int span = Span(u[i], c.length_, intervals);
    BasisDerivatives(span, u[i], 0, c.knots_, ders);
    for (int a = 0; a <= p; ++a) {
      const int row = span - p + a;
      if (row >= 1 && row <= nc - 2) rhs.row(row - 1) += ders[0][a] * points[i].transpose();
      for (int b = 0; b <= p; ++b) add(row, span - p + b, ders[0][a] * ders[0][b]);
    }
  }
  const double w[4] = {1.0, -3.0, 3.0, -1.0};
  for (int r = 0; r + 3 < nc; ++r) {
    for (int a = 0; a < 4; ++a) {
      for (int b = 0; b < 4; ++b) add(r + a, r + b, kPenalty * w[a] * w[b]);
    }
  }
  if (nf > 0) {
    Eigen::SparseMatrix<double> normal(nf, nf);
    normal.setFromTriplets(triplets.begin(), triplets.end());
    Eigen::SimplicialLDLT<Eigen::SparseMatrix<double>> solver(normal);
    const Eigen::MatrixXd x = solver.solve(rhs);
    c.control_.middleCols(1, nf) = x.transpose();
  }
  c.ToPowerBasis();
  return c;
}

void QuinticBSpline::ToPowerBasis() {
  // Taylor coefficients at the start of every knot interval: C^(k)(u_r) / k!.
  power_.resize(control_.rows(), 6 * intervals_);
  double ders[p + 1][p + 1];
  for (int r = 0; r < intervals_; ++r) {
    const int span = p + r;
    BasisDerivatives(span, knots_[span], p, knots_, ders);
    double factorial = 1.0;
    for (int k = 0; k <= p; ++k) {
      if (k > 0) factorial *= k;
      Eigen::VectorXd coefficient = Eigen::VectorXd::Zero(control_.rows());
      for (int j = 0; j <= p; ++j) coefficient += ders[k][j] * control_.col(span - p + j);
      power_.col(6 * r + k) = coefficient / factorial;
    }
  }
}

void QuinticBSpline::Evaluate(double u, Eigen::VectorXd* c, Eigen::VectorXd* d1,
                              Eigen::VectorXd* d2, Eigen::VectorXd* d3) const {
  u = std::clamp(u, 0.0, length_);
  const int r = Span(u, length_, intervals_) - p;
  const double x = u - knots_[p + r];
  const auto k = [&](int i) { return power_.col(6 * r + i); };
  // Horner on C = sum c_i x^i and its derivatives.
  *c = k(5);
  for (int i = 4; i >= 0; --i) *c = *c * x + k(i);
  if (d1 != nullptr) {
    *d1 = 5 * k(5);
    for (int i = 4; i >= 1; --i) *d1 = *d1 * x + i * k(i);
  }
  if (d2 != nullptr) {
    *d2 = 20 * k(5);
    for (int i = 4; i >= 2; --i) *d2 = *d2 * x + (i * (i - 1)) * k(i);
  }
  if (d3 != nullptr) {
    *d3 = 60 * k(5);
    for (int i = 4; i >= 3; --i) *d3 = *d3 * x + (i * (i - 1) * (i - 2)) * k(i);
  }
  // Clamped ends interpolate the end control points exactly.
  if (u == 0.0) *c = control_.col(0);
  if (u == length_) *c = control_.col(control_.cols() - 1);
}

}  // namespace cell::motion::internal
