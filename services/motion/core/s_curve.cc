#include "services/motion/core/s_curve.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace cell::motion {
namespace {

// Constant-jerk motion of `state` over dt.
MotionState Propagate(const MotionState& s, double jerk, double dt) {
  MotionState out;
  out.p = s.p + dt * (s.v + dt * (s.a / 2 + dt * jerk / 6));
  out.v = s.v + dt * (s.a + dt * jerk / 2);
  out.a = s.a + dt * jerk;
  out.j = jerk;
  return out;
}

// First half (t <= duration / 2) of a rest-to-rest profile.
MotionState ForwardHalf(const SCurve& c, double t) {
  MotionState s;
  const double tj = c.jerk_time, ta = c.accel_time;
  if (t <= tj) return Propagate(s, c.jerk, t);
  s = Propagate(s, c.jerk, tj);
  if (t <= tj + ta) return Propagate(s, 0.0, t - tj);
  s = Propagate(s, 0.0, ta);
  if (t <= 2 * tj + ta) return Propagate(s, -c.jerk, t - tj - ta);
  s = Propagate(s, -c.jerk, tj);
  s.a = 0.0;  // exactly zero at the end of the ramp
  return Propagate(s, 0.0, t - 2 * tj - ta);
}

// Jerk that makes the 7-phase profile with these durations travel exactly `distance`:
// distance = v_peak * (2 tj + ta + tv), v_peak = jerk * tj * (tj + ta).
double JerkFor(double distance, double tj, double ta, double tv) {
  return distance / (tj * (tj + ta) * (2 * tj + ta + tv));
}

SCurve Make(double distance, double tj, double ta, double tv) {
  SCurve c;
  c.distance = distance;
  c.jerk_time = tj;
  c.accel_time = ta;
  c.cruise_time = tv;
  c.jerk = JerkFor(distance, tj, ta, tv);
  return c;
}

}  // namespace

MotionState SCurve::Evaluate(double t) const {
  const double total = duration();
  if (t <= 0.0 || distance <= 0.0) return MotionState{};
  if (t >= total) return MotionState{distance, 0.0, 0.0, 0.0};
  if (t <= total / 2) return ForwardHalf(*this, t);
  const MotionState m = ForwardHalf(*this, total - t);
  return MotionState{distance - m.p, m.v, -m.a, m.j};
}

SCurve OptimalSCurve(double distance, double v_max, double a_max, double j_max) {
  if (!(distance > 0.0)) return SCurve{};
  const double a2j = a_max * a_max / j_max;
  // Acceleration phase reaching velocity v: tau(v) = 2 sqrt(v / J) if v <= A^2 / J (the
  // acceleration limit is not reached), else v / A + A / J.
  auto tau = [&](double v) {
    return v <= a2j ? 2 * std::sqrt(v / j_max) : v / a_max + a_max / j_max;
  };
  if (distance >= v_max * tau(v_max)) {
    const double tj = v_max <= a2j ? std::sqrt(v_max / j_max) : a_max / j_max;
    const double ta = v_max <= a2j ? 0.0 : v_max / a_max - a_max / j_max;
    return Make(distance, tj, ta, std::max(0.0, distance / v_max - tau(v_max)));
  }
  if (distance >= 2 * a_max * a2j / j_max) {
    const double vp =
        (-a2j + std::sqrt(a2j * a2j + 4 * a_max * distance)) / 2;  // peak velocity < V
    return Make(distance, a_max / j_max, std::max(0.0, vp / a_max - a_max / j_max), 0.0);
  }
  return Make(distance, std::cbrt(distance / (2 * j_max)), 0.0, 0.0);
}

