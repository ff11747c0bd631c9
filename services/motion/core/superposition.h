#pragma once
// Internal: a joint motion made of superposed 1-D jerk-limited terms, each a scalar profile
// (rest-to-rest S-curve of distance 1, or the unit braking ramp) times a joint-space direction,
// started at an integer multiple of the sample period h:
//   q(t) = q_0 + sum_k f_k(t - start_k h) d_k.
// Every term's jerk switches on the h grid, so q(t) is a cubic on every grid interval.
// Thread safety: plain values.

#include <cstdint>
#include <vector>

#include "Eigen/Core"
#include "services/motion/core/lower_bound.h"
#include "services/motion/core/s_curve.h"

namespace cell::motion::internal {

struct Term {
  bool braking = false;  ///< true: BrakingRamp (starts at velocity d); false: SCurve of distance 1
  SCurve scurve;
  BrakingRamp brake;
  Eigen::VectorXd direction;  ///< segment: end - base; braking: the start velocity
  Eigen::VectorXd base;       ///< position when every earlier term has finished
  int64_t start = 0;          ///< in sample periods
  int64_t length = 0;         ///< in sample periods
  int64_t ramp_in = 0;        ///< acceleration phase, in sample periods (0 for braking)
  int64_t ramp_out = 0;       ///< deceleration phase, in sample periods
  int waypoint = 0;           ///< index in the given path where this term ends (or starts: braking)

  int64_t end() const { return start + length; }
  /// Scalar profile at local time tau (s).
  MotionState Evaluate(double tau) const {
    return braking ? brake.Evaluate(tau) : scurve.Evaluate(tau);
  }
};

struct Superposition {
  double h = 0.008;
  std::vector<Term> terms;  ///< ordered by start; only neighbours overlap
  Eigen::VectorXd start;    ///< q_0
  Eigen::VectorXd end;      ///< final rest position

  int64_t total() const { return terms.empty() ? 0 : terms.back().end(); }
  /// Exact q, qd, qdd (and qddd if non-null) at time t (s), clamped to [0, total h].
  void Evaluate(double t, Eigen::VectorXd* q, Eigen::VectorXd* qd, Eigen::VectorXd* qdd,
                Eigen::VectorXd* qddd = nullptr) const;
};

/// True when terms a and b overlapping by `overlap` periods (b starts `overlap` periods before
/// a ends) keep every joint within `limits`: exact on the grid (jerk is constant on every
/// interval, acceleration linear, velocity quadratic with its vertex checked).
bool OverlapFeasible(const Term& a, const Term& b, int64_t overlap, double h,
                     const KinematicLimits& limits);

/// Upper bound of the joint-space distance of q(t), t in [t_begin, t_end], to the polyline
/// through `points` (segments first_segment .. last_segment): samples every h / 16, refined by
/// bisection until the Lipschitz bound between samples is within 1e-6 rad of the largest one.
double MaxDeviation(const Superposition& motion, double t_begin, double t_end,
                    const std::vector<Eigen::VectorXd>& points, int first_segment, int last_segment,
                    const KinematicLimits& limits);

/// Joint-space distance of x to the segment [a, b].
double DistanceToSegment(const Eigen::VectorXd& x, const Eigen::VectorXd& a,
                         const Eigen::VectorXd& b);

}  // namespace cell::motion::internal
