// Conversions of convert.h for the seven requests of cell.motion.v1.MotionPlanner.
#include <set>

#include "absl/strings/str_cat.h"
#include "services/common/core/status_macros.h"
#include "services/motion/grpc/convert.h"
#include "services/motion/grpc/convert_util.h"

namespace cell::motion {
namespace {

namespace cpb = ::cell::common::v1;
namespace mpb = ::cell::motion::v1;
using internal::At;
using internal::CheckNonNegative;
using internal::CheckPositive;
using internal::Sub;

absl::StatusOr<GripperAction> GripperFromProto(const mpb::GripperCommand& command,
                                               const std::string& field) {
  CELL_RETURN_IF_ERROR(CheckNonNegative(Sub(field, "width"), command.width()));
  CELL_RETURN_IF_ERROR(CheckNonNegative(Sub(field, "speed"), command.speed()));
  CELL_RETURN_IF_ERROR(CheckNonNegative(Sub(field, "force"), command.force()));
  GripperAction out;
  out.close = command.close();
  out.width = command.width();
  out.speed = command.speed();
  out.force = command.force();
  return out;
}

/// A joint goal that must be given (at least one name).
absl::StatusOr<JointStateIn> RequiredJointsFromProto(const cpb::JointState& state,
                                                     const std::string& field) {
  if (state.names().empty()) {
    return absl::InvalidArgumentError(
        absl::StrCat(field, " is unset (joint positions by name are required)"));
  }
  return JointStateFromProto(state, field);
}

/// The ids the scene already uses, for the uniqueness of a pick's part id.
std::set<std::string> SceneIds(const mpb::PlanningScene& scene) {
  std::set<std::string> ids;
  for (const mpb::CollisionObject& o : scene.objects()) ids.insert(o.id());
  for (const mpb::AttachedObject& a : scene.attached()) ids.insert(a.id());
  return ids;
}

}  // namespace

absl::StatusOr<PlanToJointsRequest> PlanToJointsFromProto(const mpb::PlanToJointsRequest& request,
                                                          const ConvertContext& context) {
  PlanToJointsRequest out;
  out.group = request.group();
  CELL_ASSIGN_OR_RETURN(out.start, JointStateFromProto(request.start(), "start"));
  CELL_ASSIGN_OR_RETURN(out.goal, JointStateFromProto(request.goal(), "goal"));
  CELL_ASSIGN_OR_RETURN(out.scene, SceneFromProto(request.scene(), "scene", context));
  CELL_ASSIGN_OR_RETURN(out.options, PlanningOptionsFromProto(request.options(), "options"));
  return out;
}

absl::StatusOr<PlanToPoseRequest> PlanToPoseFromProto(const mpb::PlanToPoseRequest& request,
                                                      const ConvertContext& context) {
  PlanToPoseRequest out;
  out.group = request.group();
  CELL_ASSIGN_OR_RETURN(out.start, JointStateFromProto(request.start(), "start"));
  out.tip_link = request.tip_link();
  CELL_ASSIGN_OR_RETURN(out.X_base_tip, RequiredPoseFromProto(request.has_x_base_tip(),
                                                              request.x_base_tip(), "x_base_tip"));
  CELL_RETURN_IF_ERROR(CheckNonNegative("position_tolerance", request.position_tolerance()));
  CELL_RETURN_IF_ERROR(CheckNonNegative("rotation_tolerance", request.rotation_tolerance()));
  out.position_tolerance = request.position_tolerance();
  out.rotation_tolerance = request.rotation_tolerance();
  CELL_ASSIGN_OR_RETURN(out.scene, SceneFromProto(request.scene(), "scene", context));
  CELL_ASSIGN_OR_RETURN(out.options, PlanningOptionsFromProto(request.options(), "options"));
  return out;
}

absl::StatusOr<PlanCartesianRequest> PlanCartesianFromProto(
    const mpb::PlanCartesianRequest& request, const ConvertContext& context) {
  PlanCartesianRequest out;
  out.group = request.group();
  CELL_ASSIGN_OR_RETURN(out.start, JointStateFromProto(request.start(), "start"));
  out.tip_link = request.tip_link();
  if (request.waypoints().empty()) {
    return absl::InvalidArgumentError("waypoints is empty (at least one X_base_tip waypoint)");
  }
  for (int i = 0; i < request.waypoints_size(); ++i) {
    CELL_ASSIGN_OR_RETURN(Eigen::Isometry3d X_base_tip,
                          PoseFromProto(request.waypoints(i), At("waypoints", i)));
    out.waypoints.push_back(X_base_tip);
  }
  CELL_ASSIGN_OR_RETURN(out.cartesian, CartesianOptionsFromProto(request.cartesian(), "cartesian"));
  CELL_RETURN_IF_ERROR(CheckNonNegative("max_contact_force", request.max_contact_force()));
  out.max_contact_force = request.max_contact_force();
  CELL_ASSIGN_OR_RETURN(out.scene, SceneFromProto(request.scene(), "scene", context));
  CELL_ASSIGN_OR_RETURN(out.options, PlanningOptionsFromProto(request.options(), "options"));
  return out;
}

absl::StatusOr<PlanPickRequest> PlanPickFromProto(const mpb::PlanPickRequest& request,
                                                  const ConvertContext& context) {
  PlanPickRequest out;
  out.group = request.group();
  CELL_ASSIGN_OR_RETURN(out.start, JointStateFromProto(request.start(), "start"));
  const mpb::PickGoal& g = request.goal();
  PickGoal& goal = out.goal;
  CELL_ASSIGN_OR_RETURN(goal.X_base_tcp_pregrasp,
                        RequiredPoseFromProto(g.has_x_base_tcp_pregrasp(), g.x_base_tcp_pregrasp(),
                                              "goal.x_base_tcp_pregrasp"));
  CELL_ASSIGN_OR_RETURN(goal.X_base_tcp_grasp,
                        RequiredPoseFromProto(g.has_x_base_tcp_grasp(), g.x_base_tcp_grasp(),
                                              "goal.x_base_tcp_grasp"));
  CELL_ASSIGN_OR_RETURN(
      goal.X_base_tcp_lift,
      RequiredPoseFromProto(g.has_x_base_tcp_lift(), g.x_base_tcp_lift(), "goal.x_base_tcp_lift"));
  CELL_ASSIGN_OR_RETURN(goal.transfer_goal,
                        RequiredJointsFromProto(g.transfer_goal(), "goal.transfer_goal"));
  CELL_RETURN_IF_ERROR(CheckNonNegative("goal.open_width", g.open_width()));
  goal.open_width = g.open_width();
  CELL_ASSIGN_OR_RETURN(goal.close, GripperFromProto(g.close(), "goal.close"));
  if (!g.has_part()) {
    return absl::InvalidArgumentError("goal.part is unset (the part as it will be held)");
  }
  std::set<std::string> ids = SceneIds(request.scene());
  CELL_ASSIGN_OR_RETURN(goal.part,
                        internal::AttachedFromProto(g.part(), "goal.part", context, &ids));
  if (goal.part.link.empty()) goal.part.link = "tcp";  // PickGoal.part: held at the tcp
  goal.part_cloud_labels.assign(g.part_cloud_labels().begin(), g.part_cloud_labels().end());
  CELL_ASSIGN_OR_RETURN(out.cartesian, CartesianOptionsFromProto(request.cartesian(), "cartesian"));
  CELL_ASSIGN_OR_RETURN(out.scene, SceneFromProto(request.scene(), "scene", context));
  CELL_ASSIGN_OR_RETURN(out.options, PlanningOptionsFromProto(request.options(), "options"));
  return out;
}

absl::StatusOr<PlanPlaceRequest> PlanPlaceFromProto(const mpb::PlanPlaceRequest& request,
                                                    const ConvertContext& context) {
  PlanPlaceRequest out;
  out.group = request.group();
  CELL_ASSIGN_OR_RETURN(out.start, JointStateFromProto(request.start(), "start"));
  const mpb::PlaceGoal& g = request.goal();
  PlaceGoal& goal = out.goal;
  CELL_ASSIGN_OR_RETURN(goal.X_base_tcp_preplace,
                        RequiredPoseFromProto(g.has_x_base_tcp_preplace(), g.x_base_tcp_preplace(),
                                              "goal.x_base_tcp_preplace"));
  CELL_ASSIGN_OR_RETURN(goal.X_base_tcp_place,
                        RequiredPoseFromProto(g.has_x_base_tcp_place(), g.x_base_tcp_place(),
                                              "goal.x_base_tcp_place"));
  CELL_ASSIGN_OR_RETURN(goal.X_base_tcp_retreat,
                        RequiredPoseFromProto(g.has_x_base_tcp_retreat(), g.x_base_tcp_retreat(),
                                              "goal.x_base_tcp_retreat"));
  CELL_ASSIGN_OR_RETURN(goal.release, GripperFromProto(g.release(), "goal.release"));
  CELL_RETURN_IF_ERROR(CheckPositive("goal.max_insertion_force", g.max_insertion_force()));
  goal.max_insertion_force = g.max_insertion_force();
  if (g.attached_object_id().empty()) {
    return absl::InvalidArgumentError(
        "goal.attached_object_id is empty (the id of the held object in scene.attached)");
  }
  goal.attached_object_id = g.attached_object_id();
  CELL_ASSIGN_OR_RETURN(goal.depart_goal, JointStateFromProto(g.depart_goal(), "goal.depart_goal"));
  CELL_ASSIGN_OR_RETURN(out.cartesian, CartesianOptionsFromProto(request.cartesian(), "cartesian"));
  CELL_ASSIGN_OR_RETURN(out.scene, SceneFromProto(request.scene(), "scene", context));
  CELL_ASSIGN_OR_RETURN(out.options, PlanningOptionsFromProto(request.options(), "options"));
  return out;
}

absl::StatusOr<ComputeIkRequest> ComputeIkFromProto(const mpb::ComputeIkRequest& request,
                                                    const ConvertContext& context) {
  ComputeIkRequest out;
  out.group = request.group();
  out.tip_link = request.tip_link();
  CELL_ASSIGN_OR_RETURN(out.seed, JointStateFromProto(request.seed(), "seed"));
  if (request.targets().empty()) {
    return absl::InvalidArgumentError("targets is empty (at least one IkTarget)");
  }
  for (int i = 0; i < request.targets_size(); ++i) {
    const mpb::IkTarget& t = request.targets(i);
    const std::string f = At("targets", i);
    IkTargetIn target;
    CELL_ASSIGN_OR_RETURN(
        target.X_base_tip,
        RequiredPoseFromProto(t.has_x_base_tip(), t.x_base_tip(), Sub(f, "x_base_tip")));
    CELL_RETURN_IF_ERROR(CheckNonNegative(Sub(f, "position_tolerance"), t.position_tolerance()));
    CELL_RETURN_IF_ERROR(CheckNonNegative(Sub(f, "rotation_tolerance"), t.rotation_tolerance()));
    target.position_tolerance = t.position_tolerance();
    target.rotation_tolerance = t.rotation_tolerance();
    // Count and limits are the core's to check (it knows the group); finiteness is here.
    for (int k = 0; k < t.seed_positions_size(); ++k) {
      CELL_RETURN_IF_ERROR(
          internal::CheckFinite(At(Sub(f, "seed_positions"), k), t.seed_positions(k)));
    }
    target.seed_positions.assign(t.seed_positions().begin(), t.seed_positions().end());
    CELL_RETURN_IF_ERROR(CheckNonNegative(Sub(f, "gripper_width"), t.gripper_width()));
    target.gripper_width = t.gripper_width();
    out.targets.push_back(target);
  }
  if (request.max_solutions() > kMaxIkSolutions) {
    return internal::Invalid("max_solutions", request.max_solutions(),
                             absl::StrCat("must be <= ", kMaxIkSolutions, " (0 means 1)"));
  }
  out.max_solutions = request.max_solutions() == 0 ? 1 : request.max_solutions();
  if (request.restarts() > kMaxIkRestarts) {
    return internal::Invalid("restarts", request.restarts(),
                             absl::StrCat("must be <= ", kMaxIkRestarts, " (0 means configured)"));
  }
  out.restarts = request.restarts();
  if (request.has_scene()) {
    CELL_ASSIGN_OR_RETURN(out.scene, SceneFromProto(request.scene(), "scene", context));
  }
  return out;
}

absl::StatusOr<CheckTrajectoryRequest> CheckTrajectoryFromProto(
    const mpb::CheckTrajectoryRequest& request, const ConvertContext& context) {
  CheckTrajectoryRequest out;
  CELL_ASSIGN_OR_RETURN(out.trajectory, TrajectoryFromProto(request.trajectory(), "trajectory"));
  CELL_ASSIGN_OR_RETURN(out.fixed_joints,
                        JointStateFromProto(request.fixed_joints(), "fixed_joints"));
  CELL_ASSIGN_OR_RETURN(out.scene, SceneFromProto(request.scene(), "scene", context));
  CELL_RETURN_IF_ERROR(internal::CheckZeroOrInHalfOpen("validation_step", request.validation_step(),
                                                       0.005, "0.005 m"));
  out.validation_step = request.validation_step();
  out.check_dynamics_limits = request.check_dynamics_limits();
  return out;
}

}  // namespace cell::motion
