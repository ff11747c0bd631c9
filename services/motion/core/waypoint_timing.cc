// kWaypoints: one synchronized S-curve per straight segment, corners blended by superposition
// (time_parameterization.h).

#include <algorithm>
#include <cmath>
#include <limits>

#include "absl/strings/str_cat.h"
#include "services/common/core/status_macros.h"
#include "services/motion/core/superposition.h"
#include "services/motion/core/timing_internal.h"

namespace cell::motion::internal {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

// Rest-to-rest term from `base` along d: the scalar parameter s in [0, 1] moves joint i by
// s d_i, so its limits are min_i V_i / |d_i| etc. and the segment is time-optimal along the line.
Term SegmentTerm(const Eigen::VectorXd& base, const Eigen::VectorXd& d, const KinematicLimits& plan,
                 double h) {
  double vs = kInf, as = kInf, js = kInf;
  for (int i = 0; i < d.size(); ++i) {
    const double ad = std::abs(d[i]);
    if (ad == 0.0) continue;
    vs = std::min(vs, plan.velocity[i] / ad);
    as = std::min(as, plan.acceleration[i] / ad);
    js = std::min(js, plan.jerk[i] / ad);
  }
  Term t;
  t.scurve = QuantizedSCurve(1.0, vs, as, js, h);
  t.direction = d;
  t.base = base;
  t.length = 4 * t.scurve.n_jerk + 2 * t.scurve.n_accel + t.scurve.n_cruise;
  t.ramp_in = t.ramp_out = 2 * t.scurve.n_jerk + t.scurve.n_accel;
  return t;
}

// Synchronized braking from v0 to rest: the scalar ramp goes from velocity 1 to 0, joint i
// follows v0_i times it, so its limits are min_i A_i / |v0_i| and min_i J_i / |v0_i|.
Term BrakingTerm(const Eigen::VectorXd& q0, const Eigen::VectorXd& v0, const KinematicLimits& plan,
                 double h) {
  double ab = kInf, jb = kInf;
  for (int i = 0; i < v0.size(); ++i) {
    const double av = std::abs(v0[i]);
    if (av == 0.0) continue;
    ab = std::min(ab, plan.acceleration[i] / av);
    jb = std::min(jb, plan.jerk[i] / av);
  }
  Term t;
  t.braking = true;
  t.brake = QuantizedBrakingRamp(ab, jb, h);
  t.direction = v0;
  t.base = q0;
  t.length = 2 * t.brake.n_jerk + t.brake.n_accel;
  t.ramp_in = 0;
  t.ramp_out = t.length;
  t.waypoint = 0;
  return t;
}

}  // namespace

KinematicLimits ScaledLimits(const KinematicLimits& limits, double factor) {
  return KinematicLimits{limits.velocity * factor, limits.acceleration * factor,
                         limits.jerk * factor};
}

std::vector<int> DistinctPoints(const std::vector<Eigen::VectorXd>& path) {
  std::vector<int> kept{0};
  const int last = static_cast<int>(path.size()) - 1;
  for (int i = 1; i <= last; ++i) {
    const double step = (path[i] - path[kept.back()]).cwiseAbs().maxCoeff();
    if (step > kDuplicate) {
      kept.push_back(i);
    } else if (i == last && step > 0.0) {
      // The end must be exact: it replaces an interior point it duplicates.
      if (kept.size() > 1)
        kept.back() = i;
      else
        kept.push_back(i);
    }
  }
  return kept;
}

bool Moving(const TimingOptions& options) {
  return options.start_velocity.size() > 0 &&
         options.start_velocity.cwiseAbs().maxCoeff() > kDuplicate;
}

absl::Status CheckSampleCount(int64_t samples, double sample_dt) {
  if (samples <= kMaxSamples) return absl::OkStatus();
  return absl::FailedPreconditionError(
      absl::StrCat("the trajectory would last ", static_cast<double>(samples) * sample_dt,
                   " s: ", samples, " samples at sample_dt = ", sample_dt, " s, more than the ",
                   kMaxSamples, " allowed (raise the limits or sample_dt)"));
}

