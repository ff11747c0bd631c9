// GrpcCellPort: where a held part can be put (GraspPlanner.PlanPlacement) and the place motion
// (MotionPlanner.PlanPlace), shared by the pick's placement check, Load and PlaceOnConveyor.
#include "services/common/core/status_macros.h"
#include "services/supervisor/grpc/grpc_cell_port_internal.h"

namespace cell::supervisor {

using internal::kGrasp;
using internal::kMotion;
using internal::Unary;

// Whether the part held as `g` holds it can be put where it goes next (`check`): PlanPlacement
// at the nominal cnc stop, from the safe pose, the door open. "" when it can, else why not.
absl::StatusOr<std::string> GrpcCellPort::Impl::PlacementCheck(const gpb::Grasp& g,
                                                               PickPlacementCheck check,
                                                               const StopFn& stop) {
  Impl& m = *this;
  const model::Station* cnc = m.cell.FindStation(m.o.cnc_station);
  const Eigen::Isometry3d X_B_W = cnc->X_W_base.inverse();
  gpb::PlanPlacementRequest request;
  request.set_part_type(g.part_type());
  *request.mutable_x_tcp_part() = g.x_tcp_part();
  request.set_grasp_width(g.grasp_width());
  CELL_ASSIGN_OR_RETURN(*request.mutable_start(), m.NamedPose(m.o.safe_pose));
  if (check == PickPlacementCheck::kFixture) {
    request.mutable_fixture()->set_fixture_id(m.cell.fixture.solid);
    internal::PoseToProto(X_B_W * m.cell.fixture.X_W_fixture,
                          request.mutable_fixture()->mutable_x_base_fixture());
  } else {
    // The belt's place frame turned as PlaceOnConveyor turns it for a part held at safe.
    CELL_ASSIGN_OR_RETURN(
        const Eigen::Isometry3d X_T_P,
        internal::PoseFromProto(g.x_tcp_part(), g.has_x_tcp_part(), "grasp x_tcp_part"));
    CELL_ASSIGN_OR_RETURN(
        const Eigen::Isometry3d X_B_T_safe,
        m.robot.ForwardKinematics(m.robot.named_poses().at(m.o.safe_pose), "tcp"));
    const Eigen::Isometry3d X_B_place = X_B_W * m.ConveyorPlaceFrame();
    const double yaw =
        internal::YawClosestTo(X_B_place.linear(), X_T_P.inverse().linear(), X_B_T_safe.linear());
    internal::PoseToProto(X_B_place * Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()),
                          request.mutable_conveyor()->mutable_x_base_conveyor());
    request.mutable_conveyor()->set_release_height(m.o.conveyor_release_height);
  }
  request.mutable_gripper()->set_gripper_id(m.o.gripper_id);
  request.mutable_start()->add_names(m.o.finger_joint);
  request.mutable_start()->add_positions(g.grasp_width() / 2);
  mpb::PlanningScene* scene = request.mutable_scene();
  internal::PoseToProto(cnc->X_W_base, scene->mutable_x_world_base());
  mpb::ArticulationState* door = scene->add_articulations();
  door->set_name(m.cell.door.solid);
  door->set_position(m.cell.door.travel);
  mpb::AttachedObject* a = scene->add_attached();
  a->set_id(internal::kHeldPartId);
  a->set_link("tcp");
  a->set_part_type(g.part_type());
  *a->mutable_pose() = g.x_tcp_part();
  for (const std::string& l : m.o.finger_links) a->add_touch_links(l);
  scene->set_gripper_width(g.grasp_width());
  CELL_ASSIGN_OR_RETURN(
      const gpb::PlanPlacementResponse placed,
      Unary(kGrasp, "PlanPlacement", *m.grasp, &gpb::GraspPlanner::Stub::PlanPlacement, request,
            m.o.grasp_deadline_s, stop, &m.compute_s));
  if (placed.outcome() == gpb::PLACEMENT_OUTCOME_OK) return std::string();
  return placed.message();
}

