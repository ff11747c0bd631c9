// 1-D profiles, the lower-bound formula and the interpolation check (fixed seeds).

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>

#include "services/motion/core/interpolation_check.h"
#include "services/motion/core/lower_bound.h"
#include "services/motion/core/s_curve.h"

namespace cell::motion {
namespace {

double LogUniform(std::mt19937_64& rng, double lo, double hi) {
  return std::exp(std::uniform_real_distribution<double>(std::log(lo), std::log(hi))(rng));
}

// Independent numeric minimum time: the largest distance reachable from rest to rest in time T
// by a jerk-saturated symmetric profile (jerk time tj, acceleration time ta, cruise the rest),
// maximized numerically over tj (ta in closed form for each tj), then bisection on T.
double MaxDistance(double T, double V, double A, double J) {
  double best = 0.0;
  const double tj_max = std::min(A / J, T / 4);
  const int n = 4000;
  for (int k = 1; k <= n; ++k) {
    const double tj = tj_max * k / n;
    // D(ta) = J tj (tj + ta) (T - 2 tj - ta), concave, vertex at ta = (T - 3 tj) / 2.
    double ta = (T - 3 * tj) / 2;
    ta = std::clamp(ta, 0.0, std::max(0.0, (T - 4 * tj) / 2));
    ta = std::min(ta, std::max(0.0, V / (J * tj) - tj));  // peak velocity <= V
    const double vp = std::min(V, J * tj * (tj + ta));
    best = std::max(best, vp * (T - 2 * tj - ta));
  }
  return best;
}

double NumericMinimumTime(double D, double V, double A, double J) {
  double lo = 0.0, hi = 1.0;
  while (MaxDistance(hi, V, A, J) < D) hi *= 2;
  for (int it = 0; it < 60; ++it) {
    const double mid = (lo + hi) / 2;
    (MaxDistance(mid, V, A, J) >= D ? hi : lo) = mid;
  }
  return hi;
}

TEST(LowerBound, ClosedFormCases) {
  // V = 1, A = 2, J = 10: tau(V) = 1/2 + 1/5 = 0.7 (A reached since V > A²/J = 0.4).
  EXPECT_NEAR(RestToRestMinimumTime(2.0, 1, 2, 10), 2.0 + 0.7, 1e-12);
  // D = 0.5 < V tau(V) = 0.7 and >= 2 A³/J² = 0.16: v_p = (-0.4 + sqrt(0.16 + 4)) / 2.
  const double vp = (-0.4 + std::sqrt(0.16 + 4.0)) / 2;
  EXPECT_NEAR(RestToRestMinimumTime(0.5, 1, 2, 10), 2 * (vp / 2 + 0.2), 1e-12);
  // D = 0.1 < 0.16: T = 4 (D / 2J)^(1/3).
  EXPECT_NEAR(RestToRestMinimumTime(0.1, 1, 2, 10), 4 * std::cbrt(0.1 / 20), 1e-12);
  // V <= A²/J: tau(V) = 2 sqrt(V/J).
  EXPECT_NEAR(RestToRestMinimumTime(3.0, 0.1, 2, 10), 30 + 2 * std::sqrt(0.01), 1e-12);
  EXPECT_EQ(RestToRestMinimumTime(0.0, 1, 1, 1), 0.0);
  EXPECT_EQ(RestToRestMinimumTime(-2.0, 1, 2, 10), RestToRestMinimumTime(2.0, 1, 2, 10));
}

TEST(LowerBound, MaxOverJoints) {
  KinematicLimits l{Eigen::Vector3d(1, 2, 3), Eigen::Vector3d(2, 2, 2),
                    Eigen::Vector3d(10, 10, 10)};
  const Eigen::Vector3d qa(0, 0, 0), qb(0.5, -3.0, 1.0);
  const double expected =
      std::max({RestToRestMinimumTime(0.5, 1, 2, 10), RestToRestMinimumTime(3.0, 2, 2, 10),
                RestToRestMinimumTime(1.0, 3, 2, 10)});
  EXPECT_DOUBLE_EQ(RestToRestLowerBound(qa, qb, l), expected);
}

TEST(LowerBound, MatchesNumericOptimum) {
  std::mt19937_64 rng(11);
  for (int c = 0; c < 300; ++c) {
    const double V = LogUniform(rng, 0.05, 20), A = LogUniform(rng, 0.05, 200),
                 J = LogUniform(rng, 0.05, 5000), D = LogUniform(rng, 1e-6, 50);
    const double formula = RestToRestMinimumTime(D, V, A, J);
    const double numeric = NumericMinimumTime(D, V, A, J);
    EXPECT_NEAR(formula, numeric, 2e-3 * formula) << D << " " << V << " " << A << " " << J;
  }
}

TEST(SCurve, OptimalProfileIsFeasibleAndMatchesTheBound) {
  std::mt19937_64 rng(12);
  for (int c = 0; c < 2000; ++c) {
    const double V = LogUniform(rng, 1e-2, 1e2), A = LogUniform(rng, 1e-2, 1e3),
                 J = LogUniform(rng, 1e-2, 1e5), D = LogUniform(rng, 1e-9, 1e2);
    const SCurve s = OptimalSCurve(D, V, A, J);
    ASSERT_NEAR(s.duration(), RestToRestMinimumTime(D, V, A, J), 1e-9 * s.duration());
    // Sampled values within the limits, no reversal; central differences of position and
    // velocity agree with the analytic velocity and acceleration (also across the mirror).
    std::uniform_real_distribution<double> at(0.0, s.duration());
    for (int k = 0; k <= 400; ++k) {
      const double t = k < 200 ? s.duration() * k / 200 : at(rng);
      const MotionState e = s.Evaluate(t);
      ASSERT_LE(std::abs(e.v), V * (1 + 1e-9));
      ASSERT_LE(std::abs(e.a), A * (1 + 1e-9));
      ASSERT_LE(std::abs(e.j), J * (1 + 1e-9));
      ASSERT_GE(e.v, -1e-12 * V);
      const double dt = 1e-5 * s.duration();
      if (t < dt || t > s.duration() - dt) continue;
      const MotionState lo = s.Evaluate(t - dt), hi = s.Evaluate(t + dt);
      EXPECT_NEAR((hi.p - lo.p) / (2 * dt), e.v, 1e-6 * V + J * dt * dt + 1e-12 * D / dt) << t;
      EXPECT_NEAR((hi.v - lo.v) / (2 * dt), e.a, 1e-6 * A + J * dt) << t;
    }
    const MotionState end = s.Evaluate(s.duration());
    EXPECT_EQ(end.p, D);
    EXPECT_EQ(end.v, 0.0);
  }
}

TEST(SCurve, QuantizedProfileIsFeasibleOnTheGridAndNearlyOptimal) {
  std::mt19937_64 rng(13);
  double excess_sum = 0;
  const int cases = 2000;
  for (int c = 0; c < cases; ++c) {
    const double V = LogUniform(rng, 1e-2, 1e2), A = LogUniform(rng, 1e-2, 1e3),
                 J = LogUniform(rng, 1e-2, 1e5), D = LogUniform(rng, 1e-9, 1e2);
    const double h = c % 3 == 0 ? 0.001 : 0.008;
    const SCurve s = QuantizedSCurve(D, V, A, J, h);
    const double total = 4 * s.n_jerk + 2 * s.n_accel + s.n_cruise;
    ASSERT_NEAR(s.duration(), total * h, 1e-9);
    EXPECT_LE(s.jerk, J * (1 + 1e-12));
    EXPECT_LE(s.peak_acceleration(), A * (1 + 1e-12));
    EXPECT_LE(s.peak_velocity(), V * (1 + 1e-12));
    const double opt = RestToRestMinimumTime(D, V, A, J);
    EXPECT_GE(s.duration(), opt * (1 - 1e-12));
    EXPECT_LE(s.duration(), opt + 7 * h + 1e-12);
    excess_sum += (s.duration() - opt) / h;
    // Constant jerk on every grid interval.
    for (int64_t k = 0; k < static_cast<int64_t>(total); ++k) {
      const double j0 = s.Evaluate((k + 0.01) * h).j, j1 = s.Evaluate((k + 0.99) * h).j;
      ASSERT_EQ(j0, j1) << "jerk switches inside interval " << k;
    }
    EXPECT_EQ(s.Evaluate(s.duration()).p, D);
  }
  // The fastest quantized profile costs a couple of periods on average, not the worst 7.
  EXPECT_LT(excess_sum / cases, 3.0);
}

TEST(BrakingRamp, FromUnitVelocityToRest) {
  std::mt19937_64 rng(14);
  for (int c = 0; c < 1000; ++c) {
    const double A = LogUniform(rng, 1e-2, 1e3), J = LogUniform(rng, 1e-2, 1e5);
    for (const BrakingRamp& r : {OptimalBrakingRamp(A, J), QuantizedBrakingRamp(A, J, 0.008)}) {
      EXPECT_LE(r.jerk, J * (1 + 1e-12));
      EXPECT_LE(r.jerk * r.jerk_time, A * (1 + 1e-12));
      EXPECT_EQ(r.Evaluate(0).v, 1.0);
      const MotionState end = r.Evaluate(r.duration());
      EXPECT_EQ(end.v, 0.0);
      EXPECT_NEAR(end.p, r.duration() / 2, 1e-12);
      for (int k = 0; k <= 100; ++k) {
        const MotionState m = r.Evaluate(r.duration() * k / 100);
        EXPECT_GE(m.v, -1e-12);
        EXPECT_LE(m.v, 1 + 1e-12);
        EXPECT_LE(std::abs(m.a), A * (1 + 1e-9));
      }
      // Continuity at the midpoint (mirrored evaluation).
      const double mid = r.duration() / 2;
      EXPECT_NEAR(r.Evaluate(mid - 1e-12).p, r.Evaluate(mid + 1e-12).p, 1e-9);
      EXPECT_NEAR(r.Evaluate(mid - 1e-12).v, r.Evaluate(mid + 1e-12).v, 1e-9);
    }
    const BrakingRamp opt = OptimalBrakingRamp(A, J);
    const double t_opt = 1.0 >= A * A / J ? 1 / A + A / J : 2 / std::sqrt(J);
    EXPECT_NEAR(opt.duration(), t_opt, 1e-9 * t_opt);
  }
}

// The reason for quantizing: the continuous optimal profile sampled at 8 ms and joined by the
// robot's quintic interpolation exceeds the jerk limit, and the check finds it.
TEST(InterpolationCheck, ContinuousProfileViolatesJerkAfterSampling) {
  const double V = 2, A = 8, J = 60, D = 1.3, h = 0.008;
  auto sample = [&](const SCurve& s) {
    TimedTrajectory traj;
    const int n = static_cast<int>(std::ceil(s.duration() / h));
    for (int k = 0; k <= n; ++k) {
      const double t = std::min(k * h, s.duration());
      if (k == n && t - traj.t.back() < 1e-9) break;
      const MotionState m = s.Evaluate(t);
      traj.t.push_back(t);
      traj.q.push_back(Eigen::VectorXd::Constant(1, m.p));
      traj.qd.push_back(Eigen::VectorXd::Constant(1, m.v));
      traj.qdd.push_back(Eigen::VectorXd::Constant(1, m.a));
    }
    return traj;
  };
  const KinematicLimits l{Eigen::VectorXd::Constant(1, V), Eigen::VectorXd::Constant(1, A),
                          Eigen::VectorXd::Constant(1, J)};
  const TimedTrajectory continuous = sample(OptimalSCurve(D, V, A, J));
  double worst = 0;
  const absl::Status s = CheckInterpolatedLimits(continuous, l, 1e-9, &worst);
  EXPECT_EQ(s.code(), absl::StatusCode::kFailedPrecondition);
  EXPECT_NE(s.message().find("jerk"), std::string::npos) << s;
  const InterpolationPeaks peaks = ComputeInterpolationPeaks(continuous);
  EXPECT_GT(peaks.jerk[0], 1.05 * J);
  EXPECT_NEAR(worst, peaks.jerk[0] / (J * (1 + 1e-9)), 1e-6);
  EXPECT_TRUE(CheckInterpolatedLimits(sample(QuantizedSCurve(D, V, A, J, h)), l).ok());
}

TEST(InterpolationCheck, RejectsMalformedTrajectories) {
  const KinematicLimits l{Eigen::VectorXd::Ones(1), Eigen::VectorXd::Ones(1),
                          Eigen::VectorXd::Ones(1)};
  TimedTrajectory traj;
  EXPECT_EQ(CheckInterpolatedLimits(traj, l).code(), absl::StatusCode::kInvalidArgument);
  const Eigen::VectorXd z = Eigen::VectorXd::Zero(1);
  traj.t = {0.0, 0.0};
  traj.q = traj.qd = traj.qdd = {z, z};
  const absl::Status s = CheckInterpolatedLimits(traj, l);
  EXPECT_EQ(s.code(), absl::StatusCode::kInvalidArgument);
  EXPECT_NE(s.message().find("not after"), std::string::npos) << s;
}

}  // namespace
}  // namespace cell::motion
