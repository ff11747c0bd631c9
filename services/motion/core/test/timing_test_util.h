#pragma once
// Shared by the timing tests: random generators, and an independent check of a time
// parameterization (quintic Hermite interpolation of the output written with the Hermite basis,
// sampled densely: limits, start and end states, time stamps, path following).

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "Eigen/Core"
#include "services/motion/core/lower_bound.h"
#include "services/motion/core/time_parameterization.h"

namespace cell::motion::timing_test {

using Eigen::VectorXd;
using Path = std::vector<VectorXd>;
inline constexpr double kEps = std::numeric_limits<double>::epsilon();

inline double Uniform(std::mt19937_64& rng, double lo, double hi) {
  return std::uniform_real_distribution<double>(lo, hi)(rng);
}
inline double LogUniform(std::mt19937_64& rng, double lo, double hi) {
  return std::exp(Uniform(rng, std::log(lo), std::log(hi)));
}
inline int Int(std::mt19937_64& rng, int lo, int hi) {
  return std::uniform_int_distribution<int>(lo, hi)(rng);
}

inline double DistanceToPolyline(const VectorXd& x, const Path& path) {
  double best = (x - path.front()).norm();
  for (size_t s = 0; s + 1 < path.size(); ++s) {
    const VectorXd& a = path[s];
    const VectorXd& b = path[s + 1];
    double len2 = 0, dot = 0;
    for (int i = 0; i < x.size(); ++i) {
      len2 += (b[i] - a[i]) * (b[i] - a[i]);
      dot += (x[i] - a[i]) * (b[i] - a[i]);
    }
    const double u = len2 > 0 ? std::clamp(dot / len2, 0.0, 1.0) : 0.0;
    double d2 = 0;
    for (int i = 0; i < x.size(); ++i) d2 += std::pow(x[i] - a[i] - u * (b[i] - a[i]), 2);
    best = std::min(best, std::sqrt(d2));
  }
  return best;
}

// Quintic Hermite basis on one interval, written with the Hermite basis functions (not the
// robot's coefficient formula): s = tau / h,
// q = p0 + (p1 - p0) H5 + h v0 H1 + h² a0 H2 + h² a1 H3 + h v1 H4.
// H[k][m] is the k-th derivative in s of H_m (index 0 unused).
struct HermiteBasis {
  double H[4][6];
  explicit HermiteBasis(double s) {
    const double s2 = s * s, s3 = s2 * s, s4 = s3 * s, s5 = s4 * s;
    const double rows[4][6] = {
        {0, s - 6 * s3 + 8 * s4 - 3 * s5, (s2 - 3 * s3 + 3 * s4 - s5) / 2, (s3 - 2 * s4 + s5) / 2,
         -4 * s3 + 7 * s4 - 3 * s5, 10 * s3 - 15 * s4 + 6 * s5},
        {0, 1 - 18 * s2 + 32 * s3 - 15 * s4, (2 * s - 9 * s2 + 12 * s3 - 5 * s4) / 2,
         (3 * s2 - 8 * s3 + 5 * s4) / 2, -12 * s2 + 28 * s3 - 15 * s4, 30 * s2 - 60 * s3 + 30 * s4},
        {0, -36 * s + 96 * s2 - 60 * s3, (2 - 18 * s + 36 * s2 - 20 * s3) / 2,
         (6 * s - 24 * s2 + 20 * s3) / 2, -24 * s + 84 * s2 - 60 * s3,
         60 * s - 180 * s2 + 120 * s3},
        {0, -36 + 192 * s - 180 * s2, (-18 + 72 * s - 60 * s2) / 2, (6 - 48 * s + 60 * s2) / 2,
         -24 + 168 * s - 180 * s2, 60 - 360 * s + 360 * s2}};
    std::copy(&rows[0][0], &rows[0][0] + 24, &H[0][0]);
  }
  // k-th time derivative of joint values (p0, v0, a0) -> (p1, v1, a1) over h (k = 0 without p0).
  double Combo(int k, double h, double p0, double v0, double a0, double p1, double v1,
               double a1) const {
    return ((p1 - p0) * H[k][5] + h * v0 * H[k][1] + h * h * a0 * H[k][2] + h * h * a1 * H[k][3] +
            h * v1 * H[k][4]) /
           std::pow(h, k);
  }
};

// Problems found in a trajectory; empty when it is good.
inline std::string CheckTrajectory(const TimedTrajectory& traj, const Path& path,
                                   const KinematicLimits& l, const TimingOptions& o,
                                   double position_slack) {
  std::ostringstream err;
  const size_t m = traj.t.size();
  const int n = static_cast<int>(path.front().size());
  const double h = o.sample_dt;
  if (m == 0 || traj.q.size() != m || traj.qd.size() != m || traj.qdd.size() != m) {
    return "sizes";
  }
  if (traj.t.front() != 0.0) err << "t[0] = " << traj.t.front() << "; ";
  if (traj.duration() != traj.t.back()) err << "duration; ";
  for (size_t s = 1; s < m; ++s) {
    const double dt = traj.t[s] - traj.t[s - 1];
    if (!(dt > 0) || dt > h * (1 + 1e-9)) {
      err << "dt[" << s << "] = " << dt << "; ";
      break;
    }
  }
  if (traj.q.front() != path.front()) err << "start position; ";
  const VectorXd v_start = o.start_velocity.size() ? o.start_velocity : VectorXd::Zero(n);
  if ((traj.qd.front() - v_start).cwiseAbs().maxCoeff() > 1e-12) err << "start velocity; ";
  if (traj.qdd.front().cwiseAbs().maxCoeff() > 1e-9 * l.acceleration.maxCoeff()) {
    err << "start acceleration " << traj.qdd.front().transpose() << "; ";
  }
  if (traj.q.back() != path.back()) err << "end position; ";
  if (traj.qd.back().cwiseAbs().maxCoeff() != 0.0 || traj.qdd.back().cwiseAbs().maxCoeff() != 0.0) {
    err << "end not at rest; ";
  }
  double worst[3] = {0, 0, 0};
  double worst_dev = 0;
  VectorXd q(n);
  double q_max = 0;
  for (const VectorXd& x : traj.q) q_max = std::max(q_max, x.cwiseAbs().maxCoeff());
  for (size_t s = 0; s + 1 < m && err.str().empty(); ++s) {
    const double hs = traj.t[s + 1] - traj.t[s];
    // Roundoff: the samples are sums of terms up to the largest |q| of the trajectory.
    const double scale = 2 * q_max + 1;
    const double floor[3] = {64 * kEps * scale / hs, 512 * kEps * scale / (hs * hs),
                             4096 * kEps * scale / (hs * hs * hs)};
    for (int k = 0; k <= 8; ++k) {
      const double frac = k / 8.0;
      const HermiteBasis basis(frac);
      for (int i = 0; i < n; ++i) {
        const double args[6] = {traj.q[s][i],     traj.qd[s][i],     traj.qdd[s][i],
                                traj.q[s + 1][i], traj.qd[s + 1][i], traj.qdd[s + 1][i]};
        auto combo = [&](int d) {
          return basis.Combo(d, hs, args[0], args[1], args[2], args[3], args[4], args[5]);
        };
        q[i] = args[0] + combo(0);
        const double r[3] = {std::abs(combo(1)) / (l.velocity[i] * (1 + 1e-6) + floor[0]),
                             std::abs(combo(2)) / (l.acceleration[i] * (1 + 1e-6) + floor[1]),
                             std::abs(combo(3)) / (l.jerk[i] * (1 + 1e-6) + floor[2])};
        for (int c = 0; c < 3; ++c) worst[c] = std::max(worst[c], r[c]);
      }
      // Path following: on the polyline except inside reported blend windows.
      const double t = traj.t[s] + frac * hs;
      double allowed = 0;
      for (const BlendReport& b : traj.blends) {
        if (t >= b.t_begin - 1e-12 && t <= b.t_end + 1e-12)
          allowed = std::max(allowed, b.deviation);
      }
      if (o.kind == PathKind::kDense) allowed = std::max(allowed, traj.path_deviation);
      const double dev = DistanceToPolyline(q, path) - allowed;
      worst_dev = std::max(worst_dev, dev / (position_slack * scale));
    }
  }
  const char* names[3] = {"velocity", "acceleration", "jerk"};
  for (int c = 0; c < 3; ++c) {
    if (worst[c] > 1.0) err << names[c] << " ratio " << worst[c] << "; ";
  }
  if (worst_dev > 1.0) err << "leaves the path by " << worst_dev * position_slack << "; ";
  double max_report = 0;
  for (const BlendReport& b : traj.blends) max_report = std::max(max_report, b.deviation);
  if (o.kind == PathKind::kWaypoints && std::abs(max_report - traj.path_deviation) > 0) {
    err << "path_deviation " << traj.path_deviation << " != max blend " << max_report << "; ";
  }
  return err.str();
}

inline KinematicLimits RandomLimits(std::mt19937_64& rng, int n) {
  KinematicLimits l{VectorXd(n), VectorXd(n), VectorXd(n)};
  const bool extreme = Int(rng, 0, 4) == 0;  // huge or small ratios between the limits
  for (int i = 0; i < n; ++i) {
    l.velocity[i] = LogUniform(rng, 0.2, 5);
    l.acceleration[i] =
        l.velocity[i] * (extreme ? LogUniform(rng, 0.05, 500) : LogUniform(rng, 1, 20));
    l.jerk[i] =
        l.acceleration[i] * (extreme ? LogUniform(rng, 0.05, 1000) : LogUniform(rng, 2, 30));
  }
  return l;
}

}  // namespace cell::motion::timing_test
