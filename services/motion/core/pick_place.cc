// PlanPick and PlanPlace: a whole pick or place as one request of named segments, each planned
// from where the previous one ends, in the scene as it will be at that step (the part's points
// ignored from the descend on, the part attached after the grasp, released at its place pose).
#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <set>

#include "absl/strings/str_cat.h"
#include "services/common/core/status_macros.h"
#include "services/motion/core/planner_impl.h"

namespace cell::motion {

using internal::Problem;

namespace {

Segment GripperSegment(const std::string& name, const GripperAction& action) {
  Segment s;
  s.name = name;
  s.kind = SegmentKind::kGripper;
  s.gripper = action;
  return s;
}

// Moves the segments of `from` to the end of `to`.
void Append(Plan* to, Plan&& from) {
  for (Segment& s : from.segments) to->segments.push_back(std::move(s));
  to->timing.search_s += from.timing.search_s;
  to->timing.simplify_s += from.timing.simplify_s;
  to->timing.timing_s += from.timing.timing_s;
  to->timing.validate_s += from.timing.validate_s;
  to->timing.ik_s += from.timing.ik_s;
  if (from.min_manipulability > 0) {
    to->min_manipulability = to->min_manipulability > 0
                                 ? std::min(to->min_manipulability, from.min_manipulability)
                                 : from.min_manipulability;
  }
}

// Keeps the failure of the attempt that got furthest (by segment order).
void KeepFailure(const Plan& attempt, int reached, int* best_reached, Plan* failure) {
  if (reached < *best_reached) return;
  *best_reached = reached;
  failure->outcome = attempt.outcome;
  failure->reason = attempt.reason;
  failure->failed_segment = attempt.failed_segment;
  failure->contact = attempt.contact;
}

std::vector<std::string> FixtureSolids(const MotionPlanner::Impl& impl) {
  std::vector<std::string> out;
  if (!impl.cell) return out;
  for (const auto& s : impl.cell->solids) {
    if (s.category == "fixture" || s.category == "pin") out.push_back(s.name);
  }
  return out;
}

}  // namespace

absl::StatusOr<Plan> MotionPlanner::PlanPick(const PlanPickRequest& request) const {
  const Impl& impl = *impl_;
  CELL_ASSIGN_OR_RETURN(Problem problem, internal::BuildProblem(impl, request.group, request.start,
                                                                request.scene, request.options));
  CELL_ASSIGN_OR_RETURN(int tip, internal::TipLink(impl, "", "tip_link"));
  CELL_ASSIGN_OR_RETURN(Eigen::VectorXd transfer,
                        internal::GroupPositions(impl, problem.group, request.goal.transfer_goal,
                                                 "goal.transfer_goal"));
  const PickGoal& goal = request.goal;
  if (!(goal.open_width >= 0)) return absl::InvalidArgumentError("goal.open_width must be >= 0");
  AttachedIn part = goal.part;
  if (part.link.empty()) part.link = "tcp";
  if (part.id.empty()) part.id = "held_part";
  {
    SceneGeometry probe;
    CELL_RETURN_IF_ERROR(internal::AttachObject(impl, part, "goal.part", &probe));
  }
  // The scenes of the steps: the part's points ignored from the descend on; the part attached
  // after the grasp (resting on the bin floor at the start of the lift).
  SceneIn descend_in = request.scene;
  for (uint32_t label : goal.part_cloud_labels) {
    descend_in.occupancy.ignore_labels.push_back(label);
  }
  SceneIn carry_in = descend_in;
  carry_in.attached.push_back(part);
  SceneIn lift_in = carry_in;
  // The part rests where it is picked from when the lift starts: on the bin floor, or (an
  // unload) on the fixture's plate and pins.
  if (impl.cell) lift_in.allowed_collisions.emplace_back(part.id, impl.cell->bin.solid);
  for (const std::string& solid : FixtureSolids(impl)) {
    lift_in.allowed_collisions.emplace_back(part.id, solid);
  }
  // The held part may brush the scene cloud on the straight lift out of the pile: its
  // neighbours touch it and the cloud's voxels reach into it. The robot's links stay checked
  // against the cloud, and the transfer checks the part too.
  lift_in.allowed_collisions.emplace_back(part.id, "occupancy");
  CELL_ASSIGN_OR_RETURN(Problem descend, internal::WithScene(impl, problem, descend_in));
  CELL_ASSIGN_OR_RETURN(Problem lift, internal::WithScene(impl, problem, lift_in));
  CELL_ASSIGN_OR_RETURN(Problem carry, internal::WithScene(impl, problem, carry_in));
  // The part hangs in the jaws by friction from the lift on: gentler limits (config).
  for (Problem* p : {&lift, &carry}) {
    p->limits.velocity *= impl.config.carry_velocity_scaling;
    p->limits.acceleration *= impl.config.carry_acceleration_scaling;
    p->limits.jerk *= impl.config.carry_acceleration_scaling;
  }

  Plan plan;
  plan.timing.setup_s = internal::Since(problem.t0);
  Eigen::VectorXd q_open = problem.q_start;
  internal::SetGripperWidth(impl, goal.open_width, &q_open);
  const auto tik = internal::Clock::now();
  Contact contact;
  bool any = false;
  std::vector<Eigen::VectorXd> candidates = internal::IkCandidates(
      impl, problem, q_open, tip, goal.X_base_tcp_pregrasp, 0, 0, 6, &contact, &any);
  plan.timing.ik_s = internal::Since(tik);
  Plan failure;
  failure.outcome = any ? Outcome::kGoalInCollision : Outcome::kNoIk;
  failure.failed_segment = "approach";
  failure.contact = any ? contact : Contact{};
  failure.reason = any ? "approach: every IK solution of the pre-grasp collides: " +
                             internal::DescribeContact(contact)
                       : "approach: no IK solution of the pre-grasp within the joint limits";
  int best = -1;
  for (size_t c = 0; c < candidates.size(); ++c) {
    if (problem.stop && problem.stop()) break;
    // Cartesian steps first (cheap, and they decide whether this IK branch works).
    Plan steps;
    if (!internal::PlanCartesianSegment(impl, descend, candidates[c], tip, {goal.X_base_tcp_grasp},
                                        request.cartesian, "descend", SegmentKind::kCartesian, 0,
                                        &steps, nullptr)) {
      KeepFailure(steps, 1, &best, &failure);
      continue;
    }
    const Eigen::VectorXd at_grasp = internal::PlanEnd(problem, steps, candidates[c]);
    if (!internal::PlanCartesianSegment(impl, lift, at_grasp, tip, {goal.X_base_tcp_lift},
                                        request.cartesian, "lift", SegmentKind::kCartesian, 0,
                                        &steps, nullptr)) {
      KeepFailure(steps, 2, &best, &failure);
      continue;
    }
    const Eigen::VectorXd lifted = internal::PlanEnd(problem, steps, at_grasp);
    Plan approach;
    const double left = problem.timeout_s - internal::Since(problem.t0);
    internal::StateChecker view = internal::ExactChecker(impl, problem, candidates[c]);
    // Hint: 15 cm further back along the approach line (out of the bin).
    const Eigen::Vector3d back =
        goal.X_base_tcp_pregrasp.translation() - goal.X_base_tcp_grasp.translation();
    std::optional<Eigen::VectorXd> via;
    if (back.norm() > 1e-6) {
      via = internal::RetreatVia(impl, problem, candidates[c], tip, back, 0.15);
    }
    if (!internal::PlanFreeSegment(impl, problem, q_open, view.GroupOf(candidates[c]), "approach",
                                   &approach, left / static_cast<double>(candidates.size() - c),
                                   via ? &*via : nullptr)) {
      KeepFailure(approach, 0, &best, &failure);
      continue;
    }
    Plan carry_plan;
    if (!internal::PlanFreeSegment(impl, carry, lifted, transfer, "transfer", &carry_plan)) {
      KeepFailure(carry_plan, 3, &best, &failure);
      continue;
    }
    plan.segments.clear();
    plan.segments.push_back(
        GripperSegment("open", GripperAction{false, goal.open_width, goal.close.speed, 0.0}));
    Append(&plan, std::move(approach));
    Append(&plan, std::move(steps));
    // "grasp" goes between the descend and the lift.
    plan.segments.insert(plan.segments.begin() + 3, GripperSegment("grasp", goal.close));
    Append(&plan, std::move(carry_plan));
    plan.outcome = Outcome::kSuccess;
    internal::FinishPlan(problem, &plan);
    return plan;
  }
  plan.outcome = failure.outcome;
  plan.reason = failure.reason;
  plan.failed_segment = failure.failed_segment;
  plan.contact = failure.contact;
  internal::FinishPlan(problem, &plan);
  return plan;
}

absl::StatusOr<Plan> MotionPlanner::PlanPlace(const PlanPlaceRequest& request) const {
  const Impl& impl = *impl_;
  CELL_ASSIGN_OR_RETURN(Problem problem, internal::BuildProblem(impl, request.group, request.start,
                                                                request.scene, request.options));
  CELL_ASSIGN_OR_RETURN(int tip, internal::TipLink(impl, "", "tip_link"));
  const PlaceGoal& goal = request.goal;
  const AttachedIn* held = nullptr;
  for (const auto& a : request.scene.attached) {
    if (a.id == goal.attached_object_id) held = &a;
  }
  if (held == nullptr) {
    return absl::InvalidArgumentError(absl::StrCat(
        "goal.attached_object_id = \"", goal.attached_object_id, "\" is not in scene.attached"));
  }
  if (!(goal.max_insertion_force > 0)) {
    return absl::InvalidArgumentError("goal.max_insertion_force must be > 0");
  }
  std::optional<Eigen::VectorXd> depart;
  if (!goal.depart_goal.name.empty()) {
    CELL_ASSIGN_OR_RETURN(depart, internal::GroupPositions(impl, problem.group, goal.depart_goal,
                                                           "goal.depart_goal"));
  }
  // Insert: the part may touch the fixture (the robot executes it compliantly).
  SceneIn insert_in = request.scene;
  for (const std::string& solid : FixtureSolids(impl)) {
    insert_in.allowed_collisions.emplace_back(held->id, solid);
  }
  CELL_ASSIGN_OR_RETURN(Problem insert, internal::WithScene(impl, problem, insert_in));
  const int link = impl.kinematics->LinkIndex(held->link);

  Plan plan;
  plan.timing.setup_s = internal::Since(problem.t0);
  const auto tik = internal::Clock::now();
  Contact contact;
  bool any = false;
  std::vector<Eigen::VectorXd> candidates = internal::IkCandidates(
      impl, problem, problem.q_start, tip, goal.X_base_tcp_preplace, 0, 0, 6, &contact, &any);
  plan.timing.ik_s = internal::Since(tik);
  Plan failure;
  failure.outcome = any ? Outcome::kGoalInCollision : Outcome::kNoIk;
  failure.failed_segment = "approach";
  failure.contact = any ? contact : Contact{};
  failure.reason = any ? "approach: every IK solution of the pre-place collides: " +
                             internal::DescribeContact(contact)
                       : "approach: no IK solution of the pre-place within the joint limits";
  int best = -1;
  for (size_t c = 0; c < candidates.size(); ++c) {
    if (problem.stop && problem.stop()) break;
    Plan steps;
    if (!internal::PlanCartesianSegment(impl, insert, candidates[c], tip, {goal.X_base_tcp_place},
                                        request.cartesian, "insert", SegmentKind::kCompliant,
                                        goal.max_insertion_force, &steps, nullptr)) {
      KeepFailure(steps, 1, &best, &failure);
      continue;
    }
    Eigen::VectorXd q = internal::PlanEnd(problem, steps, candidates[c]);
    internal::SetGripperWidth(impl, goal.release.width, &q);
    // Retreat: the part stays at its place pose as an obstacle the fingers may touch.
    SceneIn after = request.scene;
    after.attached.clear();
    for (const auto& a : request.scene.attached) {
      if (a.id != held->id) after.attached.push_back(a);
    }
    ObjectIn placed;
    placed.id = held->id;
    placed.frame = "base";
    placed.X_frame_object = impl.kinematics->LinkPose(q, link) * held->X_link_object;
    if (!held->part_type.empty()) {
      const model::PartType* type = impl.parts ? impl.parts->Find(held->part_type) : nullptr;
      model::PlacedShape mesh;
      mesh.shape.type = model::ShapeType::kMesh;
      mesh.shape.mesh_path = type ? type->mesh_stl : "";
      placed.shapes.push_back(mesh);
    } else {
      placed.shapes = held->shapes;
    }
    after.objects.push_back(placed);
    for (const std::string& l : held->touch_links) {
      after.allowed_collisions.emplace_back(l, held->id);
    }
    for (const std::string& solid : FixtureSolids(impl)) {
      after.allowed_collisions.emplace_back(held->id, solid);
    }
    CELL_ASSIGN_OR_RETURN(Problem retreat, internal::WithScene(impl, problem, after));
    Plan release;
    release.segments.push_back(GripperSegment("release", goal.release));
    if (!internal::PlanCartesianSegment(impl, retreat, q, tip, {goal.X_base_tcp_retreat},
                                        request.cartesian, "retreat", SegmentKind::kCartesian, 0,
                                        &release, nullptr)) {
      KeepFailure(release, 2, &best, &failure);
      continue;
    }
    Plan approach;
    const double left = problem.timeout_s - internal::Since(problem.t0);
    internal::StateChecker view = internal::ExactChecker(impl, problem, candidates[c]);
    const Eigen::Vector3d back =
        goal.X_base_tcp_preplace.translation() - goal.X_base_tcp_place.translation();
    std::optional<Eigen::VectorXd> via;
    if (back.norm() > 1e-6) {
      via = internal::RetreatVia(impl, problem, candidates[c], tip, back, 0.15);
    }
    if (!internal::PlanFreeSegment(
            impl, problem, problem.q_start, view.GroupOf(candidates[c]), "approach", &approach,
            left / static_cast<double>(candidates.size() - c), via ? &*via : nullptr)) {
      KeepFailure(approach, 0, &best, &failure);
      continue;
    }
    Plan depart_plan;
    if (depart) {
      const Eigen::VectorXd from = internal::PlanEnd(problem, release, q);
      if (!internal::PlanFreeSegment(impl, retreat, from, *depart, "depart", &depart_plan)) {
        KeepFailure(depart_plan, 3, &best, &failure);
        continue;
      }
    }
    Append(&plan, std::move(approach));
    Append(&plan, std::move(steps));
    Append(&plan, std::move(release));
    Append(&plan, std::move(depart_plan));
    plan.outcome = Outcome::kSuccess;
    internal::FinishPlan(problem, &plan);
    return plan;
  }
  plan.outcome = failure.outcome;
  plan.reason = failure.reason;
  plan.failed_segment = failure.failed_segment;
  plan.contact = failure.contact;
  internal::FinishPlan(problem, &plan);
  return plan;
}

}  // namespace cell::motion
