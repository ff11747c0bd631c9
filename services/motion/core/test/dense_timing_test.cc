// TimeParameterize (kDense): Cartesian-like dense paths, checked by timing_test_util.h.

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>
#include <string>
#include <vector>

#include "services/motion/core/lower_bound.h"
#include "services/motion/core/test/timing_test_util.h"
#include "services/motion/core/time_parameterization.h"

namespace cell::motion {
namespace {

using Eigen::VectorXd;
using timing_test::CheckTrajectory;
using timing_test::Int;
using timing_test::Path;
using timing_test::RandomLimits;
using timing_test::Uniform;

// A Cartesian-like line: ~300 points 3 mrad apart on a gently curved joint-space curve with
// tiny noise (IK), random limits.
Path DenseLine(std::mt19937_64& rng, int n, double noise, double bend) {
  const VectorXd a = VectorXd::NullaryExpr(n, [&]() { return Uniform(rng, -1, 1); });
  const VectorXd d = VectorXd::NullaryExpr(n, [&]() { return Uniform(rng, -0.5, 0.5); });
  const VectorXd e = VectorXd::NullaryExpr(n, [&]() { return Uniform(rng, -bend, bend); });
  const int points = std::max(3, static_cast<int>(d.norm() / 0.003));
  Path p;
  for (int k = 0; k < points; ++k) {
    const double s = static_cast<double>(k) / (points - 1);
    VectorXd q = a + s * d + std::sin(M_PI * s) * e;
    if (k > 0 && k + 1 < points)
      q += VectorXd::NullaryExpr(n, [&]() { return Uniform(rng, -noise, noise); });
    p.push_back(q);
  }
  return p;
}

TEST(TimeParameterize, DensePathsFollowThePointsWithinTolerance) {
  std::mt19937_64 rng(99);
  int failures = 0;
  std::string first;
  double dilation_max = 0;
  for (int c = 0; c < 300; ++c) {
    const int n = Int(rng, 1, 8);
    const KinematicLimits l = RandomLimits(rng, n);
    const Path path = DenseLine(rng, n, c % 2 ? 1e-6 : 0.0, c % 3 ? 0.05 : 0.0);
    TimingOptions o;
    o.kind = PathKind::kDense;
    if (c % 7 == 0) o.start_velocity = l.velocity * 0.5;
    const absl::StatusOr<TimedTrajectory> t = TimeParameterize(path, l, o);
    std::string problem = t.ok() ? CheckTrajectory(*t, path, l, o, 1e-9) : t.status().ToString();
    if (t.ok()) {
      if (o.start_velocity.size() == 0 && t->path_deviation > o.dense_tolerance) {
        problem += "deviation over tolerance; ";
      }
      dilation_max = std::max(dilation_max, t->time_dilation);
    }
    if (!problem.empty() && ++failures <= 5) first += std::to_string(c) + ": " + problem + "\n";
  }
  EXPECT_EQ(failures, 0) << first;
  EXPECT_LT(dilation_max, 2.0);
}

TEST(TimeParameterize, DenseStraightLineIsNearOptimal) {
  const KinematicLimits l{VectorXd::Constant(3, 2.0), VectorXd::Constant(3, 8.0),
                          VectorXd::Constant(3, 60.0)};
  const VectorXd a = Eigen::Vector3d(0.1, -0.4, 0.3), d = Eigen::Vector3d(0.9, 0.3, -0.2);
  Path path;
  for (int k = 0; k <= 300; ++k) path.push_back(a + d * (k / 300.0));
  TimingOptions o;
  o.kind = PathKind::kDense;
  const absl::StatusOr<TimedTrajectory> t = TimeParameterize(path, l, o);
  ASSERT_TRUE(t.ok()) << t.status();
  const double lb = RestToRestLowerBound(path.front(), path.back(), l);
  EXPECT_LE(t->duration(), lb * 1.002 + 7 * 0.008);
  EXPECT_LT(t->path_deviation, 1e-6);
  EXPECT_EQ(CheckTrajectory(*t, path, l, o, 1e-9), "");
}

TEST(TimeParameterize, DensePathWithASharpCornerStaysOnThePoints) {
  const KinematicLimits l{VectorXd::Constant(2, 2.0), VectorXd::Constant(2, 8.0),
                          VectorXd::Constant(2, 60.0)};
  Path path;
  for (int k = 0; k <= 100; ++k) path.push_back(Eigen::Vector2d(0.003 * k, 0));
  for (int k = 1; k <= 100; ++k) path.push_back(Eigen::Vector2d(0.3, 0.003 * k));
  TimingOptions o;
  o.kind = PathKind::kDense;
  const absl::StatusOr<TimedTrajectory> t = TimeParameterize(path, l, o);
  ASSERT_TRUE(t.ok()) << t.status();
  EXPECT_LE(t->path_deviation, o.dense_tolerance);
  EXPECT_EQ(CheckTrajectory(*t, path, l, o, 1e-9), "");
}

}  // namespace
}  // namespace cell::motion
