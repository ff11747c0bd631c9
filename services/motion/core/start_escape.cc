// EscapeStart (planner_impl.h): a short first segment out of a start state that touches an
// obstacle by a little (a stop or a retreat that ended against the bin, the base pose off by a
// walk), so the cell can move again instead of refusing every plan with START_IN_COLLISION.
#include <algorithm>
#include <cmath>
#include <random>

#include "absl/strings/str_cat.h"
#include "services/motion/core/planner_impl.h"

namespace cell::motion::internal {

std::optional<Eigen::VectorXd> EscapeStart(const MotionPlanner::Impl& impl, const Problem& problem,
                                           const Eigen::VectorXd& q_from_full,
                                           const Contact& contact, const std::string& name,
                                           Plan* plan) {
  // Only a shallow touch of a named obstacle: never the robot itself, a held part or the
  // scene's points (an unknown shape: moving "out" of it is a guess).
  if (!(contact.penetration > 0.0 && contact.penetration <= kMaxEscapePenetration)) {
    return std::nullopt;
  }
  if (contact.obstacle.empty() || contact.obstacle == "occupancy" ||
      impl.kinematics->LinkIndex(contact.obstacle) >= 0) {
    return std::nullopt;
  }
  for (const auto& a : problem.scene.attached) {
    if (a.id == contact.link || a.id == contact.obstacle) return std::nullopt;
  }
  // The escape may touch that one obstacle (with any link: an arm lying on a bin wall touches it
  // with two or three); every other contact is checked as usual.
  Problem escape = problem;
  for (const model::Link& l : impl.kinematics->robot().links()) {
    escape.scene.allowed.emplace_back(l.name, contact.obstacle);
  }
  auto checker = CollisionChecker::Create(*impl.collision_model, escape.scene);
  if (!checker.ok()) return std::nullopt;
  escape.checker = std::move(*checker);
  StateChecker exact = ExactChecker(impl, problem, q_from_full);
  StateChecker allowed = ExactChecker(impl, escape, q_from_full);
  const Eigen::VectorXd start = exact.GroupOf(q_from_full);
  const int n = static_cast<int>(start.size());
  std::mt19937_64 rng(problem.seed ^ 0x9e3779b97f4a7c15ull);
  std::normal_distribution<double> normal(0.0, 1.0);
  for (double radius : {0.02, 0.05, 0.1, 0.2}) {  // rad, smallest first
    for (int attempt = 0; attempt < 48; ++attempt) {
      Eigen::VectorXd d(n);
      for (int i = 0; i < n; ++i) d[i] = normal(rng);
      Eigen::VectorXd q = start + radius * d.normalized();
      for (int i = 0; i < n; ++i) {
        const int j = problem.group[i];
        q[i] = std::clamp(q[i], impl.kinematics->lower()[j], impl.kinematics->upper()[j]);
      }
      if (!exact.IsFree(q) || !allowed.MotionFree(start, q, problem.validation_step, true)) {
        continue;
      }
      Segment segment;
      if (!MakeSegment(impl, escape, q_from_full, {start, q}, PathKind::kWaypoints,
                       absl::StrCat(name, "_escape"), SegmentKind::kFree, plan, &segment)) {
        return std::nullopt;
      }
      plan->segments.push_back(std::move(segment));
      return exact.Full(q);
    }
  }
  return std::nullopt;
}

}  // namespace cell::motion::internal
