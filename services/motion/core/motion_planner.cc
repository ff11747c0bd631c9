#include "services/motion/core/motion_planner.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <set>
#include <utility>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "services/common/core/status_macros.h"
#include "services/motion/core/planner_impl.h"

namespace cell::motion {

using internal::Clock;
using internal::Problem;
using internal::Since;

const char* OutcomeName(Outcome outcome) {
  switch (outcome) {
    case Outcome::kSuccess:
      return "SUCCESS";
    case Outcome::kNoIk:
      return "NO_IK";
    case Outcome::kStartInCollision:
      return "START_IN_COLLISION";
    case Outcome::kGoalInCollision:
      return "GOAL_IN_COLLISION";
    case Outcome::kNoPath:
      return "NO_PATH";
    case Outcome::kSingular:
      return "SINGULAR";
    case Outcome::kCartesianCollision:
      return "CARTESIAN_COLLISION";
    case Outcome::kTimeout:
      return "TIMEOUT";
    case Outcome::kValidationFailed:
      return "VALIDATION_FAILED";
    case Outcome::kTimeParameterizationFailed:
      return "TIME_PARAMETERIZATION_FAILED";
  }
  return "UNKNOWN";
}

MotionPlanner::MotionPlanner(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
MotionPlanner::~MotionPlanner() = default;

const std::vector<std::string>& MotionPlanner::joint_names() const {
  return impl_->robot->actuated_joints();
}
const MotionPlannerConfig& MotionPlanner::config() const { return impl_->config; }

absl::StatusOr<std::unique_ptr<MotionPlanner>> MotionPlanner::Create(
    const MotionPlannerConfig& config) {
  auto impl = std::make_unique<Impl>();
  impl->config = config;
  CELL_ASSIGN_OR_RETURN(model::RobotModel robot,
                        model::RobotModel::Load(config.urdf_path, config.limits_path));
  impl->robot = std::make_unique<model::RobotModel>(std::move(robot));
  CELL_ASSIGN_OR_RETURN(Kinematics kinematics, Kinematics::Create(*impl->robot));
  impl->kinematics = std::make_unique<Kinematics>(std::move(kinematics));
  std::vector<std::pair<std::string, std::string>> disabled;
  if (!config.srdf_path.empty()) {
    CELL_ASSIGN_OR_RETURN(Srdf srdf, LoadSrdf(config.srdf_path, *impl->robot));
    impl->kinematics->AddGroups(srdf.groups, srdf.group_tips);
    disabled = srdf.disabled_collisions;
    impl->srdf = std::move(srdf);
  }
  CELL_ASSIGN_OR_RETURN(RobotCollisionModel collision,
                        RobotCollisionModel::Create(*impl->robot, disabled));
  if (config.srdf_path.empty()) {
    // Without an SRDF, as the simulator does: link pairs that touch at rest (q = 0 within the
    // limits, and the "home" pose) never count as collisions. An SRDF's disabled pairs are
    // authoritative (they come from sampling the robot's self-collisions).
    const Kinematics& k = *impl->kinematics;
    Eigen::VectorXd zero = Eigen::VectorXd::Zero(k.num_positions());
    for (int i = 0; i < zero.size(); ++i) zero[i] = std::clamp(0.0, k.lower()[i], k.upper()[i]);
    std::vector<Eigen::VectorXd> rest = {zero};
    if (auto home = impl->robot->named_poses().find("home");
        home != impl->robot->named_poses().end()) {
      rest.push_back(home->second);
    }
    size_t before = disabled.size();
    // And a body and its grandparent (bodies: links joined by fixed joints), as the simulator's
    // self-collision filter: with three axes meeting in a shoulder or wrist, the short middle
    // link leaves the outer two touching over much of the range.
    {
      std::map<std::string, int> body_of{{impl->robot->root_link(), 0}};
      std::vector<int> body_parent{-1};
      for (const model::Joint& j : impl->robot->joints()) {  // tree order
        const int parent_body = body_of.at(j.parent_link);
        if (j.type == model::JointType::kFixed) {
          body_of[j.child_link] = parent_body;
        } else {
          body_of[j.child_link] = static_cast<int>(body_parent.size());
          body_parent.push_back(parent_body);
        }
      }
      for (const auto& [a, ba] : body_of) {
        const int p = body_parent[ba];
        const int g = p >= 0 ? body_parent[p] : -1;
        if (g < 0) continue;
        for (const auto& [b, bb] : body_of) {
          if (bb == g) disabled.emplace_back(a, b);
        }
      }
    }
    std::vector<Eigen::Isometry3d> poses;
    for (const Eigen::VectorXd& q : rest) {
      k.LinkPoses(q, &poses);
      for (const auto& pair : collision.CollidingPairs(poses)) disabled.push_back(pair);
    }
    if (disabled.size() > before) {
      CELL_ASSIGN_OR_RETURN(collision, RobotCollisionModel::Create(*impl->robot, disabled));
    }
  }
  impl->collision_model = std::make_unique<RobotCollisionModel>(std::move(collision));
  if (!config.cell_path.empty()) {
    CELL_ASSIGN_OR_RETURN(model::CellDescription cell,
                          model::LoadCellDescription(config.cell_path));
    impl->cell = std::move(cell);
  }
  if (!config.parts_path.empty()) {
    CELL_ASSIGN_OR_RETURN(model::PartLibrary parts, model::PartLibrary::Load(config.parts_path));
    impl->parts = std::move(parts);
  }
  if (auto gripper = impl->kinematics->Group("gripper"); gripper.ok()) {
    for (int j : *gripper) {
      const model::Joint* joint = impl->robot->FindJoint(impl->robot->actuated_joints()[j]);
      if (joint != nullptr && joint->type == model::JointType::kPrismatic) {
        impl->gripper_joints.push_back(j);
      }
    }
  }
  {
    std::set<std::string> fixed{impl->robot->root_link()};
    for (const model::Joint& j : impl->robot->joints()) {  // tree order: parents first
      if (j.type == model::JointType::kFixed && fixed.count(j.parent_link)) {
        fixed.insert(j.child_link);
      }
    }
    impl->root_fixed_links.assign(fixed.begin(), fixed.end());
  }
  return std::unique_ptr<MotionPlanner>(new MotionPlanner(std::move(impl)));
}

absl::StatusOr<Plan> MotionPlanner::PlanToJoints(const PlanToJointsRequest& request) const {
  CELL_ASSIGN_OR_RETURN(
      Problem problem,
      internal::BuildProblem(*impl_, request.group, request.start, request.scene, request.options));
  CELL_ASSIGN_OR_RETURN(Eigen::VectorXd goal,
                        internal::GroupPositions(*impl_, problem.group, request.goal, "goal"));
  problem.timeout_s = problem.timeout_s;
  Plan plan;
  plan.timing.setup_s = Since(problem.t0);
  if (internal::PlanFreeSegment(*impl_, problem, problem.q_start, goal, "move", &plan)) {
    plan.outcome = Outcome::kSuccess;
  } else {
    plan.failed_segment.clear();
  }
  internal::FinishPlan(problem, &plan);
  return plan;
}

absl::StatusOr<Plan> MotionPlanner::PlanToPose(const PlanToPoseRequest& request) const {
  CELL_ASSIGN_OR_RETURN(
      Problem problem,
      internal::BuildProblem(*impl_, request.group, request.start, request.scene, request.options));
  CELL_ASSIGN_OR_RETURN(int tip, internal::TipLink(*impl_, request.tip_link, "tip_link"));
  if (!(request.position_tolerance >= 0) || !(request.rotation_tolerance >= 0)) {
    return absl::InvalidArgumentError(
        absl::StrFormat("position_tolerance = %g and rotation_tolerance = %g must be >= 0",
                        request.position_tolerance, request.rotation_tolerance));
  }
  Plan plan;
  plan.timing.setup_s = Since(problem.t0);
  const auto tik = Clock::now();
  Contact contact;
  bool any = false;
  std::vector<Eigen::VectorXd> goals = internal::IkCandidates(
      *impl_, problem, problem.q_start, tip, request.X_base_tip, request.position_tolerance,
      request.rotation_tolerance, 4, &contact, &any);
  plan.timing.ik_s = Since(tik);
  if (goals.empty()) {
    if (any) {
      plan.outcome = Outcome::kGoalInCollision;
      plan.contact = contact;
      plan.reason = "every IK solution collides: " + internal::DescribeContact(contact);
    } else {
      plan.outcome = Outcome::kNoIk;
      const Eigen::Vector3d p = request.X_base_tip.translation();
      plan.reason = absl::StrFormat(
          "no IK solution within the joint limits for %s at [%.3f, "
          "%.3f, %.3f] m",
          impl_->robot->links()[tip].name, p.x(), p.y(), p.z());
    }
  }
  // The nearest solutions first, each with a share of what is left of the budget.
  for (size_t g = 0; g < goals.size(); ++g) {
    Eigen::VectorXd goal_group(problem.group.size());
    for (size_t i = 0; i < problem.group.size(); ++i) goal_group[i] = goals[g][problem.group[i]];
    Plan attempt;
    attempt.timing = plan.timing;
    const double left = problem.timeout_s - Since(problem.t0);
    const bool ok =
        internal::PlanFreeSegment(*impl_, problem, problem.q_start, goal_group, "move", &attempt,
                                  left / static_cast<double>(goals.size() - g));
    plan = std::move(attempt);
    plan.failed_segment.clear();
    if (ok) {
      plan.outcome = Outcome::kSuccess;
      break;
    }
    if (problem.stop && problem.stop()) break;
  }
  internal::FinishPlan(problem, &plan);
  return plan;
}

absl::StatusOr<Plan> MotionPlanner::PlanCartesian(const PlanCartesianRequest& request,
                                                  double* fraction) const {
  CELL_ASSIGN_OR_RETURN(
      Problem problem,
      internal::BuildProblem(*impl_, request.group, request.start, request.scene, request.options));
  CELL_ASSIGN_OR_RETURN(int tip, internal::TipLink(*impl_, request.tip_link, "tip_link"));
  if (request.waypoints.empty()) return absl::InvalidArgumentError("waypoints is empty");
  const CartesianOptions& c = request.cartesian;
  for (const auto& [value, field] :
       {std::pair{c.max_step, "cartesian.max_step"},
        std::pair{c.max_rotation_step, "cartesian.max_rotation_step"},
        std::pair{c.min_manipulability, "cartesian.min_manipulability"},
        std::pair{c.max_joint_step, "cartesian.max_joint_step"},
        std::pair{request.max_contact_force, "max_contact_force"}}) {
    if (!std::isfinite(value) || value < 0) {
      return absl::InvalidArgumentError(absl::StrFormat("%s = %g must be >= 0", field, value));
    }
  }
  Plan plan;
  plan.timing.setup_s = Since(problem.t0);
  double reached = 0.0;
  const SegmentKind kind =
      request.max_contact_force > 0 ? SegmentKind::kCompliant : SegmentKind::kCartesian;
  if (internal::PlanCartesianSegment(*impl_, problem, problem.q_start, tip, request.waypoints,
                                     request.cartesian, "cartesian", kind,
                                     request.max_contact_force, &plan, &reached)) {
    plan.outcome = Outcome::kSuccess;
  }
  plan.failed_segment.clear();
  if (fraction != nullptr) *fraction = reached;
  internal::FinishPlan(problem, &plan);
  return plan;
}

absl::StatusOr<ComputeIkResult> MotionPlanner::ComputeIk(const ComputeIkRequest& request) const {
  const auto t0 = Clock::now();
  const Kinematics& k = *impl_->kinematics;
  auto group = k.Group(request.group);
  if (!group.ok()) {
    return absl::InvalidArgumentError(
        absl::StrCat("group = \"", request.group, "\": ", group.status().message()));
  }
  if (request.targets.empty()) return absl::InvalidArgumentError("targets is empty");
  CELL_ASSIGN_OR_RETURN(int tip, internal::TipLink(*impl_, request.tip_link, "tip_link"));
  PlanningOptions options;
  // The seed is checked as a planning start is; without a scene the solutions are not
  // collision-checked (the base-placed cell is built but unused).
  SceneIn kinematics_only;
  kinematics_only.X_world_base = Eigen::Isometry3d::Identity();
  CELL_ASSIGN_OR_RETURN(
      Problem problem,
      internal::BuildProblem(*impl_, request.group, request.seed,
                             request.scene ? *request.scene : kinematics_only, options));
  ComputeIkResult out;
  out.joint_names = problem.group_names;
  std::optional<internal::StateChecker> exact;
  if (request.scene) exact.emplace(internal::ExactChecker(*impl_, problem, problem.q_start));
  // Every target's seed is checked before any is solved (a refused request costs nothing).
  for (size_t t = 0; t < request.targets.size(); ++t) {
    const std::vector<double>& seed = request.targets[t].seed_positions;
    if (seed.empty()) continue;
    if (seed.size() != problem.group.size()) {
      return absl::InvalidArgumentError(
          absl::StrFormat("targets[%d].seed_positions: %d values, group \"%s\" has %d joints", t,
                          seed.size(), request.group, problem.group.size()));
    }
    for (size_t i = 0; i < problem.group.size(); ++i) {
      const double v = seed[i];
      const int qi = problem.group[i];
      if (!std::isfinite(v) || v < k.lower()[qi] - 1e-9 || v > k.upper()[qi] + 1e-9) {
        return absl::InvalidArgumentError(absl::StrFormat(
            "targets[%d].seed_positions[%d] (%s) = %g is not finite or outside [%g, %g]", t, i,
            problem.group_names[i], v, k.lower()[qi], k.upper()[qi]));
      }
    }
  }
  for (size_t t = 0; t < request.targets.size(); ++t) {
    const IkTargetIn& target = request.targets[t];
    if (!(target.position_tolerance >= 0) || !(target.rotation_tolerance >= 0)) {
      return absl::InvalidArgumentError(absl::StrFormat("targets[%d]: tolerances must be >= 0", t));
    }
    if (!std::isfinite(target.gripper_width)) {
      return absl::InvalidArgumentError(
          absl::StrFormat("targets[%d].gripper_width = %g is not finite", t, target.gripper_width));
    }
    IkOptions ik;
    ik.position_tolerance = target.position_tolerance > 0 ? target.position_tolerance : 1e-4;
    ik.rotation_tolerance = target.rotation_tolerance > 0 ? target.rotation_tolerance : 1e-3;
    ik.restarts =
        static_cast<int>(request.restarts > 0 ? request.restarts : impl_->config.ik_restarts);
    ik.max_solutions = static_cast<int>(std::max<uint32_t>(1, request.max_solutions));
    ik.seed = impl_->config.seed + t;
    IkResultOut result;
    bool any = false;
    if (exact) {
      ik.accept = [&](const Eigen::VectorXd& q) {
        any = true;
        Contact c;
        if (exact->IsFreeFull(q, &c)) return true;
        result.contact = c;
        return false;
      };
    }
    Eigen::VectorXd q_seed = problem.q_start;
    for (size_t i = 0; i < target.seed_positions.size(); ++i) {
      const int qi = problem.group[i];
      q_seed[qi] = std::clamp(target.seed_positions[i], k.lower()[qi], k.upper()[qi]);
    }
    // The jaws stay where the target puts them: the IK moves the group's joints only.
    if (target.gripper_width > 0) internal::SetGripperWidth(*impl_, target.gripper_width, &q_seed);
    auto solutions = SolveIk(k, problem.group, tip, target.X_base_tip, q_seed, ik);
    for (const IkSolution& s : solutions) {
      IkSolutionOut o;
      for (int qi : problem.group) o.positions.push_back(s.q[qi]);
      o.manipulability = s.manipulability;
      o.distance_from_seed = s.distance_from_seed;
      o.position_error = s.position_error;
      o.rotation_error = s.rotation_error;
      result.solutions.push_back(std::move(o));
    }
    result.outcome = !solutions.empty() ? Outcome::kSuccess
                     : any              ? Outcome::kGoalInCollision
                                        : Outcome::kNoIk;
    if (result.outcome != Outcome::kGoalInCollision) result.contact = Contact{};
    out.results.push_back(std::move(result));
  }
  out.compute_time_s = Since(t0);
  return out;
}

}  // namespace cell::motion
