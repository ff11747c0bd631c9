// Conversions of convert.h for trajectory execution, the gripper, walking, the dynamics model
// and the payload.
#include <cmath>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_join.h"
#include "sim/grpc/convert.h"

namespace cell::sim {
namespace {

namespace cpb = ::cell::common::v1;
namespace rpb = ::cell::robot::v1;
using internal::IndexOf;

}  // namespace

// --- Motion ---------------------------------------------------------------------------------

absl::StatusOr<JointTrajectory> TrajectoryFromProto(const cpb::JointTrajectory& trajectory,
                                                    const model::RobotModel& robot) {
  JointTrajectory out;
  out.joint_names.assign(trajectory.joint_names().begin(), trajectory.joint_names().end());
  for (const cpb::JointTrajectoryPoint& p : trajectory.points()) {
    TrajectoryPoint point;
    point.time_from_start = p.time_from_start_s();
    point.positions.assign(p.positions().begin(), p.positions().end());
    point.velocities.assign(p.velocities().begin(), p.velocities().end());
    point.accelerations.assign(p.accelerations().begin(), p.accelerations().end());
    out.points.push_back(std::move(point));
  }
  // The core checks everything but the acceleration limits. Malformed points (wrong sizes,
  // unknown names, NaN) are left to it, so its message names them.
  for (size_t p = 0; p < out.points.size(); ++p) {
    const std::vector<double>& a = out.points[p].accelerations;
    if (a.size() != out.joint_names.size()) continue;
    for (size_t j = 0; j < a.size(); ++j) {
      const model::Joint* joint = robot.FindJoint(out.joint_names[j]);
      if (joint == nullptr || joint->limits.acceleration <= 0) continue;
      if (std::abs(a[j]) > joint->limits.acceleration * (1 + 1e-9)) {
        return absl::InvalidArgumentError(
            absl::StrCat("trajectory.points[", p, "].accelerations[", j, "] (", joint->name,
                         ") = ", a[j], " exceeds the limit ", joint->limits.acceleration));
      }
    }
  }
  return out;
}

absl::StatusOr<ExecutionOptions> ExecutionOptionsFromProto(
    const rpb::ExecuteTrajectoryRequest& request) {
  ExecutionOptions o;
  o.id = request.trajectory_id();
  o.speed_scaling = request.speed_scaling() == 0 ? 1.0 : request.speed_scaling();
  o.progress_rate_hz = request.progress_rate_hz() == 0 ? 50.0 : request.progress_rate_hz();
  const rpb::ExecutionTolerances& t = request.tolerances();
  for (auto [name, v] : {std::pair{"start_tolerance", t.start_tolerance()},
                         std::pair{"path_tolerance", t.path_tolerance()},
                         std::pair{"goal_tolerance", t.goal_tolerance()},
                         std::pair{"goal_time_tolerance_s", t.goal_time_tolerance_s()}}) {
    if (!std::isfinite(v) || v < 0) {
      return absl::InvalidArgumentError(
          absl::StrCat("tolerances.", name, " = ", v, " must be finite and >= 0"));
    }
  }
  o.start_tolerance = t.start_tolerance();
  o.path_tolerance = t.path_tolerance();
  o.goal_tolerance = t.goal_tolerance();
  o.goal_time_tolerance_s = t.goal_time_tolerance_s();
  o.feedforward = request.feedforward();
  o.stop_on_object_lost = request.stop_on_object_lost();
  if (request.has_compliance()) {
    const rpb::Compliance& c = request.compliance();
    for (auto [name, v] : {std::pair{"stiffness_translation.x", c.stiffness_translation().x()},
                           std::pair{"stiffness_translation.y", c.stiffness_translation().y()},
                           std::pair{"stiffness_translation.z", c.stiffness_translation().z()},
                           std::pair{"stiffness_rotation.x", c.stiffness_rotation().x()},
                           std::pair{"stiffness_rotation.y", c.stiffness_rotation().y()},
                           std::pair{"stiffness_rotation.z", c.stiffness_rotation().z()},
                           std::pair{"max_force", c.max_force()}}) {
      if (!std::isfinite(v) || v <= 0) {
        return absl::InvalidArgumentError(
            absl::StrCat("compliance.", name, " = ", v, " must be finite and > 0"));
      }
    }
    return absl::UnimplementedError(
        "compliance: the simulated robot tracks trajectories stiffly; impedance control is not "
        "available yet");
  }
  return o;
}

namespace {

rpb::ExecutionOutcome OutcomeToProto(ExecutionOutcome outcome) {
  switch (outcome) {
    case ExecutionOutcome::kRunning:
      return rpb::EXECUTION_OUTCOME_UNSPECIFIED;
    case ExecutionOutcome::kSucceeded:
      return rpb::EXECUTION_OUTCOME_SUCCEEDED;
    case ExecutionOutcome::kCancelled:
      return rpb::EXECUTION_OUTCOME_CANCELLED;
    case ExecutionOutcome::kSafetyStop:
      return rpb::EXECUTION_OUTCOME_SAFETY_STOP;
    case ExecutionOutcome::kWatchdogRetreat:
      return rpb::EXECUTION_OUTCOME_WATCHDOG_RETREAT;
    case ExecutionOutcome::kTrackingError:
      return rpb::EXECUTION_OUTCOME_TRACKING_ERROR;
    case ExecutionOutcome::kContactForceLimit:
      return rpb::EXECUTION_OUTCOME_CONTACT_FORCE_LIMIT;
    case ExecutionOutcome::kObjectLost:
      return rpb::EXECUTION_OUTCOME_OBJECT_LOST;
    case ExecutionOutcome::kGoalNotReached:
      return rpb::EXECUTION_OUTCOME_GOAL_NOT_REACHED;
  }
  return rpb::EXECUTION_OUTCOME_UNSPECIFIED;
}

}  // namespace

void ProgressToProto(const ExecutionProgress& p, rpb::ExecuteTrajectoryProgress* out) {
  out->set_trajectory_id(p.id);
  out->set_time_from_start_s(p.time_from_start);
  out->set_duration_s(p.duration);
  cpb::JointState* actual = out->mutable_actual();
  actual->mutable_names()->Add(p.joint_names.begin(), p.joint_names.end());
  actual->mutable_positions()->Add(p.positions.begin(), p.positions.end());
  actual->mutable_velocities()->Add(p.velocities.begin(), p.velocities.end());
  actual->mutable_efforts()->Add(p.efforts.begin(), p.efforts.end());
  StampToProto(p.sim_time, actual->mutable_stamp());
  out->mutable_joint_error()->Add(p.joint_error.begin(), p.joint_error.end());
  out->set_max_joint_error(p.max_joint_error);
  out->set_tcp_error(p.tcp_error);
  out->set_max_tcp_error(p.max_tcp_error);
  out->set_tcp_rotation_error(p.tcp_rotation_error);
  out->set_object_held(p.object_held);
  out->set_done(p.done);
  out->set_outcome(p.done ? OutcomeToProto(p.outcome) : rpb::EXECUTION_OUTCOME_UNSPECIFIED);
  out->set_message(p.message);
  StampToProto(p.sim_time, out->mutable_stamp());
}

absl::StatusOr<GripperCommand> GripperCommandFromProto(const rpb::GripperRequest& request) {
  GripperCommand c;
  switch (request.action()) {
    case rpb::GRIPPER_ACTION_OPEN:
      c.action = GripperAction::kOpen;
      break;
    case rpb::GRIPPER_ACTION_CLOSE:
      c.action = GripperAction::kClose;
      break;
    default:
      return absl::InvalidArgumentError(
          absl::StrCat("action = ", rpb::GripperAction_Name(request.action()), " (",
                       static_cast<int>(request.action()),
                       "): GRIPPER_ACTION_OPEN or GRIPPER_ACTION_CLOSE required"));
  }
  c.width = request.width();
  c.speed = request.speed();
  c.force = request.force();
  return c;
}

void GripperResultToProto(const GripperResult& r, rpb::GripperResponse* out) {
  switch (r.outcome) {
    case GripperOutcome::kWidthReached:
      out->set_outcome(rpb::GRIPPER_OUTCOME_WIDTH_REACHED);
      break;
    case GripperOutcome::kObjectGripped:
      out->set_outcome(rpb::GRIPPER_OUTCOME_OBJECT_GRIPPED);
      break;
    case GripperOutcome::kNoObject:
      out->set_outcome(rpb::GRIPPER_OUTCOME_NO_OBJECT);
      break;
    case GripperOutcome::kObstructed:
      out->set_outcome(rpb::GRIPPER_OUTCOME_OBSTRUCTED);
      break;
  }
  out->set_object_held(r.object_held);
  out->set_width(r.width);
  out->set_force(r.force);
  out->set_duration_s(r.duration);
  StampToProto(r.sim_time, out->mutable_stamp());
}

void WalkResultToProto(const WalkResult& r, const std::string& message, double sim_time,
                       rpb::WalkResponse* out) {
  switch (r.outcome) {
    case WalkOutcome::kArrived:
      out->set_outcome(rpb::WALK_OUTCOME_ARRIVED);
      break;
    case WalkOutcome::kSafetyStop:
      out->set_outcome(rpb::WALK_OUTCOME_SAFETY_STOP);
      break;
    case WalkOutcome::kWatchdogRetreat:
      out->set_outcome(rpb::WALK_OUTCOME_WATCHDOG_RETREAT);
      break;
  }
  if (r.outcome == WalkOutcome::kArrived) out->set_station_id(r.station);
  PoseToProto(r.X_W_base_odometry, out->mutable_x_world_base_odometry());
  out->set_duration_s(r.duration);
  out->set_message(message);
  StampToProto(sim_time, out->mutable_stamp());
}

absl::StatusOr<std::optional<std::vector<JointFrictionModel>>> DynamicsModelFromProto(
    const rpb::SetDynamicsModelRequest& request, const model::RobotModel& robot) {
  if (!request.has_model()) return std::optional<std::vector<JointFrictionModel>>();
  const cpb::JointDynamicsModel& m = request.model();
  if (m.model_id().empty()) {
    return absl::InvalidArgumentError(
        "model.model_id is empty: the robot reports it back in its state");
  }
  if (!std::isfinite(m.reference_temperature_degc())) {
    return absl::InvalidArgumentError(absl::StrCat(
        "model.reference_temperature_degc = ", m.reference_temperature_degc(), " is not finite"));
  }
  const auto& actuated = robot.actuated_joints();
  // Joints without an entry keep their nominal damping: no change of the feedforward.
  std::vector<JointFrictionModel> out(actuated.size());
  for (size_t i = 0; i < actuated.size(); ++i) {
    out[i].viscous_at_ref = robot.FindJoint(actuated[i])->damping;
    out[i].ref_temperature_c = m.reference_temperature_degc();
  }
  std::vector<bool> seen(actuated.size(), false);
  for (int k = 0; k < m.joints_size(); ++k) {
    const cpb::JointFriction& f = m.joints(k);
    const std::string field = absl::StrCat("model.joints[", k, "]");
    const int i = IndexOf(actuated, f.joint_name());
    if (i < 0) {
      return absl::InvalidArgumentError(absl::StrCat(field, ".joint_name '", f.joint_name(),
                                                     "' is not an actuated joint of ", robot.name(),
                                                     " (", absl::StrJoin(actuated, ", "), ")"));
    }
    if (seen[i]) {
      return absl::InvalidArgumentError(
          absl::StrCat(field, ".joint_name '", f.joint_name(), "' appears twice"));
    }
    seen[i] = true;
    for (auto [name, values] :
         {std::pair{"viscous", &f.viscous()}, std::pair{"coulomb", &f.coulomb()}}) {
      for (int c = 0; c < values->size(); ++c) {
        if (!std::isfinite(values->Get(c))) {
          return absl::InvalidArgumentError(
              absl::StrCat(field, ".", name, "[", c, "] = ", values->Get(c), " is not finite"));
        }
      }
      if (!values->empty() && values->Get(0) < 0) {
        return absl::InvalidArgumentError(
            absl::StrCat(field, ".", name, "[0] = ", values->Get(0), " must be >= 0"));
      }
    }
    if (!std::isfinite(f.stribeck_velocity()) || f.stribeck_velocity() < 0 ||
        (!f.coulomb().empty() && f.stribeck_velocity() == 0)) {
      return absl::InvalidArgumentError(absl::StrCat(
          field, ".stribeck_velocity = ", f.stribeck_velocity(),
          f.coulomb().empty() ? " must be finite and >= 0" : " must be > 0 with coulomb terms"));
    }
    if (!std::isfinite(f.armature()) || f.armature() < 0) {
      return absl::InvalidArgumentError(
          absl::StrCat(field, ".armature = ", f.armature(), " must be finite and >= 0"));
    }
    // What the simulator's feedforward can represent: b(dT) linear, c constant, no armature.
    for (int c = 2; c < f.viscous_size(); ++c) {
      if (f.viscous(c) != 0) {
        return absl::UnimplementedError(
            absl::StrCat(field, ".viscous[", c, "] = ", f.viscous(c),
                         ": the simulator's feedforward takes viscous terms up to order 1 only"));
      }
    }
    for (int c = 1; c < f.coulomb_size(); ++c) {
      if (f.coulomb(c) != 0) {
        return absl::UnimplementedError(
            absl::StrCat(field, ".coulomb[", c, "] = ", f.coulomb(c),
                         ": the simulator's feedforward takes a constant Coulomb term only"));
      }
    }
    if (f.armature() != 0) {
      return absl::UnimplementedError(absl::StrCat(
          field, ".armature = ", f.armature(), ": the simulator's feedforward has no armature"));
    }
    out[i].viscous_at_ref = f.viscous_size() > 0 ? f.viscous(0) : 0.0;
    out[i].viscous_per_c = f.viscous_size() > 1 ? f.viscous(1) : 0.0;
    out[i].coulomb = f.coulomb_size() > 0 ? f.coulomb(0) : 0.0;
  }
  return std::optional<std::vector<JointFrictionModel>>(std::move(out));
}

absl::StatusOr<std::optional<Payload>> PayloadFromProto(const rpb::SetPayloadRequest& request) {
  if (request.inertia_com_size() != 0 && request.inertia_com_size() != 6) {
    return absl::InvalidArgumentError(
        absl::StrCat("inertia_com: ", request.inertia_com_size(),
                     " values, expected 6 (ixx, iyy, izz, ixy, ixz, iyz) or none"));
  }
  if (request.mass() == 0) {
    // Clearing: a com or an inertia without mass is a mistake of the caller, not "none".
    if (request.has_p_tcp_com() || request.inertia_com_size() != 0) {
      return absl::InvalidArgumentError(
          "mass: 0 kg removes the payload, but p_tcp_com or inertia_com is given");
    }
    return std::optional<Payload>();
  }
  Payload p;
  p.mass = request.mass();
  if (request.has_p_tcp_com()) {
    const cpb::Vector3& c = request.p_tcp_com();
    p.p_tcp_com = Eigen::Vector3d(c.x(), c.y(), c.z());
  }
  if (request.inertia_com_size() == 6) {
    const auto& v = request.inertia_com();
    p.inertia_com << v[0], v[3], v[4],  //
        v[3], v[1], v[5],               //
        v[4], v[5], v[2];
  }
  return std::optional<Payload>(p);
}

}  // namespace cell::sim
