// kDense: quintic B-spline through the dense points, S-curve of its parameter, uniform time
// dilation (time_parameterization.h).

#include <algorithm>
#include <cmath>
#include <limits>

#include "services/common/core/status_macros.h"
#include "services/motion/core/bspline.h"
#include "services/motion/core/interpolation_check.h"
#include "services/motion/core/s_curve.h"
#include "services/motion/core/timing_internal.h"

namespace cell::motion::internal {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr double kDilationMargin = 1e-3;  // on the dilation from the dense sampling pass
constexpr int kSubsamples = 16;           // per data interval, for the deviation bound

// Upper bound of the distance of the curve from the polyline: on every data interval
// [u_i, u_i+1] the curve is compared with the chord point at the same parameter,
// e(u) = C(u) - (p_i + (u - u_i) (p_i+1 - p_i) / (u_i+1 - u_i)), sampled kSubsamples times
// with the first-order Lipschitz bound of |e| between samples. Also returns max |dC_i/du|.
double FitDeviation(const QuinticBSpline& curve, const std::vector<double>& u,
                    const std::vector<Eigen::VectorXd>& points, Eigen::VectorXd* max_slope) {
  double worst = 0.0;
  Eigen::VectorXd c, d1, d2;
  *max_slope = Eigen::VectorXd::Zero(points.front().size());
  for (size_t i = 0; i + 1 < points.size(); ++i) {
    const double du = u[i + 1] - u[i];
    const Eigen::VectorXd slope = (points[i + 1] - points[i]) / du;
    const double step = du / kSubsamples;
    double e_prev = 0.0, de_prev = 0.0, curv_prev = 0.0;
    for (int s = 0; s <= kSubsamples; ++s) {
      const double x = s == kSubsamples ? u[i + 1] : u[i] + s * step;
      curve.Evaluate(x, &c, &d1, &d2);
      *max_slope = max_slope->cwiseMax(d1.cwiseAbs());
      const double e = (c - points[i] - (x - u[i]) * slope).norm();
      const double de = (d1 - slope).norm(), curv = d2.norm();
      worst = std::max(worst, e);
      if (s > 0) {
        const double lipschitz = std::min(de, de_prev) + 2 * std::max(curv, curv_prev) * step;
        worst = std::max(worst, (e + e_prev + lipschitz * step) / 2);
      }
      e_prev = e;
      de_prev = de;
      curv_prev = curv;
    }
  }
  return worst;
}

// Smallest time dilation k for which q(t) = C(sigma(t / k)) keeps every limit, from samples of
// the profile every `step` (and its end): v / k, a / k^2, j / k^3.
double RequiredDilation(const SCurve& profile, const QuinticBSpline& curve,
                        const KinematicLimits& plan, double step) {
  const double total = profile.duration();
  const int64_t count = std::max<int64_t>(8, static_cast<int64_t>(std::ceil(total / step)));
  Eigen::VectorXd c, d1, d2, d3;
  double rv = 0.0, ra = 0.0, rj = 0.0;  // largest |v| / V, |a| / A, |j| / J
  for (int64_t n = 0; n <= count; ++n) {
    const MotionState s = profile.Evaluate(total * static_cast<double>(n) / count);
    curve.Evaluate(s.p, &c, &d1, &d2, &d3);
    for (int i = 0; i < c.size(); ++i) {
      const double v = d1[i] * s.v;
      const double a = d2[i] * s.v * s.v + d1[i] * s.a;
      const double j = d3[i] * s.v * s.v * s.v + 3 * d2[i] * s.v * s.a + d1[i] * s.j;
      rv = std::max(rv, std::abs(v) / plan.velocity[i]);
      ra = std::max(ra, std::abs(a) / plan.acceleration[i]);
      rj = std::max(rj, std::abs(j) / plan.jerk[i]);
    }
  }
  return std::max({rv, std::sqrt(ra), std::cbrt(rj)});
}

struct DenseProfile {
  SCurve profile;
  double k = kInf;
};

// Dilation k and a profile quantized to h / k (its jerk switches land on the h grid once
// dilated) with RequiredDilation(profile) <= k; the smallest such k found by a few fixed-point
// steps from the continuous optimum.
DenseProfile ChooseDilation(const QuinticBSpline& curve, double vs, double as, double js,
                            const KinematicLimits& plan, double h, double k_min) {
  const double length = curve.length();
  const SCurve opt = OptimalSCurve(length, vs, as, js);
  double k = std::max(
      k_min, RequiredDilation(opt, curve, plan, opt.duration() / 2000) * (1 + kDilationMargin));
  DenseProfile best;
  for (int it = 0; it < 40; ++it) {
    const SCurve prof = QuantizedSCurve(length, vs, as, js, h / k);
    const double need = RequiredDilation(prof, curve, plan, h / k / 8) * (1 + kDilationMargin);
    if (need <= k) {
      if (k < best.k) best = DenseProfile{prof, k};
      if (need >= k * (1 - 2e-3) || it >= 8 || need < k_min) break;
      k = std::max(need, k_min);  // try a smaller dilation
    } else if (best.k < kInf && it >= 8) {
      break;
    } else {
      k = need * (1 + 1e-4);
    }
  }
  return best;
}

}  // namespace