// Plans the place of the held part at `placement` (the grasp planner's), the release raised by
// `raise` (m) against the insertion direction; "" in *why when planned.
absl::StatusOr<std::optional<mpb::MotionPlan>> GrpcCellPort::Impl::PlanPlace(
    const gpb::Placement& placement, double raise, const StopFn& stop, std::string* why) {
  Impl& m = *this;
  CELL_ASSIGN_OR_RETURN(const rpb::RobotState state, m.State());
  mpb::PlanPlaceRequest request;
  request.set_group(m.o.group);
  *request.mutable_start() = m.StartOf(state);
  mpb::PlaceGoal* goal = request.mutable_goal();
  *goal->mutable_x_base_tcp_preplace() = placement.x_base_tcp_preplace();
  *goal->mutable_x_base_tcp_place() = placement.x_base_tcp_place();
  *goal->mutable_x_base_tcp_retreat() = placement.x_base_tcp_retreat();
  if (raise > 0) {
    cpb::Vector3* p = goal->mutable_x_base_tcp_place()->mutable_translation();
    const cpb::Vector3& d = placement.insertion_direction();
    p->set_x(p->x() - raise * d.x());
    p->set_y(p->y() - raise * d.y());
    p->set_z(p->z() - raise * d.z());
  }
  mpb::GripperCommand* release = goal->mutable_release();
  release->set_close(false);
  release->set_width(placement.release_width());
  release->set_speed(m.o.close_speed);
  release->set_force(m.o.open_force);
  goal->set_max_insertion_force(
      placement.max_insertion_force() > 0 ? placement.max_insertion_force() : 40.0);
  goal->set_attached_object_id(internal::kHeldPartId);
  CELL_ASSIGN_OR_RETURN(*goal->mutable_depart_goal(), m.NamedPose(m.o.safe_pose));
  CELL_ASSIGN_OR_RETURN(*request.mutable_scene(), m.Scene());
  *request.mutable_options() = m.Planning(m.o.place_plan_budget_s);
  CELL_ASSIGN_OR_RETURN(
      mpb::PlanPlaceResponse planned,
      Unary(kMotion, "PlanPlace", *m.motion, &mpb::MotionPlanner::Stub::PlanPlace, request,
            m.PlanDeadline(m.o.place_plan_budget_s), stop, &m.compute_s));
  if (planned.plan().outcome() != mpb::PLAN_OUTCOME_SUCCESS) {
    *why = absl::StrCat("no place motion: ", internal::OutcomeName(planned.plan().outcome()),
                        " at '", planned.plan().failed_segment(), "': ", planned.plan().reason());
    return std::optional<mpb::MotionPlan>();
  }
  why->clear();
  return std::optional<mpb::MotionPlan>(std::move(*planned.mutable_plan()));
}

// PlanPlacement of the held part at `target` (fixture or conveyor, set by the caller).
absl::StatusOr<gpb::PlanPlacementResponse> GrpcCellPort::Impl::Placement(
    gpb::PlanPlacementRequest request, const StopFn& stop) {
  Impl& m = *this;
  CELL_ASSIGN_OR_RETURN(const rpb::RobotState state, m.State());
  request.set_part_type(m.held->part_type);
  internal::PoseToProto(m.held->X_T_P, request.mutable_x_tcp_part());
  request.set_grasp_width(m.held->width);
  request.mutable_gripper()->set_gripper_id(m.o.gripper_id);
  *request.mutable_start() = m.StartOf(state);
  CELL_ASSIGN_OR_RETURN(*request.mutable_scene(), m.Scene());
  return Unary(kGrasp, "PlanPlacement", *m.grasp, &gpb::GraspPlanner::Stub::PlanPlacement, request,
               m.o.grasp_deadline_s, stop, &m.compute_s);
}

}  // namespace cell::supervisor
