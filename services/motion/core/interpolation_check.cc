#include "services/motion/core/interpolation_check.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <vector>

#include "absl/strings/str_cat.h"

namespace cell::motion {
namespace {

constexpr double kEps = std::numeric_limits<double>::epsilon();
constexpr int kMaxDegree = 5;
using Poly = std::array<double, kMaxDegree + 1>;  // c[0] + c[1] x + ... + c[degree] x^degree

// At most kMaxDegree real roots, without allocation.
struct RootList {
  std::array<double, kMaxDegree + 2> x;
  int size = 0;
  void push_back(double v) { x[size++] = v; }
  double* begin() { return x.data(); }
  double* end() { return x.data() + size; }
};

double Eval(const Poly& c, int degree, double x) {
  double y = c[degree];
  for (int k = degree - 1; k >= 0; --k) y = y * x + c[k];
  return y;
}

Poly Derivative(const Poly& c, int degree) {
  Poly d{};
  for (int k = 1; k <= degree; ++k) d[k - 1] = k * c[k];
  return d;
}

// Real roots of c in the open interval (lo, hi): closed form up to degree 2; above, the
// interval is split at the roots of the derivative into monotone pieces and every piece whose
// ends differ in sign is bisected. Only extrema are searched, where the value is flat, so a
// location to 1e-9 of the interval is exact to roundoff in the value.
void Roots(const Poly& c, int degree, double lo, double hi, RootList* roots) {
  auto keep = [&](double x) {
    if (x > lo && x < hi) roots->push_back(x);
  };
  if (degree <= 0) return;
  if (degree == 1 || (degree == 2 && c[2] == 0.0)) {
    if (c[1] != 0.0) keep(-c[0] / c[1]);
    return;
  }
  if (degree == 2) {
    const double disc = c[1] * c[1] - 4 * c[2] * c[0];
    if (disc < 0.0) return;
    // Stable form: q = -(b + sign(b) sqrt(disc)) / 2, roots q / a and c / q.
    const double q = -0.5 * (c[1] + std::copysign(std::sqrt(disc), c[1]));
    keep(q / c[2]);
    if (q != 0.0) keep(c[0] / q);
    return;
  }
  RootList inner;
  Roots(Derivative(c, degree), degree - 1, lo, hi, &inner);
  for (int a = 1; a < inner.size; ++a) {  // insertion sort of at most kMaxDegree roots
    for (int b = a; b > 0 && inner.x[b - 1] > inner.x[b]; --b)
      std::swap(inner.x[b - 1], inner.x[b]);
  }
  RootList splits;
  splits.push_back(lo);
  for (double x : inner) splits.push_back(x);
  splits.push_back(hi);
  const double width = 1e-9 * (hi - lo);
  for (int k = 0; k + 1 < splits.size; ++k) {
    double a = splits.x[k], b = splits.x[k + 1];
    const double fa = Eval(c, degree, a), fb = Eval(c, degree, b);
    if (fa == 0.0) {
      keep(a);
      continue;
    }
    if ((fa < 0) == (fb < 0)) continue;
    while (b - a > width) {
      const double m = 0.5 * (a + b);
      if (m <= a || m >= b) break;
      ((Eval(c, degree, m) < 0) == (fa < 0) ? a : b) = m;
    }
    keep(0.5 * (a + b));
  }
}

// max |c(x)| over [0, h].
double MaxAbs(const Poly& c, int degree, double h) {
  double m = std::max(std::abs(c[0]), std::abs(Eval(c, degree, h)));
  RootList critical;
  Roots(Derivative(c, degree), degree - 1, 0.0, h, &critical);
  for (double x : critical) m = std::max(m, std::abs(Eval(c, degree, x)));
  return m;
}

struct IntervalPeaks {
  double v = 0, a = 0, j = 0;
  double floor_v = 0, floor_a = 0, floor_j = 0;  // roundoff of the interpolation formula
};

// The quintic of sim/core/trajectory.cc between two samples of one joint, and its largest
// |velocity|, |acceleration|, |jerk|. With `allowed` (velocity, acceleration, jerk), a peak is
// replaced by a cheap upper bound when that bound is already within `allowed`: on [0, h] a
// function f with |f'| <= m satisfies |f| <= (|f(0)| + |f(h)| + m h) / 2.
IntervalPeaks Interval(double h, double q0, double v0, double a0, double q1, double v1, double a1,
                       double q_scale, const double* allowed) {
  const double h2 = h * h, h3 = h2 * h, h4 = h3 * h, h5 = h4 * h;
  const double d = q1 - q0 - v0 * h - a0 * h2 / 2;
  const double dv = v1 - v0 - a0 * h;
  const double da = a1 - a0;
  Poly q{};
  q[0] = q0;
  q[1] = v0;
  q[2] = a0 / 2;
  q[3] = (20 * d - 8 * dv * h + da * h2) / (2 * h3);
  q[4] = (-30 * d + 14 * dv * h - 2 * da * h2) / (2 * h4);
  q[5] = (12 * d - 6 * dv * h + da * h2) / (2 * h5);
  const Poly v = Derivative(q, 5), a = Derivative(v, 4), j = Derivative(a, 3);
  IntervalPeaks p;
  p.j = MaxAbs(j, 2, h);
  const double a_bound = (std::abs(a[0]) + std::abs(Eval(a, 3, h)) + p.j * h) / 2;
  p.a = allowed != nullptr && a_bound <= allowed[1] ? a_bound : MaxAbs(a, 3, h);
  const double v_bound = (std::abs(v[0]) + std::abs(Eval(v, 4, h)) + p.a * h) / 2;
  p.v = allowed != nullptr && v_bound <= allowed[0] ? v_bound : MaxAbs(v, 4, h);
  // An error e in d moves velocity, acceleration and jerk by at most ~30 e / h, ~200 e / h^2
  // and ~800 e / h^3 (the coefficients above); be generous. e is a few ulps of the positions
  // the samples were computed from (q_scale: the largest |q| of the joint on the trajectory,
  // a sample near 0 is a difference of larger numbers) and of the derivative terms.
  const double e = 8 * kEps *
                   (2 * q_scale + std::abs(q0) + std::abs(q1) + (std::abs(v0) + std::abs(v1)) * h +
                    (std::abs(a0) + std::abs(a1)) * h2);
  p.floor_v = 64 * e / h + 16 * kEps * (std::abs(v0) + std::abs(v1));
  p.floor_a = 512 * e / h2 + 16 * kEps * (std::abs(a0) + std::abs(a1));
  p.floor_j = 2048 * e / h3;
  return p;
}

}  // namespace

InterpolationPeaks ComputeInterpolationPeaks(const TimedTrajectory& traj) {
  InterpolationPeaks out;
  const int n = traj.q.empty() ? 0 : static_cast<int>(traj.q[0].size());
  out.velocity = Eigen::VectorXd::Zero(n);
  out.acceleration = Eigen::VectorXd::Zero(n);
  out.jerk = Eigen::VectorXd::Zero(n);
  for (size_t s = 0; s < traj.t.size(); ++s) {
    out.velocity = out.velocity.cwiseMax(traj.qd[s].cwiseAbs());
    out.acceleration = out.acceleration.cwiseMax(traj.qdd[s].cwiseAbs());
  }
  for (size_t s = 0; s + 1 < traj.t.size(); ++s) {
    const double h = traj.t[s + 1] - traj.t[s];
    for (int i = 0; i < n; ++i) {
      const IntervalPeaks p =
          Interval(h, traj.q[s][i], traj.qd[s][i], traj.qdd[s][i], traj.q[s + 1][i],
                   traj.qd[s + 1][i], traj.qdd[s + 1][i], 0.0, nullptr);
      out.velocity[i] = std::max(out.velocity[i], p.v);
      out.acceleration[i] = std::max(out.acceleration[i], p.a);
      out.jerk[i] = std::max(out.jerk[i], p.j);
    }
  }
  return out;
}

absl::Status CheckInterpolatedLimits(const TimedTrajectory& traj, const KinematicLimits& limits,
                                     double relative_tolerance, double* worst_ratio) {
  const size_t m = traj.t.size();
  if (m == 0) return absl::InvalidArgumentError("trajectory has no samples");
  if (traj.q.size() != m || traj.qd.size() != m || traj.qdd.size() != m) {
    return absl::InvalidArgumentError(absl::StrCat("trajectory has ", m, " times but ",
                                                   traj.q.size(), "/", traj.qd.size(), "/",
                                                   traj.qdd.size(), " q/qd/qdd samples"));
  }
  const int n = static_cast<int>(traj.q[0].size());
  if (absl::Status s = ValidateLimits(limits, n); !s.ok()) return s;
  for (size_t s = 0; s < m; ++s) {
    if (traj.q[s].size() != n || traj.qd[s].size() != n || traj.qdd[s].size() != n) {
      return absl::InvalidArgumentError(absl::StrCat("trajectory sample ", s, " has ",
                                                     traj.q[s].size(), "/", traj.qd[s].size(), "/",
                                                     traj.qdd[s].size(), " values, expected ", n));
    }
    if (!std::isfinite(traj.t[s]) || !traj.q[s].allFinite() || !traj.qd[s].allFinite() ||
        !traj.qdd[s].allFinite()) {
      return absl::InvalidArgumentError(absl::StrCat("trajectory sample ", s, " is not finite"));
    }
    if (s > 0 && !(traj.t[s] > traj.t[s - 1])) {
      return absl::InvalidArgumentError(absl::StrCat("trajectory t[", s, "] = ", traj.t[s],
                                                     " s is not after t[", s - 1,
                                                     "] = ", traj.t[s - 1], " s"));
    }
  }
  Eigen::VectorXd q_scale = Eigen::VectorXd::Zero(n);
  for (size_t s = 0; s < m; ++s) q_scale = q_scale.cwiseMax(traj.q[s].cwiseAbs());
  const double k = 1 + relative_tolerance;
  double worst = 0.0;
  std::string message;
  auto consider = [&](double value, double limit, double floor, const char* what, int joint,
                      size_t s, size_t s_end) {
    const double ratio = value / (limit * k + floor);
    if (ratio > worst) {
      worst = ratio;
      if (ratio > 1.0) {
        message = absl::StrCat("joint ", joint, " ", what, " ", value, " exceeds the limit ", limit,
                               " between t = ", traj.t[s], " and ", traj.t[s_end], " s");
      }
    }
  };
  for (size_t s = 0; s < m; ++s) {
    for (int i = 0; i < n; ++i) {
      consider(std::abs(traj.qd[s][i]), limits.velocity[i], 0.0, "velocity", i, s, s);
      consider(std::abs(traj.qdd[s][i]), limits.acceleration[i], 0.0, "acceleration", i, s, s);
    }
  }
  for (size_t s = 0; s + 1 < m; ++s) {
    const double h = traj.t[s + 1] - traj.t[s];
    for (int i = 0; i < n; ++i) {
      // Cheap bounds may stand in for peaks below what is allowed without the roundoff floor.
      const double allowed[3] = {limits.velocity[i] * k, limits.acceleration[i] * k,
                                 limits.jerk[i] * k};
      const IntervalPeaks p =
          Interval(h, traj.q[s][i], traj.qd[s][i], traj.qdd[s][i], traj.q[s + 1][i],
                   traj.qd[s + 1][i], traj.qdd[s + 1][i], q_scale[i], allowed);
      consider(p.v, limits.velocity[i], p.floor_v, "velocity", i, s, s + 1);
      consider(p.a, limits.acceleration[i], p.floor_a, "acceleration", i, s, s + 1);
      consider(p.j, limits.jerk[i], p.floor_j, "jerk", i, s, s + 1);
    }
  }
  if (worst_ratio != nullptr) *worst_ratio = worst;
  if (worst > 1.0) return absl::FailedPreconditionError(message);
  return absl::OkStatus();
}

}  // namespace cell::motion