absl::StatusOr<TimedTrajectory> TimeDense(const std::vector<Eigen::VectorXd>& path,
                                          const KinematicLimits& plan,
                                          const KinematicLimits& limits,
                                          const TimingOptions& options) {
  const std::vector<int> kept = DistinctPoints(path);
  if (kept.size() <= 2) return TimeWaypoints(path, plan, options, options.blend);
  const double h = options.sample_dt;
  std::vector<Eigen::VectorXd> points;
  std::vector<double> u{0.0};
  for (int k : kept) {
    if (!points.empty()) u.push_back(u.back() + (path[k] - points.back()).norm());
    points.push_back(path[k]);
  }

  // Fewest uniform knot intervals (smoothest curve) within the tolerance.
  const int n_intervals = static_cast<int>(points.size()) - 1;
  QuinticBSpline curve;
  Eigen::VectorXd slope;
  double deviation = kInf;
  Eigen::VectorXd c;
  for (int m = 1;; m = std::min(2 * m, 2 * n_intervals)) {
    QuinticBSpline candidate = QuinticBSpline::Fit(u, points, m);
    // The residuals at the points alone rule most candidates out cheaply.
    double residual = 0.0;
    for (size_t i = 0; i < points.size(); ++i) {
      candidate.Evaluate(u[i], &c);
      residual = std::max(residual, (c - points[i]).norm());
    }
    if (residual > options.dense_tolerance && m < 2 * n_intervals) continue;
    Eigen::VectorXd s;
    const double dev = FitDeviation(candidate, u, points, &s);
    if (dev < deviation) {
      curve = std::move(candidate);
      slope = s;
      deviation = dev;
    }
    if (deviation <= options.dense_tolerance || m >= 2 * n_intervals) break;
  }
  TimingOptions stop_options = options;
  stop_options.kind = PathKind::kWaypoints;
  if (deviation > options.dense_tolerance) {
    // No smooth curve within the tolerance (e.g. a sharp corner in the points): follow the
    // polyline exactly, stopping at every point.
    return TimeWaypoints(path, plan, stop_options, false);
  }

  double vs = kInf, as = kInf, js = kInf;
  for (int i = 0; i < slope.size(); ++i) {
    if (slope[i] <= 0.0) continue;
    vs = std::min(vs, plan.velocity[i] / slope[i]);
    as = std::min(as, plan.acceleration[i] / slope[i]);
    js = std::min(js, plan.jerk[i] / slope[i]);
  }

  // On a curved path the curvature terms (C'' s'^2 and C''' s'^3) grow with the parameter
  // speed: a lower parameter speed limit can beat a larger uniform dilation. Keep the fastest.
  double best_time = kInf, best_vs = vs;
  for (double alpha : {1.0, 0.8, 0.65, 0.5, 0.35}) {
    const SCurve opt = OptimalSCurve(curve.length(), alpha * vs, as, js);
    const double time = opt.duration() * RequiredDilation(opt, curve, plan, opt.duration() / 400);
    if (time < best_time) {
      best_time = time;
      best_vs = alpha * vs;
    }
  }
  vs = best_vs;

  // Start velocity: brake and come back to the first point, then follow the curve.
  TimedTrajectory out;
  const bool moving = Moving(options);
  if (moving) {
    CELL_ASSIGN_OR_RETURN(out, TimeWaypoints({path.front()}, plan, stop_options, options.blend));
  }
  const int64_t offset = moving ? static_cast<int64_t>(out.t.size()) - 1 : 0;

  double k_min = 0.0;
  for (int attempt = 0; attempt < 8; ++attempt) {
    const DenseProfile dense = ChooseDilation(curve, vs, as, js, plan, h, k_min);
    if (!(dense.k < kInf)) break;
    TimedTrajectory traj = out;
    const double k = dense.k, quantum = h / k;
    const int64_t total =
        4 * dense.profile.n_jerk + 2 * dense.profile.n_accel + dense.profile.n_cruise;
    CELL_RETURN_IF_ERROR(CheckSampleCount(offset + total + 1, h));
    Eigen::VectorXd q, d1, d2;
    for (int64_t n = moving ? 1 : 0; n <= total; ++n) {
      const MotionState s = dense.profile.Evaluate(static_cast<double>(n) * quantum);
      curve.Evaluate(n == total ? curve.length() : s.p, &q, &d1, &d2);
      traj.t.push_back(static_cast<double>(offset + n) * h);
      traj.q.push_back(q);
      traj.qd.push_back(d1 * (s.v / k));
      traj.qdd.push_back((d2 * (s.v * s.v) + d1 * s.a) / (k * k));
    }
    traj.qd.back().setZero();
    traj.qdd.back().setZero();
    traj.path_deviation = std::max(traj.path_deviation, deviation);
    traj.time_dilation = k;
    double worst = 0.0;
    if (CheckInterpolatedLimits(traj, limits, 1e-9, &worst).ok()) return traj;
    // The interpolation between samples exceeds the continuous motion: dilate further.
    k_min = k * std::max(1.001, worst * 1.001);
  }
  return TimeWaypoints(path, plan, stop_options, false);
}

}  // namespace cell::motion::internal
