// Cartesian segments: straight TCP lines (orientation by slerp) interpolated at a metric step
// with IK continuity from the previous state, a minimum-manipulability check and a joint-step
// check (a small TCP step needing a large joint step means a singularity is near, and joint
// speeds would explode), collision-checked state by state, then time-parameterized as a dense
// path and validated like every other segment.
#include <algorithm>
#include <cmath>

#include "absl/strings/str_format.h"
#include "services/motion/core/planner_impl.h"

namespace cell::motion::internal {
namespace {

void Fail(Plan* plan, Outcome outcome, const std::string& segment, const std::string& reason) {
  plan->outcome = outcome;
  plan->failed_segment = segment;
  plan->reason = segment.empty() ? reason : segment + ": " + reason;
}

double Angle(const Eigen::Quaterniond& a, const Eigen::Quaterniond& b) {
  return a.angularDistance(b);
}

}  // namespace

bool PlanCartesianSegment(const MotionPlanner::Impl& impl, const Problem& problem,
                          const Eigen::VectorXd& q_from_full, int tip,
                          const std::vector<Eigen::Isometry3d>& waypoints,
                          const CartesianOptions& in_options, const std::string& name,
                          SegmentKind kind, double max_contact_force, Plan* plan,
                          double* fraction) {
  const Kinematics& k = *impl.kinematics;
  const CartesianOptions& cfg = impl.config.cartesian;
  const double max_step = in_options.max_step > 0 ? in_options.max_step : cfg.max_step;
  const double max_rot =
      in_options.max_rotation_step > 0 ? in_options.max_rotation_step : cfg.max_rotation_step;
  const double min_manip =
      in_options.min_manipulability > 0 ? in_options.min_manipulability : cfg.min_manipulability;
  const double max_joint =
      in_options.max_joint_step > 0 ? in_options.max_joint_step : cfg.max_joint_step;
  if (fraction != nullptr) *fraction = 0.0;

  StateChecker exact = ExactChecker(impl, problem, q_from_full);
  Contact contact;
  Eigen::VectorXd q = q_from_full;
  if (!exact.IsFreeFull(q, &contact)) {
    plan->contact = contact;
    Fail(plan, Outcome::kStartInCollision, name,
         "start state in collision: " + DescribeContact(contact));
    return false;
  }
  // Lengths for the fraction reached.
  std::vector<Eigen::Isometry3d> poses{k.LinkPose(q, tip)};
  for (const auto& w : waypoints) poses.push_back(w);
  double total = 0.0;
  for (size_t i = 0; i + 1 < poses.size(); ++i) {
    total += (poses[i + 1].translation() - poses[i].translation()).norm() +
             0.1 * Angle(Eigen::Quaterniond(poses[i].linear()),
                         Eigen::Quaterniond(poses[i + 1].linear()));
  }
  std::vector<Eigen::VectorXd> path{exact.GroupOf(q)};
  double done = 0.0;
  double min_seen = std::numeric_limits<double>::infinity();
  IkOptions ik;
  ik.position_tolerance = 1e-5;
  ik.rotation_tolerance = 1e-4;
  ik.restarts = 0;
  ik.max_solutions = 1;
  ik.seed = problem.seed;
  for (size_t w = 0; w + 1 < poses.size(); ++w) {
    const Eigen::Vector3d p0 = poses[w].translation(), p1 = poses[w + 1].translation();
    const Eigen::Quaterniond r0(poses[w].linear()), r1(poses[w + 1].linear());
    const double len = (p1 - p0).norm(), ang = Angle(r0, r1);
    const int n = std::max(1, static_cast<int>(std::ceil(std::max(len / max_step, ang / max_rot))));
    for (int s = 1; s <= n; ++s) {
      if (problem.stop && problem.stop()) {
        Fail(plan, Outcome::kTimeout, name, "planning stopped (deadline or cancellation)");
        return false;
      }
      const double u = static_cast<double>(s) / n;
      Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
      X.translation() = p0 + u * (p1 - p0);
      X.linear() = r0.slerp(u, r1).toRotationMatrix();
      const double reached = total > 0 ? done / total : 0.0;
      auto sol = SolveIk(k, problem.group, tip, X, q, ik);
      if (sol.empty()) {
        if (fraction != nullptr) *fraction = reached;
        Fail(plan, Outcome::kNoIk, name,
             absl::StrFormat("no IK solution continuing the line at %.1f %% of it (tcp at "
                             "[%.3f, %.3f, %.3f] m)",
                             100 * reached, X.translation().x(), X.translation().y(),
                             X.translation().z()));
        return false;
      }
      const Eigen::VectorXd& q_next = sol.front().q;
      // Joint step (IK continuity / joint-speed check).
      for (size_t g = 0; g < problem.group.size(); ++g) {
        const int qi = problem.group[g];
        const double dq = std::abs(q_next[qi] - q[qi]);
        if (dq > max_joint) {
          if (fraction != nullptr) *fraction = reached;
          Fail(plan, Outcome::kSingular, name,
               absl::StrFormat("near a singularity at %.1f %% of the line: joint %s would move "
                               "%.3f rad for a %.1f mm TCP step (limit %.3f rad)",
                               100 * reached, impl.robot->actuated_joints()[qi], dq, 1e3 * len / n,
                               max_joint));
          return false;
        }
      }
      const double manip = Manipulability(k.Jacobian(q_next, tip, problem.group));
      min_seen = std::min(min_seen, manip);
      if (manip < min_manip) {
        if (fraction != nullptr) *fraction = reached;
        Fail(plan, Outcome::kSingular, name,
             absl::StrFormat("near a singularity at %.1f %% of the line: manipulability %.2e "
                             "m^3 below the minimum %.2e m^3",
                             100 * reached, manip, min_manip));
        return false;
      }
      if (!exact.IsFreeFull(q_next, &contact)) {
        if (fraction != nullptr) *fraction = reached;
        plan->contact = contact;
        Fail(plan, Outcome::kCartesianCollision, name,
             absl::StrFormat("blocked at %.1f %% of the line: %s", 100 * reached,
                             DescribeContact(contact)));
        return false;
      }
      q = q_next;
      path.push_back(exact.GroupOf(q));
      done += (len + 0.1 * ang) / n;
    }
  }
  Segment segment;
  if (!MakeSegment(impl, problem, q_from_full, path, PathKind::kDense, name, kind, plan,
                   &segment)) {
    return false;
  }
  segment.max_contact_force = max_contact_force;
  plan->segments.push_back(std::move(segment));
  plan->min_manipulability =
      plan->min_manipulability > 0 ? std::min(plan->min_manipulability, min_seen) : min_seen;
  if (fraction != nullptr) *fraction = 1.0;
  return true;
}

}  // namespace cell::motion::internal