SCurve QuantizedSCurve(double distance, double v_max, double a_max, double j_max, double h) {
  if (!(distance > 0.0)) return SCurve{};
  // Shortest possible: one quantum per jerk phase (also keeps tiny distances, whose limits
  // relative to the distance may be huge or infinite, away from the closed form).
  const SCurve shortest = Make(distance, h, 0.0, 0.0);
  if (shortest.jerk <= j_max && shortest.peak_acceleration() <= a_max &&
      shortest.peak_velocity() <= v_max) {
    SCurve c = shortest;
    c.n_jerk = 1;
    return c;
  }
  const SCurve opt = OptimalSCurve(distance, v_max, a_max, j_max);
  // The fastest quantized profile is close to the optimal one: search a window of phase counts
  // around it (the all-rounded-up candidate is inside, and feasible because every duration that
  // grows lowers the jerk, peak acceleration and peak velocity for a fixed distance).
  const int64_t nj_opt = static_cast<int64_t>(std::ceil(opt.jerk_time / h - 1e-9));
  const int64_t na_opt = static_cast<int64_t>(std::ceil(opt.accel_time / h - 1e-9));
  const double tol = 1 + 1e-12;
  SCurve best;
  int64_t best_n = std::numeric_limits<int64_t>::max();
  for (int64_t nj = std::max<int64_t>(1, nj_opt - 3); nj <= nj_opt + 2; ++nj) {
    for (int64_t na = std::max<int64_t>(0, na_opt - 3); na <= na_opt + 2; ++na) {
      const double tj = nj * h, ta = na * h;
      // distance / (2 tj + ta + tv) = v_peak <= V; a_peak = v_peak / (tj + ta) <= A;
      // jerk = a_peak / tj <= J.
      const double x_min = std::max(
          {distance / v_max, distance / (a_max * (tj + ta)), distance / (j_max * tj * (tj + ta))});
      int64_t nv =
          std::max<int64_t>(0, static_cast<int64_t>(std::ceil((x_min - 2 * tj - ta) / h - 1e-9)));
      for (;; ++nv) {
        const SCurve c = Make(distance, tj, ta, nv * h);
        if (c.jerk <= j_max * tol && c.peak_acceleration() <= a_max * tol &&
            c.peak_velocity() <= v_max * tol) {
          break;
        }
      }
      const int64_t n = 4 * nj + 2 * na + nv;
      const SCurve c = Make(distance, tj, ta, nv * h);
      if (n < best_n || (n == best_n && c.jerk < best.jerk)) {
        best = c;
        best.n_jerk = nj;
        best.n_accel = na;
        best.n_cruise = nv;
        best_n = n;
      }
    }
  }
  return best;
}

MotionState BrakingRamp::Evaluate(double t) const {
  const double total = duration();
  if (t <= 0.0 || total <= 0.0) return MotionState{0.0, t <= 0.0 ? 1.0 : 0.0, 0.0, 0.0};
  if (t >= total) return MotionState{distance(), 0.0, 0.0, 0.0};
  auto forward = [&](double s) {
    const MotionState start{0.0, 1.0, 0.0, 0.0};
    if (s <= jerk_time) return Propagate(start, -jerk, s);
    return Propagate(Propagate(start, -jerk, jerk_time), 0.0, s - jerk_time);
  };
  if (t <= total / 2) return forward(t);
  // Point symmetry of the velocity about the midpoint: v(t) = 1 - v(T - t).
  const MotionState m = forward(total - t);
  return MotionState{distance() - (total - t) + m.p, 1.0 - m.v, m.a, -m.j};
}

BrakingRamp OptimalBrakingRamp(double a_max, double j_max) {
  BrakingRamp r;
  if (1.0 >= a_max * a_max / j_max) {
    r.jerk_time = a_max / j_max;
    r.accel_time = 1.0 / a_max - a_max / j_max;
  } else {
    r.jerk_time = std::sqrt(1.0 / j_max);
  }
  r.jerk = 1.0 / (r.jerk_time * (r.jerk_time + r.accel_time));
  return r;
}

BrakingRamp QuantizedBrakingRamp(double a_max, double j_max, double h) {
  if (1.0 / (h * h) <= j_max && 1.0 / h <= a_max) {
    BrakingRamp r;  // one quantum per jerk phase
    r.jerk_time = h;
    r.jerk = 1.0 / (h * h);
    r.n_jerk = 1;
    return r;
  }
  const BrakingRamp opt = OptimalBrakingRamp(a_max, j_max);
  const int64_t nj_opt = static_cast<int64_t>(std::ceil(opt.jerk_time / h - 1e-9));
  const double tol = 1 + 1e-12;
  BrakingRamp best;
  int64_t best_n = std::numeric_limits<int64_t>::max();
  for (int64_t nj = std::max<int64_t>(1, nj_opt - 3); nj <= nj_opt + 2; ++nj) {
    const double tj = nj * h;
    // a_peak = 1 / (tj + ta) <= A and jerk = a_peak / tj <= J.
    const double sum_min = std::max(1.0 / a_max, 1.0 / (j_max * tj));
    int64_t na = std::max<int64_t>(0, static_cast<int64_t>(std::ceil((sum_min - tj) / h - 1e-9)));
    BrakingRamp r;
    for (;; ++na) {
      r.jerk_time = tj;
      r.accel_time = na * h;
      r.jerk = 1.0 / (tj * (tj + r.accel_time));
      if (r.jerk <= j_max * tol && r.jerk * tj <= a_max * tol) break;
    }
    r.n_jerk = nj;
    r.n_accel = na;
    const int64_t n = 2 * nj + na;
    if (n < best_n || (n == best_n && r.jerk < best.jerk)) {
      best = r;
      best_n = n;
    }
  }
  return best;
}

}  // namespace cell::motion
