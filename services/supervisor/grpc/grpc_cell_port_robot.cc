// GrpcCellPort: the robot executes what motion planning planned. Trajectories through
// Robot.ExecuteTrajectory (following the progress stream to its last message), gripper
// segments through Robot.Gripper, the payload declared after a grip that holds and cleared
// after the release; held-ness is what the robot reports (gripper result, object_held of the
// progress), never the simulator's truth.
#include <algorithm>
#include <atomic>
#include <cmath>

#include "absl/strings/str_format.h"
#include "services/common/core/status_macros.h"
#include "services/supervisor/grpc/grpc_cell_port_internal.h"

namespace cell::supervisor {

using internal::ExecResult;
using internal::Held;
using internal::kMotion;
using internal::kRobot;
using internal::RunResult;
using internal::Unary;

namespace {

std::atomic<uint64_t> trajectory_counter{0};

void SetVector(const Eigen::Vector3d& v, cpb::Vector3* out) {
  out->set_x(v.x());
  out->set_y(v.y());
  out->set_z(v.z());
}

std::string GripperOutcomeName(rpb::GripperOutcome o) {
  std::string name = rpb::GripperOutcome_Name(o);
  const std::string prefix = "GRIPPER_OUTCOME_";
  return name.rfind(prefix, 0) == 0 ? name.substr(prefix.size()) : name;
}

}  // namespace

absl::StatusOr<RunResult> GrpcCellPort::Impl::RunTrajectory(
    const cpb::JointTrajectory& t, const std::string& name, bool compliant, double max_force,
    bool stop_on_object_lost, const StopFn& stop, double goal_tolerance) {
  rpb::ExecuteTrajectoryRequest request;
  request.set_trajectory_id(absl::StrCat("port-", name, "-", ++trajectory_counter));
  *request.mutable_trajectory() = t;
  request.set_speed_scaling(o.speed_scaling);
  request.set_stop_on_object_lost(stop_on_object_lost);
  request.mutable_tolerances()->set_goal_tolerance(goal_tolerance);
  if (compliant) {
    rpb::Compliance* c = request.mutable_compliance();
    SetVector(o.compliance_stiffness_translation, c->mutable_stiffness_translation());
    SetVector(o.compliance_stiffness_rotation, c->mutable_stiffness_rotation());
    c->set_max_force(max_force > 0 ? max_force : 40.0);
  }
  const double duration = internal::Duration(t) / o.speed_scaling;
  grpc::ClientContext context;
  internal::SetDeadline(context, duration * o.motion_deadline_factor + o.motion_deadline_margin_s);
  rpb::ExecuteTrajectoryProgress progress, last;
  bool done = false;
  grpc::Status status;
  bool fired = false;
  {
    internal::StopWatch watch(context, stop);
    std::unique_ptr<grpc::ClientReader<rpb::ExecuteTrajectoryProgress>> reader =
        robot_stub->ExecuteTrajectory(&context, request);
    while (reader->Read(&progress)) {
      if (done) continue;  // nothing follows the last message; drain anyway
      last = progress;
      done = progress.done();
    }
    status = reader->Finish();
    fired = watch.fired();
  }
  const std::string call = absl::StrCat("ExecuteTrajectory (", name, ")");
  if (fired) return absl::CancelledError(absl::StrCat(call, ": stopped"));
  if (!status.ok()) return internal::MapError(kRobot, call.c_str(), status);
  if (!done) {
    return internal::Unavailable(kRobot, absl::StrCat(call, ": the progress stream ended early"));
  }
  switch (last.outcome()) {
    case rpb::EXECUTION_OUTCOME_SAFETY_STOP:
    case rpb::EXECUTION_OUTCOME_WATCHDOG_RETREAT:
      return absl::FailedPreconditionError(absl::StrCat("robot stopped ", call, ": ",
                                                        internal::OutcomeName(last.outcome()), ": ",
                                                        last.message()));
    case rpb::EXECUTION_OUTCOME_CANCELLED:
      return absl::CancelledError(absl::StrCat(call, " cancelled: ", last.message()));
    default:
      break;
  }
  RunResult r;
  r.outcome = last.outcome();
  r.message = last.message();
  r.object_held = last.object_held();
  return r;
}

absl::StatusOr<rpb::GripperResponse> GrpcCellPort::Impl::Gripper(bool close, double width,
                                                                 double speed, double force,
                                                                 const StopFn& stop) {
  CELL_ASSIGN_OR_RETURN(const rpb::GripperInfo g, GripperLimits());
  rpb::GripperRequest request;
  request.set_action(close ? rpb::GRIPPER_ACTION_CLOSE : rpb::GRIPPER_ACTION_OPEN);
  request.set_width(std::clamp(width, g.width_min(), g.width_max()));
  request.set_speed(std::clamp(speed, 1e-3, g.speed_max()));
  request.set_force(std::clamp(force, 1.0, g.force_max()));
  return Unary(kRobot, close ? "Gripper (close)" : "Gripper (open)", *robot_stub,
               &rpb::Robot::Stub::Gripper, request, o.gripper_deadline_s, stop);
}

absl::Status GrpcCellPort::Impl::DeclarePayload(const Held& h) {
  const model::PartType* part = parts.Find(h.part_type);
  if (part == nullptr) {
    return absl::InvalidArgumentError(
        absl::StrCat("part type '", h.part_type, "' is not in the part library"));
  }
  const Eigen::Matrix3d& R = h.X_T_P.linear();
  const Eigen::Vector3d p_T_com = h.X_T_P * part->p_P_com;
  const Eigen::Matrix3d I = R * part->inertia_com * R.transpose();
  rpb::SetPayloadRequest request;
  request.set_mass(part->mass);
  SetVector(p_T_com, request.mutable_p_tcp_com());
  for (double v : {I(0, 0), I(1, 1), I(2, 2), I(0, 1), I(0, 2), I(1, 2)}) {
    request.add_inertia_com(v);
  }
  return Unary(kRobot, "SetPayload", *robot_stub, &rpb::Robot::Stub::SetPayload, request,
               o.robot_deadline_s)
      .status();
}

absl::Status GrpcCellPort::Impl::ClearPayload() {
  return Unary(kRobot, "SetPayload", *robot_stub, &rpb::Robot::Stub::SetPayload,
               rpb::SetPayloadRequest(), o.robot_deadline_s)
      .status();
}

absl::StatusOr<ExecResult> GrpcCellPort::Impl::ExecutePlan(const mpb::MotionPlan& plan,
                                                           const Held* part, const StopFn& stop) {
  ExecResult out;
  auto fail = [&](HoldOutcome outcome, const std::string& segment, const std::string& reason) {
    out.ok = false;
    out.outcome = outcome;
    out.stopped_at = segment;
    out.reason = reason;
    return out;
  };
  double open_width = 0.0;
  const mpb::Segment* last_cartesian = nullptr;
  for (const mpb::Segment& s : plan.segments()) {
    const double speed = s.gripper().speed() > 0 ? s.gripper().speed() : o.close_speed;
    if (s.kind() == mpb::SEGMENT_KIND_GRIPPER && s.gripper().close()) {
      // The jaws are a force-limited servo: close fully and let the part stop them at the
      // commanded force (closing to the contact width would press with no force).
      const double force = s.gripper().force() > 0 ? s.gripper().force() : o.grip_force;
      CELL_ASSIGN_OR_RETURN(const rpb::GripperResponse g, Gripper(true, 0.0, speed, force, stop));
      if (!g.object_held()) {
        std::string reason =
            absl::StrFormat("gripper closed on nothing at '%s' (%s at %.1f mm)", s.name(),
                            GripperOutcomeName(g.outcome()), g.width() * 1e3);
        // Back out of the pile: open again and run the descend backwards.
        CELL_RETURN_IF_ERROR(Gripper(false, open_width, speed, o.open_force, stop).status());
        if (last_cartesian != nullptr) {
          CELL_ASSIGN_OR_RETURN(
              const RunResult back,
              RunTrajectory(internal::Reversed(last_cartesian->trajectory()),
                            absl::StrCat(last_cartesian->name(), "-back"), false, 0, false, stop));
          absl::StrAppend(&reason, "; backed out along '", last_cartesian->name(),
                          "': ", internal::OutcomeName(back.outcome));
        }
        return fail(HoldOutcome::kNothingHeld, s.name(), reason);
      }
      if (part != nullptr) {
        held = *part;
        held->width = g.width();
        held->force = force;
        CELL_RETURN_IF_ERROR(DeclarePayload(*held));
      }
      continue;
    }
    if (s.kind() == mpb::SEGMENT_KIND_GRIPPER) {
      CELL_ASSIGN_OR_RETURN(const rpb::GripperResponse g,
                            Gripper(false, s.gripper().width(), speed, o.open_force, stop));
      open_width = s.gripper().width();
      if (held.has_value() && part == nullptr) {  // a place's release
        if (g.object_held()) {
          return fail(HoldOutcome::kExecutionFailed, s.name(),
                      absl::StrCat("the part is still held after '", s.name(), "' (",
                                   GripperOutcomeName(g.outcome()), ")"));
        }
        held.reset();
        CELL_RETURN_IF_ERROR(ClearPayload());
      } else if (g.outcome() == rpb::GRIPPER_OUTCOME_OBSTRUCTED) {
        return fail(HoldOutcome::kExecutionFailed, s.name(),
                    absl::StrFormat("opening obstructed at %.1f mm", g.width() * 1e3));
      }
      continue;
    }
    const bool compliant = s.kind() == mpb::SEGMENT_KIND_COMPLIANT && compliance_supported;
    const bool carrying = held.has_value();
    const double tolerance =
        carrying && s.kind() == mpb::SEGMENT_KIND_FREE ? o.carry_goal_tolerance : 0.0;
    absl::StatusOr<RunResult> run = RunTrajectory(s.trajectory(), s.name(), compliant,
                                                  s.max_contact_force(), carrying, stop, tolerance);
    if (!run.ok()) {
      if (compliant && absl::IsUnimplemented(run.status())) {
        out.compliance_refused = true;
        return fail(HoldOutcome::kExecutionFailed, s.name(),
                    absl::StrCat("the robot has no compliance: ", run.status().message()));
      }
      return run.status();
    }
    if (carrying && (run->outcome == rpb::EXECUTION_OUTCOME_OBJECT_LOST || !run->object_held)) {
      held.reset();
      CELL_RETURN_IF_ERROR(ClearPayload());
      return fail(HoldOutcome::kSlipped, s.name(),
                  absl::StrCat("object lost during '", s.name(),
                               "': ", internal::OutcomeName(run->outcome), " ", run->message));
    }
    if (run->outcome != rpb::EXECUTION_OUTCOME_SUCCEEDED) {
      std::string reason = absl::StrCat("'", s.name(), "' ended ",
                                        internal::OutcomeName(run->outcome), ": ", run->message);
      if (part != nullptr && !held.has_value() && s.kind() == mpb::SEGMENT_KIND_CARTESIAN) {
        // A descend stopped short (the jaws on something): back up to where it started, so
        // the arm does not stay pressed into the pile.
        CELL_ASSIGN_OR_RETURN(const std::string back, CartesianTo(FirstPointTcp(s), {}, stop));
        absl::StrAppend(&reason, back.empty() ? "; backed out along it"
                                              : absl::StrCat("; backing out failed: ", back));
      }
      return fail(HoldOutcome::kExecutionFailed, s.name(), reason);
    }
    if (s.kind() == mpb::SEGMENT_KIND_CARTESIAN) last_cartesian = &s;
  }
  return out;
}

absl::StatusOr<Eigen::Isometry3d> GrpcCellPort::Impl::FirstPointTcp(const mpb::Segment& s) const {
  if (s.trajectory().points().empty()) {
    return absl::InvalidArgumentError(absl::StrCat("segment '", s.name(), "' has no points"));
  }
  const std::vector<std::string>& names = robot.actuated_joints();
  Eigen::VectorXd q = Eigen::VectorXd::Zero(static_cast<int>(names.size()));
  const cpb::JointTrajectoryPoint& p = s.trajectory().points(0);
  for (int i = 0; i < s.trajectory().joint_names_size() && i < p.positions_size(); ++i) {
    const auto it = std::find(names.begin(), names.end(), s.trajectory().joint_names(i));
    if (it != names.end()) q[static_cast<int>(it - names.begin())] = p.positions(i);
  }
  return robot.ForwardKinematics(q, "tcp");
}

absl::StatusOr<std::string> GrpcCellPort::Impl::CartesianTo(
    const absl::StatusOr<Eigen::Isometry3d>& X_B_T, const std::vector<std::string>& part_may_touch,
    const StopFn& stop) {
  CELL_RETURN_IF_ERROR(X_B_T.status());
  CELL_ASSIGN_OR_RETURN(const rpb::RobotState state, State());
  mpb::PlanCartesianRequest request;
  request.set_group(o.group);
  *request.mutable_start() = StartOf(state);
  internal::PoseToProto(*X_B_T, request.add_waypoints());
  CELL_ASSIGN_OR_RETURN(*request.mutable_scene(), Scene());
  for (const std::string& solid : part_may_touch) {
    mpb::AllowedCollision* allowed = request.mutable_scene()->add_allowed_collisions();
    allowed->set_a(internal::kHeldPartId);
    allowed->set_b(solid);
  }
  *request.mutable_options() = Planning(o.plan_budget_s);
  CELL_ASSIGN_OR_RETURN(
      const mpb::PlanCartesianResponse planned,
      Unary(kMotion, "PlanCartesian", *motion, &mpb::MotionPlanner::Stub::PlanCartesian, request,
            PlanDeadline(o.plan_budget_s), stop, &compute_s));
  if (planned.plan().outcome() != mpb::PLAN_OUTCOME_SUCCESS) {
    return absl::StrCat(internal::OutcomeName(planned.plan().outcome()), ": ",
                        planned.plan().reason());
  }
  CELL_ASSIGN_OR_RETURN(const ExecResult run, ExecutePlan(planned.plan(), nullptr, stop));
  return run.ok ? std::string() : run.reason;
}

absl::StatusOr<std::string> GrpcCellPort::Impl::MoveToJoints(const cpb::JointState& goal,
                                                             const StopFn& stop) {
  CELL_ASSIGN_OR_RETURN(const rpb::RobotState state, State());
  if (AtPose(state, goal)) return std::string();
  mpb::PlanToJointsRequest request;
  request.set_group(o.group);
  *request.mutable_start() = StartOf(state);
  *request.mutable_goal() = goal;
  CELL_ASSIGN_OR_RETURN(*request.mutable_scene(), Scene());
  *request.mutable_options() = Planning(o.plan_budget_s);
  CELL_ASSIGN_OR_RETURN(
      const mpb::PlanToJointsResponse response,
      Unary(kMotion, "PlanToJoints", *motion, &mpb::MotionPlanner::Stub::PlanToJoints, request,
            PlanDeadline(o.plan_budget_s), stop, &compute_s));
  const mpb::MotionPlan& plan = response.plan();
  if (plan.outcome() != mpb::PLAN_OUTCOME_SUCCESS) {
    return absl::StrCat("no motion: ", internal::OutcomeName(plan.outcome()), ": ", plan.reason());
  }
  CELL_ASSIGN_OR_RETURN(const ExecResult run, ExecutePlan(plan, nullptr, stop));
  return run.ok ? std::string() : run.reason;
}

absl::StatusOr<std::string> GrpcCellPort::Impl::MoveCameraTo(const CameraView& view,
                                                             const Eigen::Vector3d& origin_W,
                                                             const StopFn& stop) {
  CELL_ASSIGN_OR_RETURN(const Eigen::Isometry3d X_W_base, BaseOrOdometry());
  const Eigen::Isometry3d X_B_C = X_W_base.inverse() *
                                  internal::LookAt(origin_W + view.eye, origin_W + view.target) *
                                  Eigen::AngleAxisd(view.roll, Eigen::Vector3d::UnitZ());
  CELL_ASSIGN_OR_RETURN(const rpb::RobotState state, State());
  mpb::PlanToPoseRequest request;
  request.set_group(o.group);
  *request.mutable_start() = StartOf(state);
  request.set_tip_link("camera_optical");
  internal::PoseToProto(X_B_C, request.mutable_x_base_tip());
  request.set_position_tolerance(o.view_position_tolerance);
  request.set_rotation_tolerance(o.view_rotation_tolerance);
  CELL_ASSIGN_OR_RETURN(*request.mutable_scene(), Scene());
  *request.mutable_options() = Planning(o.plan_budget_s);
  CELL_ASSIGN_OR_RETURN(const mpb::PlanToPoseResponse response,
                        Unary(kMotion, "PlanToPose", *motion, &mpb::MotionPlanner::Stub::PlanToPose,
                              request, PlanDeadline(o.plan_budget_s), stop, &compute_s));
  const mpb::MotionPlan& plan = response.plan();
  if (plan.outcome() != mpb::PLAN_OUTCOME_SUCCESS) {
    return absl::StrCat("no motion to the camera view: ", internal::OutcomeName(plan.outcome()),
                        ": ", plan.reason());
  }
  CELL_ASSIGN_OR_RETURN(const ExecResult run, ExecutePlan(plan, nullptr, stop));
  return run.ok ? std::string() : run.reason;
}

absl::StatusOr<cpb::RgbdFrame> GrpcCellPort::Impl::Capture(const StopFn& stop) {
  rpb::CaptureRgbdRequest request;
  request.set_camera_id(o.camera_id);
  request.set_depth_encoding(cpb::IMAGE_ENCODING_DEPTH_F32_M);
  absl::Status last;
  for (int attempt = 0; attempt < 3; ++attempt) {  // UNAVAILABLE: a camera dropout, retry
    absl::StatusOr<rpb::CaptureRgbdResponse> r =
        Unary(kRobot, "CaptureRgbd", *robot_stub, &rpb::Robot::Stub::CaptureRgbd, request,
              o.capture_deadline_s, stop);
    if (r.ok()) return std::move(*r->mutable_frame());
    last = r.status();
    if (!absl::IsUnavailable(last)) break;
  }
  return last;
}

absl::StatusOr<StepReport> GrpcCellPort::MoveToSafePose(const StopFn& stop) {
  Impl& m = *impl_;
  m.compute_s = 0.0;
  StepReport r;
  CELL_ASSIGN_OR_RETURN(const double t0, m.Now());
  CELL_ASSIGN_OR_RETURN(const cpb::JointState safe, m.NamedPose(m.o.safe_pose));
  CELL_ASSIGN_OR_RETURN(r.reason, m.MoveToJoints(safe, stop));
  r.ok = r.reason.empty();
  CELL_ASSIGN_OR_RETURN(const double t1, m.Now());
  r.robot_s = t1 - t0;
  r.compute_s = m.compute_s;
  return r;
}

}  // namespace cell::supervisor
