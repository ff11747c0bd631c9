#include "services/motion/core/superposition.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace cell::motion::internal {
namespace {
constexpr double kInfinity = std::numeric_limits<double>::infinity();
}  // namespace

void Superposition::Evaluate(double t, Eigen::VectorXd* q, Eigen::VectorXd* qd,
                             Eigen::VectorXd* qdd, Eigen::VectorXd* qddd) const {
  const int n = static_cast<int>(start.size());
  qd->setZero(n);
  qdd->setZero(n);
  if (qddd != nullptr) qddd->setZero(n);
  t = std::max(t, 0.0);
  // First term still running; every earlier one has finished at its end position (its
  // successor's base), so positions at term boundaries are exact.
  size_t m = 0;
  while (m < terms.size() && static_cast<double>(terms[m].end()) * h <= t) ++m;
  if (m == terms.size()) {
    *q = end;
    return;
  }
  *q = terms[m].base;
  for (size_t k = m; k < terms.size(); ++k) {
    const double t0 = static_cast<double>(terms[k].start) * h;
    if (t0 > t) break;
    const MotionState s = terms[k].Evaluate(t - t0);
    const Eigen::VectorXd& d = terms[k].direction;
    *q += s.p * d;
    *qd += s.v * d;
    *qdd += s.a * d;
    if (qddd != nullptr) *qddd += s.j * d;
  }
}

bool OverlapFeasible(const Term& a, const Term& b, int64_t overlap, double h,
                     const KinematicLimits& limits) {
  if (overlap <= 0) return true;
  const int n = static_cast<int>(a.direction.size());
  const int64_t offset = a.length - overlap;  // a's local step where b starts
  Eigen::VectorXd v0(n), a0(n);
  for (int64_t s = 0; s <= overlap; ++s) {
    const MotionState fa = a.Evaluate(static_cast<double>(offset + s) * h);
    const MotionState fb = b.Evaluate(static_cast<double>(s) * h);
    const Eigen::VectorXd v = fa.v * a.direction + fb.v * b.direction;
    const Eigen::VectorXd acc = fa.a * a.direction + fb.a * b.direction;
    for (int i = 0; i < n; ++i) {
      if (std::abs(v[i]) > limits.velocity[i] || std::abs(acc[i]) > limits.acceleration[i]) {
        return false;
      }
    }
    if (s > 0) {
      // Interval [s - 1, s]: constant jerk (evaluated at the midpoint), linear acceleration
      // (checked at the ends), quadratic velocity (vertex).
      const MotionState ja = a.Evaluate((static_cast<double>(offset + s) - 0.5) * h);
      const MotionState jb = b.Evaluate((static_cast<double>(s) - 0.5) * h);
      for (int i = 0; i < n; ++i) {
        const double j = ja.j * a.direction[i] + jb.j * b.direction[i];
        if (std::abs(j) > limits.jerk[i]) return false;
        if (j != 0.0) {
          const double tau = -a0[i] / j;
          if (tau > 0.0 && tau < h &&
              std::abs(v0[i] - a0[i] * a0[i] / (2 * j)) > limits.velocity[i]) {
            return false;
          }
        }
      }
    }
    v0 = v;
    a0 = acc;
  }
  return true;
}

double DistanceToSegment(const Eigen::VectorXd& x, const Eigen::VectorXd& a,
                         const Eigen::VectorXd& b) {
  double len2 = 0.0, dot = 0.0;
  for (int i = 0; i < x.size(); ++i) {
    len2 += (b[i] - a[i]) * (b[i] - a[i]);
    dot += (x[i] - a[i]) * (b[i] - a[i]);
  }
  const double u = len2 > 0.0 ? std::clamp(dot / len2, 0.0, 1.0) : 0.0;
  double d2 = 0.0;
  for (int i = 0; i < x.size(); ++i) {
    const double e = x[i] - a[i] - u * (b[i] - a[i]);
    d2 += e * e;
  }
  return std::sqrt(d2);
}

double MaxDeviation(const Superposition& motion, double t_begin, double t_end,
                    const std::vector<Eigen::VectorXd>& points, int first_segment, int last_segment,
                    const KinematicLimits& limits) {
  const int segments = static_cast<int>(points.size()) - 1;
  first_segment = std::max(first_segment, 0);
  last_segment = std::min(last_segment, segments - 1);
  Eigen::VectorXd q, qd, qdd;
  struct Sample {
    double t, distance, speed;
  };
  auto sample = [&](double t) {
    motion.Evaluate(t, &q, &qd, &qdd);
    double d = segments <= 0 ? (q - points.front()).norm() : kInfinity;
    for (int s = first_segment; s <= last_segment; ++s) {
      d = std::min(d, DistanceToSegment(q, points[s], points[s + 1]));
    }
    return Sample{t, d, qd.norm()};
  };
  // Samples every h / 16, then bisection of every interval whose Lipschitz bound could exceed
  // the largest sampled distance by more than kSlack: on [t0, t1] the distance changes at most
  // as fast as |qd| <= min(|qd(t0)|, |qd(t1)|) + |A| (t1 - t0), so it is at most
  // (d0 + d1 + L (t1 - t0)) / 2.
  constexpr double kSlack = 1e-6;  // rad
  const double a_norm = limits.acceleration.norm();
  const int64_t count =
      std::max<int64_t>(1, static_cast<int64_t>(std::ceil((t_end - t_begin) / (motion.h / 16))));
  std::vector<Sample> samples;
  double worst = 0.0;
  for (int64_t s = 0; s <= count; ++s) {
    samples.push_back(sample(s == count ? t_end
                                        : t_begin + (t_end - t_begin) * static_cast<double>(s) /
                                                        static_cast<double>(count)));
    worst = std::max(worst, samples.back().distance);
  }
  auto bound = [&](const Sample& x, const Sample& y) {
    const double dt = y.t - x.t;
    return (x.distance + y.distance + (std::min(x.speed, y.speed) + a_norm * dt) * dt) / 2;
  };
  std::vector<std::pair<Sample, Sample>> open;
  for (size_t s = 0; s + 1 < samples.size(); ++s) open.emplace_back(samples[s], samples[s + 1]);
  double result = worst;
  while (!open.empty()) {
    const auto [x, y] = open.back();
    open.pop_back();
    const double b = bound(x, y);
    if (b <= worst + kSlack || y.t - x.t < motion.h * 1e-6) {
      result = std::max(result, b);
      continue;
    }
    const Sample m = sample(0.5 * (x.t + y.t));
    worst = std::max(worst, m.distance);
    result = std::max(result, m.distance);
    open.emplace_back(x, m);
    open.emplace_back(m, y);
  }
  return result;
}

}  // namespace cell::motion::internal
