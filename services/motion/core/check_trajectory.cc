// CheckTrajectory: validates any trajectory, as the robot would interpolate it, against the
// scene's exact geometry at a metric step, and optionally against the velocity, acceleration
// and jerk limits.
#include <algorithm>
#include <cmath>
#include <set>

#include "absl/strings/str_format.h"
#include "services/common/core/status_macros.h"
#include "services/motion/core/planner_impl.h"
#include "services/motion/core/trajectory_validation.h"

namespace cell::motion {

using internal::Clock;

absl::StatusOr<CheckTrajectoryResult> MotionPlanner::CheckTrajectory(
    const CheckTrajectoryRequest& request) const {
  const auto t0 = Clock::now();
  const Impl& impl = *impl_;
  const Kinematics& k = *impl.kinematics;
  const auto& names = impl.robot->actuated_joints();
  const TrajectoryIn& traj = request.trajectory;
  auto invalid = [](const std::string& m) { return absl::InvalidArgumentError(m); };
  if (!std::isfinite(request.validation_step) || request.validation_step < 0 ||
      request.validation_step > 0.005) {
    return invalid(
        absl::StrFormat("validation_step = %g m outside (0, 0.005]", request.validation_step));
  }
  const double step = request.validation_step > 0 ? request.validation_step : 0.005;
  std::vector<int> group;
  std::set<std::string> seen;
  for (size_t i = 0; i < traj.joint_names.size(); ++i) {
    const std::string& n = traj.joint_names[i];
    auto it = std::find(names.begin(), names.end(), n);
    if (it == names.end()) {
      return invalid(
          absl::StrFormat("trajectory.joint_names[%d] = \"%s\" is not an actuated joint of %s", i,
                          n, impl.robot->name()));
    }
    if (!seen.insert(n).second) {
      return invalid(absl::StrFormat("trajectory.joint_names[%d] = \"%s\" is given twice", i, n));
    }
    group.push_back(static_cast<int>(it - names.begin()));
  }
  if (group.empty()) return invalid("trajectory.joint_names is empty");
  const size_t m = traj.positions.size();
  if (m == 0 || traj.time_from_start.size() != m) {
    return invalid(absl::StrFormat("trajectory.points: %d points with %d times", m,
                                   traj.time_from_start.size()));
  }
  std::vector<double> t(m);
  std::vector<Eigen::VectorXd> q(m), qd, qdd;
  const int n = static_cast<int>(group.size());
  auto read = [&](const std::vector<double>& v, const std::string& field,
                  Eigen::VectorXd* out) -> absl::Status {
    if (static_cast<int>(v.size()) != n) {
      return invalid(absl::StrFormat("%s has %d values for %d joints", field, v.size(), n));
    }
    out->resize(n);
    for (int j = 0; j < n; ++j) {
      if (!std::isfinite(v[j])) {
        return invalid(
            absl::StrFormat("%s[%d] (%s) = %g is not finite", field, j, traj.joint_names[j], v[j]));
      }
      (*out)[j] = v[j];
    }
    return absl::OkStatus();
  };
  bool have_v = true, have_a = true;
  for (size_t p = 0; p < m; ++p) {
    const std::string field = absl::StrFormat("trajectory.points[%d]", p);
    t[p] = traj.time_from_start[p];
    if (!std::isfinite(t[p]) || (p == 0 && t[p] != 0.0) || (p > 0 && !(t[p] > t[p - 1]))) {
      return invalid(
          absl::StrFormat("%s.time_from_start_s = %g: times must start at 0 and "
                          "increase strictly",
                          field, t[p]));
    }
    CELL_RETURN_IF_ERROR(read(traj.positions[p], field + ".positions", &q[p]));
    const auto& v = p < traj.velocities.size() ? traj.velocities[p] : std::vector<double>{};
    const auto& a = p < traj.accelerations.size() ? traj.accelerations[p] : std::vector<double>{};
    have_v = have_v && !v.empty();
    have_a = have_a && !a.empty();
    if (!v.empty()) {
      qd.emplace_back();
      CELL_RETURN_IF_ERROR(read(v, field + ".velocities", &qd.back()));
    }
    if (!a.empty()) {
      qdd.emplace_back();
      CELL_RETURN_IF_ERROR(read(a, field + ".accelerations", &qdd.back()));
    }
  }
  if (!have_v) qd.clear();
  if (!have_a) qdd.clear();
  // The other joints: fixed_joints, else an error for arm or waist joints.
  Eigen::VectorXd q_template = Eigen::VectorXd::Zero(k.num_positions());
  std::set<int> fixed;
  for (size_t i = 0; i < request.fixed_joints.name.size(); ++i) {
    const std::string& name = request.fixed_joints.name[i];
    auto it = std::find(names.begin(), names.end(), name);
    if (it == names.end()) {
      return invalid(
          absl::StrFormat("fixed_joints.names[%d] = \"%s\" is not an actuated joint", i, name));
    }
    if (i >= request.fixed_joints.position.size() ||
        !std::isfinite(request.fixed_joints.position[i])) {
      return invalid(
          absl::StrFormat("fixed_joints.positions[%d] (%s) is missing or not finite", i, name));
    }
    const int qi = static_cast<int>(it - names.begin());
    q_template[qi] = request.fixed_joints.position[i];
    fixed.insert(qi);
  }
  for (int qi = 0; qi < k.num_positions(); ++qi) {
    const bool in_traj = std::find(group.begin(), group.end(), qi) != group.end();
    const bool gripper = std::find(impl.gripper_joints.begin(), impl.gripper_joints.end(), qi) !=
                         impl.gripper_joints.end();
    if (!in_traj && !fixed.count(qi)) {
      if (!gripper) {
        return invalid(
            absl::StrFormat("fixed_joints: joint \"%s\" is neither in the trajectory "
                            "nor in fixed_joints",
                            names[qi]));
      }
      q_template[qi] = std::clamp(0.0, k.lower()[qi], k.upper()[qi]);
    }
  }
  internal::Problem problem;
  problem.group = group;
  Eigen::Isometry3d X_world_base;
  CELL_ASSIGN_OR_RETURN(problem.scene, internal::BuildScene(impl, request.scene, &X_world_base));
  if (request.scene.gripper_width >= 0) {
    internal::SetGripperWidth(impl, request.scene.gripper_width, &q_template);
  }
  auto checker = CollisionChecker::Create(*impl.collision_model, problem.scene);
  if (!checker.ok()) return invalid(absl::StrCat("scene: ", checker.status().message()));
  problem.checker = std::move(*checker);

  CheckTrajectoryResult result;
  // Position limits at the points.
  for (size_t p = 0; p < m; ++p) {
    for (int j = 0; j < n; ++j) {
      const int qi = group[j];
      if (q[p][j] < k.lower()[qi] - 1e-9 || q[p][j] > k.upper()[qi] + 1e-9) {
        result.violations.push_back({ViolationKind::kPositionLimit,
                                     t[p],
                                     {},
                                     traj.joint_names[j],
                                     q[p][j],
                                     q[p][j] < k.lower()[qi] ? k.lower()[qi] : k.upper()[qi]});
        break;
      }
    }
  }
  internal::PiecewiseTrajectory piecewise(t, q, qd, qdd);
  internal::StateChecker exact = internal::ExactChecker(impl, problem, q_template);
  internal::TrajectoryCheck check = internal::CheckTrajectoryCollisions(exact, piecewise, step);
  result.states_checked = static_cast<uint32_t>(check.states);
  if (!check.free) {
    result.violations.push_back({ViolationKind::kCollision, check.time_s, check.contact, "", 0, 0});
  }
  // Smallest clearance at up to 50 states spread along the trajectory.
  {
    double min_clear = std::numeric_limits<double>::infinity();
    const int samples = std::min<int>(50, static_cast<int>(m));
    std::vector<Eigen::Isometry3d> poses;
    Eigen::VectorXd qs;
    for (int s = 0; s < samples; ++s) {
      const double ts = samples > 1 ? piecewise.duration() * s / (samples - 1) : 0.0;
      piecewise.Evaluate(ts, &qs);
      Eigen::VectorXd full = exact.Full(qs);
      k.LinkPoses(full, &poses);
      min_clear = std::min(min_clear, problem.checker->MinClearance(poses, nullptr));
    }
    result.min_clearance = check.free ? min_clear : -std::abs(check.contact.penetration);
  }
  if (request.check_dynamics_limits && piecewise.intervals() > 0) {
    std::set<std::pair<int, int>> reported;  // (kind, joint)
    const double dt = 1e-3;
    Eigen::VectorXd qs, v, a, jerk;
    for (double ts = 0; ts <= piecewise.duration() + 1e-12; ts += dt) {
      piecewise.Evaluate(ts, &qs, &v, &a, &jerk);
      for (int j = 0; j < n; ++j) {
        const int qi = group[j];
        const struct {
          ViolationKind kind;
          double value, limit;
        } checks[] = {{ViolationKind::kVelocityLimit, v[j], k.velocity()[qi]},
                      {ViolationKind::kAccelerationLimit, a[j], k.acceleration()[qi]},
                      {ViolationKind::kJerkLimit, jerk[j], k.jerk()[qi]}};
        for (const auto& c : checks) {
          if (c.limit > 0 && std::abs(c.value) > c.limit * 1.01 &&
              reported.insert({static_cast<int>(c.kind), j}).second) {
            result.violations.push_back({c.kind, ts, {}, traj.joint_names[j], c.value, c.limit});
          }
        }
      }
    }
  }
  std::stable_sort(result.violations.begin(), result.violations.end(),
                   [](const Violation& a, const Violation& b) { return a.time_s < b.time_s; });
  result.valid = result.violations.empty();
  result.check_time_s = internal::Since(t0);
  return result;
}

}  // namespace cell::motion
