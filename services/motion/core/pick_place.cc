// PlanPick and PlanPlace: a whole pick or place as one request of named segments, each planned
// from where the previous one ends, in the scene as it will be at that step (the part's points
// ignored from the descend on, the part attached after the grasp, released at its place pose).
#include <set>

#include "absl/strings/str_cat.h"
#include "services/common/core/status_macros.h"
#include "services/motion/core/planner_impl.h"

namespace cell::motion {

using internal::Problem;

namespace {

// Rebuilds the problem's scene and checker from a modified request scene.
absl::Status Rescene(const MotionPlanner::Impl& impl, const SceneIn& scene, Problem* problem) {
  Eigen::Isometry3d X_world_base;
  CELL_ASSIGN_OR_RETURN(SceneGeometry geometry, internal::BuildScene(impl, scene, &X_world_base));
  CELL_ASSIGN_OR_RETURN(auto checker, CollisionChecker::Create(*impl.collision_model, geometry));
  problem->scene = std::move(geometry);
  problem->checker = std::move(checker);
  return absl::OkStatus();
}

Segment GripperSegment(const std::string& name, const GripperAction& action) {
  Segment s;
  s.name = name;
  s.kind = SegmentKind::kGripper;
  s.gripper = action;
  return s;
}

bool IkGoal(const MotionPlanner::Impl& impl, const Problem& problem, const Eigen::VectorXd& q,
            int tip, const Eigen::Isometry3d& X, const std::string& segment, Plan* plan,
            Eigen::VectorXd* goal_group) {
  Contact contact;
  bool any = false;
  auto goal = internal::NearestIk(impl, problem, q, tip, X, 0, 0, &contact, &any);
  if (!goal) {
    plan->outcome = any ? Outcome::kGoalInCollision : Outcome::kNoIk;
    plan->failed_segment = segment;
    plan->contact = any ? contact : Contact{};
    plan->reason =
        segment + (any ? ": every IK solution collides: " + internal::DescribeContact(contact)
                       : ": no IK solution within the joint limits");
    return false;
  }
  goal_group->resize(static_cast<int>(problem.group.size()));
  for (size_t i = 0; i < problem.group.size(); ++i) (*goal_group)[i] = (*goal)[problem.group[i]];
  return true;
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
  Plan plan;
  plan.timing.setup_s = internal::Since(problem.t0);
  Eigen::VectorXd q = problem.q_start;
  internal::SetGripperWidth(impl, goal.open_width, &q);
  plan.segments.push_back(
      GripperSegment("open", GripperAction{false, goal.open_width, goal.close.speed, 0.0}));
  auto done = [&](bool ok) {
    if (ok) plan.outcome = Outcome::kSuccess;
    internal::FinishPlan(problem, &plan);
    return plan;
  };
  Eigen::VectorXd pregrasp;
  if (!IkGoal(impl, problem, q, tip, goal.X_base_tcp_pregrasp, "approach", &plan, &pregrasp) ||
      !internal::PlanFreeSegment(impl, problem, q, pregrasp, "approach", &plan)) {
    return done(false);
  }
  q = internal::PlanEnd(problem, plan, q);
  // Descend: the part's points are no obstacle any more.
  SceneIn scene = request.scene;
  for (uint32_t label : goal.part_cloud_labels) scene.occupancy.ignore_labels.push_back(label);
  CELL_RETURN_IF_ERROR(Rescene(impl, scene, &problem));
  if (!internal::PlanCartesianSegment(impl, problem, q, tip, {goal.X_base_tcp_grasp},
                                      request.cartesian, "descend", SegmentKind::kCartesian, 0,
                                      &plan, nullptr)) {
    return done(false);
  }
  q = internal::PlanEnd(problem, plan, q);
  plan.segments.push_back(GripperSegment("grasp", goal.close));
  // Lift with the part attached; it may rest on the bin's floor at the start.
  scene.attached.push_back(part);
  SceneIn lift_scene = scene;
  if (impl.cell) lift_scene.allowed_collisions.emplace_back(part.id, impl.cell->bin.solid);
  CELL_RETURN_IF_ERROR(Rescene(impl, lift_scene, &problem));
  if (!internal::PlanCartesianSegment(impl, problem, q, tip, {goal.X_base_tcp_lift},
                                      request.cartesian, "lift", SegmentKind::kCartesian, 0, &plan,
                                      nullptr)) {
    return done(false);
  }
  q = internal::PlanEnd(problem, plan, q);
  CELL_RETURN_IF_ERROR(Rescene(impl, scene, &problem));
  return done(internal::PlanFreeSegment(impl, problem, q, transfer, "transfer", &plan));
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
  Plan plan;
  plan.timing.setup_s = internal::Since(problem.t0);
  auto done = [&](bool ok) {
    if (ok) plan.outcome = Outcome::kSuccess;
    internal::FinishPlan(problem, &plan);
    return plan;
  };
  Eigen::VectorXd q = problem.q_start;
  Eigen::VectorXd preplace;
  if (!IkGoal(impl, problem, q, tip, goal.X_base_tcp_preplace, "approach", &plan, &preplace) ||
      !internal::PlanFreeSegment(impl, problem, q, preplace, "approach", &plan)) {
    return done(false);
  }
  q = internal::PlanEnd(problem, plan, q);
  // Insert: the part may touch the fixture (the robot executes it compliantly).
  SceneIn scene = request.scene;
  for (const std::string& solid : FixtureSolids(impl)) {
    scene.allowed_collisions.emplace_back(held->id, solid);
  }
  CELL_RETURN_IF_ERROR(Rescene(impl, scene, &problem));
  if (!internal::PlanCartesianSegment(impl, problem, q, tip, {goal.X_base_tcp_place},
                                      request.cartesian, "insert", SegmentKind::kCompliant,
                                      goal.max_insertion_force, &plan, nullptr)) {
    return done(false);
  }
  q = internal::PlanEnd(problem, plan, q);
  plan.segments.push_back(GripperSegment("release", goal.release));
  internal::SetGripperWidth(impl, goal.release.width, &q);
  // Retreat: the part stays at its place pose as an obstacle the fingers may touch.
  SceneIn after = request.scene;
  after.attached.clear();
  for (const auto& a : request.scene.attached) {
    if (a.id != held->id) after.attached.push_back(a);
  }
  const int link = impl.kinematics->LinkIndex(held->link);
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
  for (const std::string& l : held->touch_links) after.allowed_collisions.emplace_back(l, held->id);
  for (const std::string& solid : FixtureSolids(impl)) {
    after.allowed_collisions.emplace_back(held->id, solid);
  }
  CELL_RETURN_IF_ERROR(Rescene(impl, after, &problem));
  if (!internal::PlanCartesianSegment(impl, problem, q, tip, {goal.X_base_tcp_retreat},
                                      request.cartesian, "retreat", SegmentKind::kCartesian, 0,
                                      &plan, nullptr)) {
    return done(false);
  }
  if (depart) {
    q = internal::PlanEnd(problem, plan, q);
    return done(internal::PlanFreeSegment(impl, problem, q, *depart, "depart", &plan));
  }
  return done(true);
}

}  // namespace cell::motion