absl::StatusOr<TimedTrajectory> TimeWaypoints(const std::vector<Eigen::VectorXd>& path,
                                              const KinematicLimits& plan,
                                              const TimingOptions& options, bool blend) {
  const double h = options.sample_dt;
  // Interior points on the straight line between their neighbours (colinear, same direction)
  // are no corners: dropping them lets the segment cruise through.
  std::vector<int> kept;
  for (int k : DistinctPoints(path)) {
    if (kept.size() >= 2 &&
        DistanceToSegment(path[kept.back()], path[kept[kept.size() - 2]], path[k]) <= kDuplicate) {
      kept.pop_back();
    }
    kept.push_back(k);
  }
  std::vector<Eigen::VectorXd> points;
  for (int k : kept) points.push_back(path[k]);

  Superposition motion;
  motion.h = h;
  motion.start = path.front();
  motion.end = path.back();
  Eigen::VectorXd w = path.front();
  const bool moving = Moving(options);
  if (moving) {
    motion.terms.push_back(BrakingTerm(w, options.start_velocity, plan, h));
    w = w + options.start_velocity * motion.terms.back().brake.distance();
  }
  // Targets: every kept point after the first. After braking, either straight on to the next
  // point (blended with the braking), or, without blending at the start, back to the first
  // point along the braking line and then along the polyline.
  const bool return_to_start =
      moving && (!blend || (!options.corner_scale.empty() && options.corner_scale[0] == 0.0));
  std::vector<int> targets;
  if (moving && (return_to_start || kept.size() == 1)) targets.push_back(0);
  for (size_t k = 1; k < kept.size(); ++k) targets.push_back(static_cast<int>(k));
  for (int k : targets) {
    const Eigen::VectorXd d = points[k] - w;
    if (d.cwiseAbs().maxCoeff() == 0.0) continue;
    Term t = SegmentTerm(w, d, plan, h);
    t.waypoint = k;  // index in `points` for now
    motion.terms.push_back(std::move(t));
    w = points[k];
  }

  // Overlaps, corner by corner: the largest that keeps the sum within the limits.
  std::vector<int64_t> overlaps(motion.terms.size(), 0);
  for (size_t k = 1; k < motion.terms.size(); ++k) {
    Term& a = motion.terms[k - 1];
    Term& b = motion.terms[k];
    const int corner = a.braking ? 0 : kept[a.waypoint];
    double scale = blend ? 1.0 : 0.0;
    if (!options.corner_scale.empty()) scale *= options.corner_scale[corner];
    int64_t m = static_cast<int64_t>(
        std::floor(scale * static_cast<double>(std::min(a.ramp_out, b.ramp_in)) + 1e-9));
    while (m > 0 && !OverlapFeasible(a, b, m, h, plan)) --m;
    b.start = a.end() - m;
    overlaps[k] = m;
  }

  CELL_RETURN_IF_ERROR(CheckSampleCount(motion.total() + 1, h));
  TimedTrajectory out;
  // Reports: the braking excursion stays off the polyline until the first segment has ended;
  // a blended corner from the start of the next segment to the end of the previous one.
  for (size_t k = 0; k < motion.terms.size(); ++k) {
    const Term& a = motion.terms[k];
    BlendReport r;
    if (a.braking) {
      const Term& first = k + 1 < motion.terms.size() ? motion.terms[k + 1] : a;
      r.waypoint = 0;
      r.t_begin = 0.0;
      r.t_end = static_cast<double>(first.end()) * h;
      r.overlap = k + 1 < motion.terms.size() ? static_cast<double>(overlaps[k + 1]) * h : 0.0;
      r.deviation = MaxDeviation(motion, r.t_begin, r.t_end, points, 0, 2, plan);
    } else {
      if (k + 1 >= motion.terms.size() || overlaps[k + 1] == 0) continue;
      const Term& b = motion.terms[k + 1];
      r.waypoint = kept[a.waypoint];
      r.t_begin = static_cast<double>(b.start) * h;
      r.t_end = static_cast<double>(a.end()) * h;
      r.overlap = static_cast<double>(overlaps[k + 1]) * h;
      r.deviation =
          MaxDeviation(motion, r.t_begin, r.t_end, points, a.waypoint - 2, a.waypoint + 1, plan);
    }
    out.path_deviation = std::max(out.path_deviation, r.deviation);
    out.blends.push_back(r);
  }

  const int64_t total = motion.total();
  out.t.reserve(total + 1);
  out.q.reserve(total + 1);
  out.qd.reserve(total + 1);
  out.qdd.reserve(total + 1);
  Eigen::VectorXd q, qd, qdd;
  for (int64_t n = 0; n <= total; ++n) {
    const double t = static_cast<double>(n) * h;
    motion.Evaluate(t, &q, &qd, &qdd);
    if (n == 0 && moving) qd = options.start_velocity;  // exactly as given
    out.t.push_back(t);
    out.q.push_back(q);
    out.qd.push_back(qd);
    out.qdd.push_back(qdd);
  }
  return out;
}

}  // namespace cell::motion::internal
