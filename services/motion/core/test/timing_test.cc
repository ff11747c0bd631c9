// TimeParameterize (kWaypoints) on thousands of random paths (fixed seeds), the known failure
// cases, blends, start velocities and malformed inputs, checked by timing_test_util.h.

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>
#include <string>
#include <vector>

#include "services/motion/core/lower_bound.h"
#include "services/motion/core/test/timing_test_util.h"
#include "services/motion/core/time_parameterization.h"
#include "services/motion/core/timing_internal.h"

namespace cell::motion {
namespace {

using Eigen::VectorXd;
using timing_test::CheckTrajectory;
using timing_test::DistanceToPolyline;
using timing_test::Int;
using timing_test::LogUniform;
using timing_test::Path;
using timing_test::RandomLimits;
using timing_test::Uniform;

// Random waypoint path mixing the known failure cases.
Path RandomPath(std::mt19937_64& rng, int n) {
  Path p{VectorXd::NullaryExpr(n, [&]() { return Uniform(rng, -2, 2); })};
  const int points = Int(rng, 1, 6);
  VectorXd dir = VectorXd::NullaryExpr(n, [&]() { return Uniform(rng, -1, 1); });
  for (int k = 1; k < points; ++k) {
    const VectorXd& last = p.back();
    VectorXd next;
    switch (Int(rng, 0, 7)) {
      case 0:  // duplicate
        next = last;
        break;
      case 1:  // colinear continuation
        next = last + dir * Uniform(rng, 0.05, 1);
        break;
      case 2:  // very short segment
        next = last + VectorXd::NullaryExpr(n, [&]() { return Uniform(rng, -1, 1); }) *
                          std::pow(10.0, Uniform(rng, -9, -4));
        break;
      case 3:  // 180° reversal
        next = last - dir * Uniform(rng, 0.05, 1);
        break;
      case 4: {  // one joint only
        next = last;
        next[Int(rng, 0, n - 1)] += Uniform(rng, -2, 2);
        break;
      }
      default:  // free-space jump
        next = last + VectorXd::NullaryExpr(n, [&]() { return Uniform(rng, -1.5, 1.5); });
    }
    if ((next - last).norm() > 0) dir = next - last;
    p.push_back(next);
  }
  return p;
}

TEST(TimeParameterize, RespectsLimitsOnRandomPaths) {
  std::mt19937_64 rng(2024);
  const int cases = 5000;
  int failures = 0;
  std::string first_failures;
  int blended = 0, moving = 0;
  for (int c = 0; c < cases; ++c) {
    const int n = Int(rng, 1, 8);
    const KinematicLimits l = RandomLimits(rng, n);
    const Path path = RandomPath(rng, n);
    TimingOptions o;
    const int dt_kind = Int(rng, 0, 9);
    o.sample_dt = dt_kind == 0 ? 0.001 : dt_kind == 1 ? 0.02 : 0.008;
    o.blend = Int(rng, 0, 4) != 0;
    if (Int(rng, 0, 3) == 0) {
      o.start_velocity = VectorXd::NullaryExpr(n, [&]() { return Uniform(rng, -1, 1); });
      o.start_velocity = o.start_velocity.cwiseProduct(l.velocity);
      if (Int(rng, 0, 3) == 0) o.start_velocity[0] = l.velocity[0];  // at the limit
      ++moving;
    }
    if (Int(rng, 0, 5) == 0) {
      o.corner_scale.resize(path.size());
      for (double& s : o.corner_scale) s = Int(rng, 0, 2) == 0 ? 0.0 : Uniform(rng, 0, 1);
    }
    const absl::StatusOr<TimedTrajectory> traj = TimeParameterize(path, l, o);
    std::string problem;
    if (!traj.ok()) {
      problem = std::string(traj.status().message());
    } else {
      problem = CheckTrajectory(*traj, path, l, o, 1e-12);
      if (o.start_velocity.size() == 0) {
        const double lb = RestToRestLowerBound(path.front(), path.back(), l);
        if (traj->duration() < lb * (1 - 1e-9)) problem += "duration below the lower bound; ";
        if (!o.blend && !traj->blends.empty()) problem += "blend reported with blending off; ";
      }
      if (!traj->blends.empty()) ++blended;
      // The result is the first attempt, not the safety net (no blending, lower limits).
      const absl::StatusOr<TimedTrajectory> first = internal::TimeWaypoints(
          path, internal::ScaledLimits(l, 1 - internal::kLimitMargin), o, o.blend);
      if (!first.ok() || first->t.size() != traj->t.size() ||
          first->blends.size() != traj->blends.size()) {
        problem += "the safety net was needed (" +
                   (first.ok() ? std::string(CheckInterpolatedLimits(*first, l).message())
                               : first.status().ToString()) +
                   "); ";
      }
    }
    if (!problem.empty()) {
      if (++failures <= 5) first_failures += "case " + std::to_string(c) + ": " + problem + "\n";
    }
  }
  EXPECT_EQ(failures, 0) << first_failures;
  // The generator exercises what it should.
  EXPECT_GT(blended, cases / 4);
  EXPECT_GT(moving, cases / 6);
}

// The known failure cases one by one, each through the same independent check.
TEST(TimeParameterize, KnownFailureCases) {
  const int n = 3;
  const KinematicLimits l{Eigen::Vector3d(2.0, 2.5, 3.0), Eigen::Vector3d(8, 10, 15),
                          Eigen::Vector3d(60, 80, 150)};
  const VectorXd a = Eigen::Vector3d(0.2, -0.4, 1.0), d = Eigen::Vector3d(0.7, -0.3, 0.5);
  std::vector<std::pair<std::string, Path>> cases = {
      {"single point", {a}},
      {"duplicates", {a, a, a + d, a + d, a + 2 * d, a + 2 * d}},
      {"colinear", {a, a + 0.25 * d, a + 0.5 * d, a + d}},
      {"reversal", {a, a + d, a, a + d}},
      {"one joint", {a, a + Eigen::Vector3d(0, 1.2, 0), a + Eigen::Vector3d(0, 1.2, -0.8)}}};
  for (double len : {1e-9, 1e-7, 1e-6, 1e-5, 1e-4}) {
    cases.push_back({"short " + std::to_string(len), {a, a + d * len, a + d * 2 * len}});
    cases.push_back({"short corner " + std::to_string(len),
                     {a, a + d, a + d + Eigen::Vector3d(len, -len, 0), a + 2 * d}});
  }
  for (const auto& [name, path] : cases) {
    for (int variant = 0; variant < 4; ++variant) {
      TimingOptions o;
      o.blend = variant != 1;
      if (variant >= 2) o.start_velocity = Eigen::Vector3d(1.9, -2.5, 0.3) * (variant - 1) / 2;
      const absl::StatusOr<TimedTrajectory> t = TimeParameterize(path, l, o);
      ASSERT_TRUE(t.ok()) << name << ": " << t.status();
      EXPECT_EQ(CheckTrajectory(*t, path, l, o, 1e-12), "") << name << " variant " << variant;
    }
  }
  // Huge and tiny limit ratios, on one path.
  const Path path{a, a + d, a + d + Eigen::Vector3d(-0.5, 0.9, 0.1)};
  for (const KinematicLimits& r :
       {KinematicLimits{VectorXd::Constant(n, 0.05), VectorXd::Constant(n, 100),
                        VectorXd::Constant(n, 1e5)},
        KinematicLimits{VectorXd::Constant(n, 50), VectorXd::Constant(n, 0.05),
                        VectorXd::Constant(n, 1e4)},
        KinematicLimits{VectorXd::Constant(n, 50), VectorXd::Constant(n, 500),
                        VectorXd::Constant(n, 0.05)},
        KinematicLimits{Eigen::Vector3d(0.01, 100, 1), Eigen::Vector3d(1e3, 0.01, 10),
                        Eigen::Vector3d(1, 1e5, 0.1)}}) {
    const absl::StatusOr<TimedTrajectory> t = TimeParameterize(path, r);
    ASSERT_TRUE(t.ok()) << t.status();
    EXPECT_EQ(CheckTrajectory(*t, path, r, TimingOptions{}, 1e-12), "");
  }
  // A start velocity below 1e-12 rad/s is rest.
  TimingOptions o;
  o.start_velocity = Eigen::Vector3d(1e-13, 0, 0);
  const absl::StatusOr<TimedTrajectory> t = TimeParameterize(path, l, o);
  ASSERT_TRUE(t.ok());
  EXPECT_EQ(t->duration(), TimeParameterize(path, l)->duration());
  // Limits so low that the trajectory would take days: refused, not a huge allocation.
  const KinematicLimits slow{VectorXd::Constant(n, 1e-6), VectorXd::Constant(n, 1.0),
                             VectorXd::Constant(n, 1.0)};
  const absl::StatusOr<TimedTrajectory> days = TimeParameterize(path, slow);
  EXPECT_EQ(days.status().code(), absl::StatusCode::kFailedPrecondition);
  EXPECT_NE(days.status().message().find("samples"), std::string::npos) << days.status();
}

TEST(TimeParameterize, SinglePointAndDuplicates) {
  const KinematicLimits l{VectorXd::Constant(2, 1.0), VectorXd::Constant(2, 2.0),
                          VectorXd::Constant(2, 10.0)};
  const VectorXd a(Eigen::Vector2d(0.3, -0.2));
  absl::StatusOr<TimedTrajectory> t = TimeParameterize({a}, l);
  ASSERT_TRUE(t.ok()) << t.status();
  ASSERT_EQ(t->t.size(), 1u);
  EXPECT_EQ(t->duration(), 0.0);
  EXPECT_EQ(t->q[0], a);
  t = TimeParameterize({a, a, a}, l);
  ASSERT_TRUE(t.ok());
  EXPECT_EQ(t->t.size(), 1u);
  const VectorXd b(Eigen::Vector2d(1.3, 0.5));
  const absl::StatusOr<TimedTrajectory> once = TimeParameterize({a, b}, l);
  const absl::StatusOr<TimedTrajectory> dup = TimeParameterize({a, a, b, b, b}, l);
  ASSERT_TRUE(once.ok() && dup.ok());
  EXPECT_EQ(once->t.size(), dup->t.size());
  EXPECT_EQ(dup->q.back(), b);
}

TEST(TimeParameterize, SingleSegmentCloseToTheLowerBound) {
  std::mt19937_64 rng(7);
  double excess_sum = 0;
  const int cases = 500;
  for (int c = 0; c < cases; ++c) {
    const int n = Int(rng, 1, 7);
    KinematicLimits l = RandomLimits(rng, n);
    const Path path = RandomPath(rng, n);
    VectorXd goal = path.front() + VectorXd::NullaryExpr(n, [&]() { return Uniform(rng, -2, 2); });
    // Joint 0 dominates velocity, acceleration and jerk: the synchronized straight line is
    // the per-joint optimum, so only the quantization to the 8 ms grid separates the two.
    goal[0] = path.front()[0] + 3.0;
    for (int i = 1; i < n; ++i) {
      const double r = std::abs(goal[i] - path.front()[i]) / 3.0 * 1.01;
      l.velocity[i] = std::max(l.velocity[i], l.velocity[0] * r);
      l.acceleration[i] = std::max(l.acceleration[i], l.acceleration[0] * r);
      l.jerk[i] = std::max(l.jerk[i], l.jerk[0] * r);
    }
    const absl::StatusOr<TimedTrajectory> t = TimeParameterize({path.front(), goal}, l);
    ASSERT_TRUE(t.ok()) << t.status();
    const double lb = RestToRestLowerBound(path.front(), goal, l);
    EXPECT_GE(t->duration(), lb);
    EXPECT_LE(t->duration(), lb * (1 + 2e-6) + 7 * 0.008) << c;  // <= 7 quanta
    excess_sum += (t->duration() - lb) / 0.008;
  }
  EXPECT_LT(excess_sum / cases, 3.0);  // on average a few periods
}

TEST(TimeParameterize, BlendingShortensCornersAndCornerScaleShrinksThem) {
  const KinematicLimits l{VectorXd::Constant(3, 2.0), VectorXd::Constant(3, 8.0),
                          VectorXd::Constant(3, 60.0)};
  const Path path{Eigen::Vector3d(0, 0, 0), Eigen::Vector3d(1, 0, 0), Eigen::Vector3d(1, 1, 0.2)};
  TimingOptions o;
  const absl::StatusOr<TimedTrajectory> full = TimeParameterize(path, l, o);
  o.blend = false;
  const absl::StatusOr<TimedTrajectory> stop = TimeParameterize(path, l, o);
  o.blend = true;
  o.corner_scale = {1.0, 0.3, 1.0};
  const absl::StatusOr<TimedTrajectory> small = TimeParameterize(path, l, o);
  o.corner_scale = {1.0, 0.0, 1.0};
  const absl::StatusOr<TimedTrajectory> zero = TimeParameterize(path, l, o);
  ASSERT_TRUE(full.ok() && stop.ok() && small.ok() && zero.ok());
  ASSERT_EQ(full->blends.size(), 1u);
  EXPECT_EQ(full->blends[0].waypoint, 1);
  EXPECT_GT(full->blends[0].deviation, 1e-3);
  EXPECT_LT(full->duration(), stop->duration() - 0.1);
  ASSERT_EQ(small->blends.size(), 1u);
  EXPECT_LT(small->blends[0].deviation, full->blends[0].deviation);
  EXPECT_LT(small->blends[0].overlap, full->blends[0].overlap);
  EXPECT_LT(small->duration(), stop->duration());
  EXPECT_TRUE(zero->blends.empty());
  EXPECT_EQ(zero->duration(), stop->duration());
  EXPECT_EQ(stop->path_deviation, 0.0);
  for (const auto* t : {&*full, &*small, &*zero}) {
    EXPECT_EQ(CheckTrajectory(*t, path, l, o, 1e-12), "");
  }
}

TEST(TimeParameterize, ColinearWaypointsMergeAndReversalsStayOnTheLine) {
  const KinematicLimits l{VectorXd::Constant(2, 2.0), VectorXd::Constant(2, 8.0),
                          VectorXd::Constant(2, 60.0)};
  const VectorXd a = Eigen::Vector2d(0, 0), d = Eigen::Vector2d(0.3, 0.1);
  const Path colinear{a, a + d, a + 2 * d, a + 3 * d, a + 4 * d};
  const absl::StatusOr<TimedTrajectory> merged = TimeParameterize(colinear, l);
  const absl::StatusOr<TimedTrajectory> straight = TimeParameterize({a, a + 4 * d}, l);
  ASSERT_TRUE(merged.ok() && straight.ok());
  EXPECT_EQ(merged->duration(), straight->duration());  // colinear points are no corners
  EXPECT_TRUE(merged->blends.empty());
  TimingOptions o;
  EXPECT_EQ(CheckTrajectory(*merged, colinear, l, o, 1e-12), "");
  // Nearly colinear (a 1 mrad kink at every point): blended, close to the straight line.
  const VectorXd kink = Eigen::Vector2d(-0.0001, 0.0003);
  const Path nearly{a, a + d + kink, a + 2 * d, a + 3 * d + kink, a + 4 * d};
  const absl::StatusOr<TimedTrajectory> blended = TimeParameterize(nearly, l);
  ASSERT_TRUE(blended.ok());
  EXPECT_EQ(CheckTrajectory(*blended, nearly, l, o, 1e-12), "");
  EXPECT_LT(blended->duration(), straight->duration() * 1.4);
  EXPECT_LT(blended->path_deviation, 1e-3);
  const Path reversal{a, a + d, a};
  const absl::StatusOr<TimedTrajectory> back = TimeParameterize(reversal, l);
  ASSERT_TRUE(back.ok());
  EXPECT_EQ(CheckTrajectory(*back, reversal, l, o, 1e-12), "");
  for (const VectorXd& q : back->q) EXPECT_LT(DistanceToPolyline(q, {a, a + d}), 1e-12);
}

TEST(TimeParameterize, StartVelocityBrakesAndBlends) {
  const KinematicLimits l{VectorXd::Constant(2, 2.0), VectorXd::Constant(2, 8.0),
                          VectorXd::Constant(2, 60.0)};
  const Path path{Eigen::Vector2d(0, 0), Eigen::Vector2d(1.5, 0)};
  TimingOptions o;
  o.start_velocity = Eigen::Vector2d(1.5, 0.0);  // already moving along the path
  const absl::StatusOr<TimedTrajectory> along = TimeParameterize(path, l, o);
  o.start_velocity = Eigen::Vector2d(-1.5, 1.0);  // moving away
  const absl::StatusOr<TimedTrajectory> away = TimeParameterize(path, l, o);
  o.start_velocity = Eigen::Vector2d(0.5, 2.0);
  const absl::StatusOr<TimedTrajectory> single = TimeParameterize({path.front()}, l, o);
  const absl::StatusOr<TimedTrajectory> rest = TimeParameterize(path, l);
  ASSERT_TRUE(along.ok() && away.ok() && single.ok() && rest.ok());
  EXPECT_LT(along->duration(), rest->duration());
  EXPECT_GT(away->duration(), rest->duration());
  ASSERT_FALSE(away->blends.empty());
  EXPECT_EQ(away->blends[0].waypoint, 0);
  EXPECT_GT(away->blends[0].deviation, 0.05);
  EXPECT_EQ(CheckTrajectory(*single, {path.front()}, l, o, 1e-12), "");
  EXPECT_EQ(single->q.back(), path.front());
  // corner_scale[0] = 0: brake, come back along the braking line, then the polyline exactly.
  const Path corner{path.front(), path.back(), Eigen::Vector2d(1.5, 1.0)};
  o.start_velocity = Eigen::Vector2d(-1.0, 1.5);
  o.corner_scale = {0.0, 1.0, 1.0};
  const absl::StatusOr<TimedTrajectory> back = TimeParameterize(corner, l, o);
  ASSERT_TRUE(back.ok()) << back.status();
  EXPECT_EQ(CheckTrajectory(*back, corner, l, o, 1e-12), "");
  const Path braking_line{path.front(), path.front() + o.start_velocity * 10.0};
  ASSERT_EQ(back->blends.size(), 2u);  // the start, and the blended corner at waypoint 1
  EXPECT_EQ(back->blends[0].overlap, 0.0);
  EXPECT_EQ(back->blends[1].waypoint, 1);
  for (size_t k = 0; k < back->t.size(); ++k) {
    if (back->t[k] >= back->blends[1].t_begin && back->t[k] <= back->blends[1].t_end) continue;
    const VectorXd& q = back->q[k];
    EXPECT_LT(std::min(DistanceToPolyline(q, braking_line), DistanceToPolyline(q, corner)), 1e-12);
  }
}

TEST(TimeParameterize, InvalidArguments) {
  const KinematicLimits l{VectorXd::Constant(2, 1.0), VectorXd::Constant(2, 2.0),
                          VectorXd::Constant(2, 10.0)};
  const VectorXd a = Eigen::Vector2d(0, 0), b = Eigen::Vector2d(1, 1);
  auto expect = [](const absl::StatusOr<TimedTrajectory>& r, const std::string& fragment) {
    EXPECT_EQ(r.status().code(), absl::StatusCode::kInvalidArgument) << r.status();
    EXPECT_NE(r.status().message().find(fragment), std::string::npos) << r.status();
  };
  expect(TimeParameterize({}, l), "path is empty");
  expect(TimeParameterize({a, Eigen::Vector3d(1, 1, 1)}, l), "path[1] has 3 joint values");
  expect(TimeParameterize({a, Eigen::Vector2d(1, NAN)}, l), "path[1][1] = nan");
  KinematicLimits bad = l;
  bad.jerk[1] = 0;
  expect(TimeParameterize({a, b}, bad), "limits.jerk[1] = 0");
  bad = l;
  bad.velocity[0] = -1;
  expect(TimeParameterize({a, b}, bad), "limits.velocity[0] = -1");
  bad = l;
  bad.acceleration = VectorXd::Constant(3, 1.0);
  expect(TimeParameterize({a, b}, bad), "limits.acceleration has 3 entries");
  bad = l;
  bad.acceleration[0] = INFINITY;
  expect(TimeParameterize({a, b}, bad), "limits.acceleration[0] = inf");
  TimingOptions o;
  o.start_velocity = Eigen::Vector2d(1.5, 0);
  expect(TimeParameterize({a, b}, l, o), "start_velocity[0] = 1.5 exceeds the velocity limit 1");
  o.start_velocity = Eigen::Vector3d(0, 0, 0);
  expect(TimeParameterize({a, b}, l, o), "start_velocity has 3 values");
  o.start_velocity = Eigen::Vector2d(0, NAN);
  expect(TimeParameterize({a, b}, l, o), "start_velocity[1] = nan");
  o = TimingOptions{};
  o.sample_dt = 0;
  expect(TimeParameterize({a, b}, l, o), "sample_dt = 0");
  o = TimingOptions{};
  o.corner_scale = {1.0};
  expect(TimeParameterize({a, b}, l, o), "corner_scale has 1 values");
  o.corner_scale = {1.0, 1.5};
  expect(TimeParameterize({a, b}, l, o), "corner_scale[1] = 1.5");
  o = TimingOptions{};
  o.dense_tolerance = 0;
  expect(TimeParameterize({a, b}, l, o), "dense_tolerance = 0");
}

}  // namespace
}  // namespace cell::motion
