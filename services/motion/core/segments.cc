// Building blocks of every plan: free-space and Cartesian segments, each time-parameterized
// and validated against the exact geometry before it joins a plan.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <limits>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "services/motion/core/free_space_planner.h"
#include "services/motion/core/lower_bound.h"
#include "services/motion/core/planner_impl.h"
#include "services/motion/core/trajectory_validation.h"

namespace cell::motion::internal {
namespace {

void Fail(Plan* plan, Outcome outcome, const std::string& segment, const std::string& reason) {
  plan->outcome = outcome;
  plan->failed_segment = segment;
  plan->reason = segment.empty() ? reason : segment + ": " + reason;
}

}  // namespace

Eigen::VectorXd PlanEnd(const Problem& problem, const Plan& plan, const Eigen::VectorXd& q) {
  Eigen::VectorXd out = q;
  for (auto it = plan.segments.rbegin(); it != plan.segments.rend(); ++it) {
    if (it->trajectory.q.empty()) continue;
    const Eigen::VectorXd& end = it->trajectory.q.back();
    for (size_t i = 0; i < problem.group.size(); ++i) out[problem.group[i]] = end[i];
    break;
  }
  return out;
}

void FinishPlan(const Problem& problem, Plan* plan) {
  plan->planning_time_s = Since(problem.t0);
  if (plan->outcome != Outcome::kSuccess) {
    plan->segments.clear();
    return;
  }
  plan->duration_s = 0;
  plan->lower_bound_s = 0;
  double clearance = std::numeric_limits<double>::infinity();
  for (const Segment& s : plan->segments) {
    plan->duration_s += s.duration_s;
    plan->lower_bound_s += s.lower_bound_s;
    clearance = std::min(clearance, s.min_clearance);
  }
  plan->min_clearance = std::isfinite(clearance) ? clearance : 0.0;
}

bool MakeSegment(const MotionPlanner::Impl& impl, const Problem& problem,
                 const Eigen::VectorXd& q_template, const std::vector<Eigen::VectorXd>& path,
                 PathKind kind, const std::string& name, SegmentKind segment_kind, Plan* plan,
                 Segment* segment) {
  StateChecker exact = ExactChecker(impl, problem, q_template);
  TimingOptions options;
  options.kind = kind;
  options.sample_dt = impl.config.sample_dt;
  const bool moving_start = plan->segments.empty() && problem.v_start.norm() > 0;
  if (moving_start) options.start_velocity = problem.v_start;
  // Blended corners first; a blend whose motion collides is halved (at that corner only) and
  // after a few tries every corner stops at its waypoint, which follows the validated polyline.
  const bool can_blend =
      !problem.skip_smoothing && kind == PathKind::kWaypoints && (path.size() >= 3 || moving_start);
  options.blend = can_blend;
  options.corner_scale.assign(path.size(), 1.0);
  constexpr int kAttempts = 6;
  for (int attempt = 0; attempt < kAttempts; ++attempt) {
    const bool last = attempt + 1 == kAttempts || !options.blend;
    const auto tt = Clock::now();
    auto timed = TimeParameterize(path, problem.limits, options);
    if (timed.ok() && kind == PathKind::kDense) {
      // A dense path the smooth fit cannot follow within 0.1 mrad (an IK step with a kink) is
      // timed point by point, far slower: allow the fit 1 and then 3 mrad, still validated.
      const double bound = RestToRestLowerBound(path.front(), path.back(), problem.limits);
      for (double tolerance : {1e-3, 3e-3}) {
        if (timed->duration() <= 1.5 * bound) break;
        TimingOptions looser = options;
        looser.dense_tolerance = tolerance;
        auto retimed = TimeParameterize(path, problem.limits, looser);
        if (retimed.ok() && retimed->duration() < timed->duration()) timed = std::move(retimed);
      }
    }
    plan->timing.timing_s += Since(tt);
    if (!timed.ok()) {
      Fail(plan, Outcome::kTimeParameterizationFailed, name, std::string(timed.status().message()));
      return false;
    }
    // A path that touches a joint limit can overshoot it by a fraction of a milliradian
    // between the polyline's points (blends, the dense fit); the robot refuses any point
    // outside its limits, so the samples are held at the limit (then validated as sent).
    for (Eigen::VectorXd& q : timed->q) {
      for (int k = 0; k < q.size(); ++k) {
        const int j = problem.group[k];
        q[k] = std::clamp(q[k], impl.kinematics->lower()[j], impl.kinematics->upper()[j]);
      }
    }
    const auto tv = Clock::now();
    PiecewiseTrajectory piecewise(*timed);
    TrajectoryCheck check = CheckTrajectoryCollisions(exact, piecewise, problem.validation_step);
    plan->timing.validate_s += Since(tv);
    if (!check.free) {
      if (!last) {
        bool in_blend = false;
        for (const BlendReport& b : timed->blends) {
          if (check.time_s >= b.t_begin - 1e-9 && check.time_s <= b.t_end + 1e-9) {
            options.corner_scale[b.waypoint] *= 0.4;
            in_blend = true;
          }
        }
        // Outside every blend the polyline itself collides (cannot happen for a validated
        // path); with a moving start stop blending, else stop at every corner.
        if (!in_blend || attempt + 2 == kAttempts) {
          if (moving_start) {
            options.corner_scale.assign(path.size(), 0.0);
          } else {
            options.blend = false;
          }
        }
        continue;
      }
      plan->contact = check.contact;
      Fail(plan, Outcome::kValidationFailed, name,
           absl::StrFormat("the trajectory collides at t = %.3f s: %s", check.time_s,
                           DescribeContact(check.contact)));
      return false;
    }
    segment->name = name;
    segment->kind = segment_kind;
    segment->joint_names = problem.group_names;
    segment->trajectory = std::move(*timed);
    segment->duration_s = segment->trajectory.duration();
    segment->lower_bound_s = RestToRestLowerBound(path.front(), path.back(), problem.limits);
    // Clearance report at up to 16 states along the segment (exact distance queries are slow).
    const auto tc = Clock::now();
    const int samples = std::min<int>(16, static_cast<int>(segment->trajectory.q.size()));
    std::vector<Eigen::Isometry3d> poses;
    for (int s = 0; s < samples; ++s) {
      const size_t i = samples > 1 ? s * (segment->trajectory.q.size() - 1) / (samples - 1) : 0;
      impl.kinematics->LinkPoses(exact.Full(segment->trajectory.q[i]), &poses);
      segment->min_clearance =
          std::min(segment->min_clearance, problem.checker->MinClearance(poses, nullptr));
    }
    plan->timing.validate_s += Since(tc);
    return true;
  }
  return false;
}

bool PlanFreeSegment(const MotionPlanner::Impl& impl, const Problem& problem,
                     const Eigen::VectorXd& q_from_full, const Eigen::VectorXd& goal_group,
                     const std::string& name, Plan* plan, double budget_s,
                     const Eigen::VectorXd* via_group) {
  StateChecker exact = ExactChecker(impl, problem, q_from_full);
  Contact contact;
  const Eigen::VectorXd start = exact.GroupOf(q_from_full);
  if (!exact.IsFree(start, &contact)) {
    // A shallow touch of an obstacle (a stop against the bin): out of it first, then on.
    if (const std::optional<Eigen::VectorXd> out =
            EscapeStart(impl, problem, q_from_full, contact, name, plan)) {
      return PlanFreeSegment(impl, problem, *out, goal_group, name, plan, budget_s, via_group);
    }
    plan->contact = contact;
    Fail(plan, Outcome::kStartInCollision, name,
         "start state in collision: " + DescribeContact(contact));
    return false;
  }
  if (!exact.IsFree(goal_group, &contact)) {
    plan->contact = contact;
    Fail(plan, Outcome::kGoalInCollision, name,
         "goal state in collision: " + DescribeContact(contact));
    return false;
  }
  StateChecker search = SearchChecker(impl, problem, q_from_full);
  FreeSpaceRequest request;
  request.start = start;
  request.goal = goal_group;
  const Kinematics& k = *impl.kinematics;
  request.lower.resize(start.size());
  request.upper.resize(start.size());
  for (size_t i = 0; i < problem.group.size(); ++i) {
    const int qi = problem.group[i];
    request.lower[i] = std::isfinite(k.lower()[qi]) ? k.lower()[qi] : -M_PI;
    request.upper[i] = std::isfinite(k.upper()[qi]) ? k.upper()[qi] : M_PI;
  }
  request.planner = problem.planner;
  request.timeout_s = std::max(1e-3, problem.timeout_s - Since(problem.t0));
  if (budget_s > 0) request.timeout_s = std::min(request.timeout_s, budget_s);
  request.seed = problem.seed;
  request.validation_step = problem.validation_step;
  request.stop = problem.stop;
  request.inv_velocity = problem.limits.velocity.cwiseInverse();
  // The padded search checker may reject the unpadded start or goal: then search unpadded.
  const bool padded_ok = search.IsFree(start) && search.IsFree(goal_group);
  StateChecker& searcher = padded_ok ? search : exact;
  FreeSpaceResult result;
  bool via_used = false;
  if (via_group != nullptr && searcher.IsFree(*via_group) &&
      searcher.MotionFree(*via_group, goal_group, problem.validation_step, true) &&
      exact.MotionFree(*via_group, goal_group, problem.validation_step, true)) {
    FreeSpaceRequest to_via = request;
    to_via.goal = *via_group;
    result = PlanFreeSpace(searcher, exact, to_via);
    if (result.status == FreeSpaceResult::Status::kSolved) {
      via_used = true;
      result.path.push_back(goal_group);
      const auto ts = Clock::now();
      ShortcutOptions shortcut;
      shortcut.seed = request.seed;
      shortcut.inv_velocity = request.inv_velocity;
      std::vector<Eigen::VectorXd> shorter =
          ShortcutPath(searcher, result.path, problem.validation_step, shortcut, request.stop);
      bool ok = true;
      for (size_t i = 0; ok && i + 1 < shorter.size(); ++i) {
        ok = exact.MotionFree(shorter[i], shorter[i + 1], problem.validation_step, true);
      }
      if (ok) result.path = std::move(shorter);
      result.simplify_s += Since(ts);
    } else if (result.status != FreeSpaceResult::Status::kNoPath) {
      via_used = true;  // out of time or stopped: report it
    }
  }
  if (!via_used) {
    request.timeout_s =
        std::max(1e-3, std::min(request.timeout_s, problem.timeout_s - Since(problem.t0)));
    const double search_s = result.search_s, simplify_s = result.simplify_s;
    result = PlanFreeSpace(searcher, exact, request);
    result.search_s += search_s;
    result.simplify_s += simplify_s;
  }
  plan->timing.search_s += result.search_s;
  plan->timing.simplify_s += result.simplify_s;
  plan->timing.validate_s += result.validate_s;
  switch (result.status) {
    case FreeSpaceResult::Status::kSolved:
      break;
    case FreeSpaceResult::Status::kTimeout:
    case FreeSpaceResult::Status::kStopped:
      Fail(plan, Outcome::kTimeout, name, result.reason);
      return false;
    case FreeSpaceResult::Status::kNoPath:
      Fail(plan, Outcome::kNoPath, name, result.reason);
      return false;
  }
  // Path quality: a few more searches with other seeds when the path has corners, keeping the
  // one with the shortest time-parameterized duration (MotionPlannerConfig::path_restarts).
  if (impl.config.path_restarts > 0 && result.path.size() > 2) {
    auto duration = [&](const std::vector<Eigen::VectorXd>& path) {
      TimingOptions t;
      t.sample_dt = impl.config.sample_dt;
      auto timed = TimeParameterize(path, problem.limits, t);
      return timed.ok() ? timed->duration() : std::numeric_limits<double>::infinity();
    };
    double best = duration(result.path);
    // Each extra search may take a few times what the first one took (a hard first search
    // is not repeated at full length), and all of them half of the request's budget at most.
    const double first_s = result.search_s + result.simplify_s;
    for (int r = 1; r <= impl.config.path_restarts; ++r) {
      if ((problem.stop && problem.stop()) || Since(problem.t0) > 0.5 * problem.timeout_s) break;
      FreeSpaceRequest again = request;
      again.seed = request.seed + static_cast<uint64_t>(r) * 7919;
      again.try_direct = false;
      again.timeout_s =
          std::max(1e-3, std::min({request.timeout_s, 0.5 * problem.timeout_s - Since(problem.t0),
                                   3.0 * first_s + 0.02}));
      FreeSpaceResult other = PlanFreeSpace(searcher, exact, again);
      result.search_s += other.search_s;
      result.simplify_s += other.simplify_s;
      result.validate_s += other.validate_s;
      if (other.status != FreeSpaceResult::Status::kSolved) continue;
      const double d = duration(other.path);
      if (d < best) {
        best = d;
        result.path = std::move(other.path);
      }
    }
  }
  plan->free_path = result.path;
  Segment segment;
  if (!MakeSegment(impl, problem, q_from_full, result.path, PathKind::kWaypoints, name,
                   SegmentKind::kFree, plan, &segment)) {
    return false;
  }
  plan->segments.push_back(std::move(segment));
  return true;
}

std::optional<Eigen::VectorXd> RetreatVia(const MotionPlanner::Impl& impl, const Problem& problem,
                                          const Eigen::VectorXd& q_full, int tip,
                                          const Eigen::Vector3d& dir, double distance) {
  Eigen::Isometry3d X = impl.kinematics->LinkPose(q_full, tip);
  X.translation() += dir.normalized() * distance;
  IkOptions options;
  options.restarts = 0;
  options.max_solutions = 1;
  auto solutions = SolveIk(*impl.kinematics, problem.group, tip, X, q_full, options);
  if (solutions.empty()) return std::nullopt;
  Eigen::VectorXd g(problem.group.size());
  for (size_t i = 0; i < problem.group.size(); ++i) g[i] = solutions.front().q[problem.group[i]];
  return g;
}

std::vector<Eigen::VectorXd> IkCandidates(const MotionPlanner::Impl& impl, const Problem& problem,
                                          const Eigen::VectorXd& seed_full, int tip,
                                          const Eigen::Isometry3d& X_base_tip, double pos_tol,
                                          double rot_tol, int max, Contact* last_contact,
                                          bool* any_ik) {
  StateChecker exact = ExactChecker(impl, problem, seed_full);
  IkOptions options;
  options.position_tolerance = pos_tol > 0 ? pos_tol : 1e-4;
  options.rotation_tolerance = rot_tol > 0 ? rot_tol : 1e-3;
  options.restarts = std::max(static_cast<int>(impl.config.ik_restarts), 8 * max);
  options.max_solutions = max;
  options.seed = problem.seed;
  options.stop = problem.stop;
  bool found_any = false;
  options.accept = [&](const Eigen::VectorXd& q) {
    found_any = true;
    Contact c;
    if (exact.IsFreeFull(q, &c)) return true;
    if (last_contact != nullptr) *last_contact = c;
    return false;
  };
  auto distance = [&](const Eigen::VectorXd& q) {
    double d = 0;
    for (int qi : problem.group) d += (q[qi] - seed_full[qi]) * (q[qi] - seed_full[qi]);
    return std::sqrt(d);
  };
  std::vector<IkSolution> all =
      SolveIk(*impl.kinematics, problem.group, tip, X_base_tip, seed_full, options);
  options.restarts = 0;
  options.max_solutions = 1;
  for (const auto& [name, pose] : impl.robot->named_poses()) {
    Eigen::VectorXd seed = seed_full;
    for (int qi : problem.group) seed[qi] = pose[qi];
    for (IkSolution& s : SolveIk(*impl.kinematics, problem.group, tip, X_base_tip, seed, options)) {
      all.push_back(std::move(s));
    }
  }
  if (any_ik != nullptr) *any_ik = found_any;
  std::stable_sort(all.begin(), all.end(), [&](const IkSolution& a, const IkSolution& b) {
    return distance(a.q) < distance(b.q);
  });
  std::vector<Eigen::VectorXd> out;
  for (const IkSolution& s : all) {
    bool distinct = true;
    for (const Eigen::VectorXd& o : out) {
      double d = 0;
      for (int qi : problem.group) d = std::max(d, std::abs(o[qi] - s.q[qi]));
      if (d < 1e-2) distinct = false;
    }
    if (distinct) out.push_back(s.q);
    if (static_cast<int>(out.size()) >= max) break;
  }
  return out;
}

absl::StatusOr<Problem> WithScene(const MotionPlanner::Impl& impl, const Problem& problem,
                                  const SceneIn& scene) {
  Problem p;
  p.group = problem.group;
  p.group_names = problem.group_names;
  p.q_start = problem.q_start;
  p.v_start = problem.v_start;
  p.limits = problem.limits;
  p.validation_step = problem.validation_step;
  p.timeout_s = problem.timeout_s;
  p.seed = problem.seed;
  p.planner = problem.planner;
  p.skip_smoothing = problem.skip_smoothing;
  p.stop = problem.stop;
  p.t0 = problem.t0;
  auto geometry = BuildScene(impl, scene, &p.X_world_base);
  if (!geometry.ok()) return geometry.status();
  p.scene = std::move(*geometry);
  p.scene.padding = std::max(p.scene.padding, 0.5 * p.validation_step);
  auto checker = CollisionChecker::Create(*impl.collision_model, p.scene);
  if (!checker.ok()) {
    return absl::InvalidArgumentError(absl::StrCat("scene: ", checker.status().message()));
  }
  p.checker = std::move(*checker);
  return p;
}

}  // namespace cell::motion::internal
