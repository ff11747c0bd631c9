// GrpcCellPort at the bin station: walking (and re-localizing the base), looking into the bin,
// grasp planning, planning and executing the pick, shaking the bin.
#include <algorithm>

#include "absl/strings/str_format.h"
#include "services/common/core/status_macros.h"
#include "services/supervisor/core/supervisor_types.h"
#include "services/supervisor/grpc/grpc_cell_port_internal.h"

namespace cell::supervisor {

using internal::ExecResult;
using internal::Held;
using internal::kGrasp;
using internal::kMotion;
using internal::kPerception;
using internal::kRobot;
using internal::Unary;

namespace {

std::string WalkOutcomeName(rpb::WalkOutcome o) {
  std::string name = rpb::WalkOutcome_Name(o);
  const std::string prefix = "WALK_OUTCOME_";
  return name.rfind(prefix, 0) == 0 ? name.substr(prefix.size()) : name;
}

void SetVector(const Eigen::Vector3d& v, cpb::Vector3* out) {
  out->set_x(v.x());
  out->set_y(v.y());
  out->set_z(v.z());
}

}  // namespace

absl::StatusOr<StepReport> GrpcCellPort::Walk(Station to, const StopFn& stop) {
  Impl& m = *impl_;
  m.compute_s = 0.0;
  StepReport r;
  const std::string station = to == Station::kBin ? m.o.bin_station : m.o.cnc_station;
  const bool localize = to == Station::kBin && m.o.localize_at_bin;
  if (localize) CELL_RETURN_IF_ERROR(m.PingPerception(false));  // before anything moves
  CELL_ASSIGN_OR_RETURN(const double t0, m.Now());
  auto finish = [&]() -> absl::StatusOr<StepReport> {
    CELL_ASSIGN_OR_RETURN(const double t1, m.Now());
    r.robot_s = t1 - t0;
    r.compute_s = m.compute_s;
    return r;
  };
  // Walking with the arm stretched out would sweep it through the table or the machine: the
  // arm goes to its walking posture first (with the part, when one is held).
  CELL_ASSIGN_OR_RETURN(const cpb::JointState safe, m.NamedPose(m.o.safe_pose));
  CELL_ASSIGN_OR_RETURN(const std::string why, m.MoveToJoints(safe, stop));
  if (!why.empty()) {
    r.ok = false;
    r.reason =
        absl::StrCat("the arm did not reach the walking posture '", m.o.safe_pose, "': ", why);
    return finish();
  }
  rpb::WalkRequest request;
  request.set_station_id(station);
  request.set_speed_scaling(m.o.speed_scaling);
  CELL_ASSIGN_OR_RETURN(const rpb::WalkResponse walked,
                        Unary(kRobot, "Walk", *m.robot_stub, &rpb::Robot::Stub::Walk, request,
                              m.o.walk_deadline_s, stop));
  if (walked.outcome() != rpb::WALK_OUTCOME_ARRIVED) {
    return absl::FailedPreconditionError(absl::StrCat("robot walk to '", station, "' ended ",
                                                      WalkOutcomeName(walked.outcome()), ": ",
                                                      walked.message()));
  }
  // A new stop: what was measured or seen at the last one no longer holds.
  CELL_ASSIGN_OR_RETURN(
      const Eigen::Isometry3d X_W_odometry,
      internal::PoseFromProto(walked.x_world_base_odometry(), walked.has_x_world_base_odometry(),
                              "Walk x_world_base_odometry"));
  m.station = station;
  m.X_W_B = X_W_odometry;
  m.base_known = true;
  m.localized = false;
  m.frame.reset();
  m.detection.reset();
  m.grasps.clear();
  m.pick_plan.reset();
  m.X_B_fixture.reset();
  if (!localize) return finish();

  // Re-localize at the bin: the camera over the bin's near corner sees its floor and two walls
  // (the table tags are hidden from the wrist camera by the bin's walls), LocateStation AUTO.
  CELL_ASSIGN_OR_RETURN(
      const std::string view,
      m.MoveCameraTo(m.o.bin_station_view, m.cell.bin.X_W_bin.translation(), stop));
  if (!view.empty()) {
    r.ok = false;
    r.reason = absl::StrCat("bin station not localized (planning with the odometry): ", view);
    return finish();
  }
  CELL_ASSIGN_OR_RETURN(cpb::RgbdFrame frame, m.Capture(stop));
  ppb::LocateStationRequest locate;
  ppb::LocalizationInput* in = locate.mutable_input();
  *in->mutable_x_base_camera() = frame.x_base_camera();
  *in->mutable_frame() = std::move(frame);
  internal::PoseToProto(X_W_odometry, in->mutable_x_world_base_prior());
  in->set_method(ppb::LOCALIZATION_METHOD_AUTO);
  locate.set_station_id(station);
  CELL_ASSIGN_OR_RETURN(
      const ppb::LocateStationResponse located,
      Unary(kPerception, "LocateStation", *m.perception, &ppb::Perception::Stub::LocateStation,
            locate, m.o.perception_deadline_s, stop, &m.compute_s));
  if (located.outcome() != ppb::LOCALIZATION_OUTCOME_OK) {
    r.ok = false;
    r.reason =
        absl::StrCat("bin station not localized (planning with the odometry): ",
                     ppb::LocalizationOutcome_Name(located.outcome()), ": ", located.message());
    return finish();
  }
  CELL_ASSIGN_OR_RETURN(m.X_W_B,
                        internal::PoseFromProto(located.x_world_base(), located.has_x_world_base(),
                                                "LocateStation x_world_base"));
  m.localized = true;
  const Eigen::Vector3d d = (X_W_odometry.inverse() * m.X_W_B).translation();
  r.reason = absl::StrFormat("base localized %.1f, %.1f mm from the odometry (%s)", d.x() * 1e3,
                             d.y() * 1e3, located.message());
  return finish();
}

absl::StatusOr<LookReport> GrpcCellPort::LookIntoBin(const std::function<void(int)>& on_step,
                                                     const StopFn& stop) {
  Impl& m = *impl_;
  m.compute_s = 0.0;
  LookReport r;
  CELL_ASSIGN_OR_RETURN(const Eigen::Isometry3d X_W_base, m.BaseOrOdometry());
  if (m.station != m.o.bin_station) {
    r.ok = false;
    r.reason = absl::StrCat("the robot stands at '", m.station, "', not at the bin station");
    return r;
  }
  // A look whose detection cannot run is not started: nothing moves while perception is down
  // or still loading its part models.
  CELL_RETURN_IF_ERROR(m.PingPerception(true));
  CELL_ASSIGN_OR_RETURN(const double t0, m.Now());
  m.detection.reset();
  m.grasps.clear();
  m.pick_plan.reset();
  auto step = [&](Step s) {
    if (on_step) on_step(static_cast<int>(s));
  };
  auto finish = [&]() -> absl::StatusOr<LookReport> {
    CELL_ASSIGN_OR_RETURN(const double t1, m.Now());
    r.robot_s = t1 - t0;
    r.compute_s = m.compute_s;
    return r;
  };
  step(Step::kMoveToView);
  CELL_ASSIGN_OR_RETURN(const cpb::JointState view, m.NamedPose(m.o.bin_view_pose));
  CELL_ASSIGN_OR_RETURN(const std::string why, m.MoveToJoints(view, stop));
  if (!why.empty()) {
    r.ok = false;
    r.reason = absl::StrCat("the camera did not reach '", m.o.bin_view_pose, "': ", why);
    return finish();
  }
  step(Step::kCapture);
  CELL_ASSIGN_OR_RETURN(m.frame, m.Capture(stop));
  step(Step::kDetect);
  ppb::DetectPartsRequest request;
  *request.mutable_frame() = *m.frame;
  // The frame's nominal camera pose: there is no hand-eye calibration yet (issue 8).
  *request.mutable_x_base_camera() = m.frame->x_base_camera();
  for (const std::string& t : m.o.part_types) request.add_part_types(t);
  ppb::BinRegion* bin = request.mutable_roi()->mutable_bin();
  internal::PoseToProto(X_W_base.inverse() * m.cell.bin.X_W_bin, bin->mutable_x_base_bin());
  SetVector(m.cell.bin.inner_size, bin->mutable_inner_size());
  bin->set_refine(true);
  request.mutable_options()->set_include_rejected(true);  // every part is an obstacle
  CELL_ASSIGN_OR_RETURN(
      ppb::DetectPartsResponse detected,
      Unary(kPerception, "DetectParts", *m.perception, &ppb::Perception::Stub::DetectParts, request,
            m.o.perception_deadline_s, stop, &m.compute_s));
  r.parts_found = detected.instances_size();
  for (const ppb::PartInstance& p : detected.instances()) {
    r.parts_pickable += p.rank() > 0 && p.rejection() == ppb::INSTANCE_REJECTION_NONE;
  }
  if (detected.outcome() != ppb::DETECTION_OUTCOME_OK) {
    r.reason =
        absl::StrCat(ppb::DetectionOutcome_Name(detected.outcome()), ": ", detected.message());
  }
  m.detection = std::move(detected);
  return finish();
}

absl::StatusOr<GraspReport> GrpcCellPort::PlanGrasps(const StopFn& stop) {
  Impl& m = *impl_;
  m.compute_s = 0.0;
  GraspReport r;
  m.grasps.clear();
  m.pick_plan.reset();
  if (!m.detection.has_value()) {
    r.ok = false;
    r.reason = "no look into the bin since the last walk, pick or shake";
    return r;
  }
  const ppb::DetectPartsResponse& d = *m.detection;
  if (d.instances().empty()) {
    r.reason = absl::StrCat("no grasp: perception found no part (", d.message(), ")");
    return r;
  }
  CELL_ASSIGN_OR_RETURN(const rpb::RobotState state, m.State());
  CELL_ASSIGN_OR_RETURN(const Eigen::Isometry3d X_W_base, m.BaseOrOdometry());
  gpb::PlanGraspsRequest request;
  *request.mutable_parts() = d.instances();
  *request.mutable_scene_cloud() = d.scene_cloud();
  request.mutable_gripper()->set_gripper_id(m.o.gripper_id);
  gpb::BinModel* bin = request.mutable_bin();
  if (d.has_x_base_bin()) {
    *bin->mutable_x_base_bin() = d.x_base_bin();
  } else {
    internal::PoseToProto(X_W_base.inverse() * m.cell.bin.X_W_bin, bin->mutable_x_base_bin());
  }
  SetVector(m.cell.bin.inner_size, bin->mutable_inner_size());
  bin->set_wall_thickness(m.cell.bin.wall_thickness);
  bin->set_wall_clearance(m.o.bin_wall_clearance);
  request.set_station_id(m.o.bin_station);
  *request.mutable_start() = m.StartOf(state);
  CELL_ASSIGN_OR_RETURN(*request.mutable_carry_posture(), m.NamedPose(m.o.transfer_pose));
  internal::PoseToProto(X_W_base, request.mutable_scene()->mutable_x_world_base());
  request.mutable_options()->set_model_free_fallback(m.o.model_free_fallback);
  request.mutable_options()->set_max_grasps(m.o.max_grasps);
  CELL_ASSIGN_OR_RETURN(gpb::PlanGraspsResponse planned,
                        Unary(kGrasp, "PlanGrasps", *m.grasp, &gpb::GraspPlanner::Stub::PlanGrasps,
                              request, m.o.grasp_deadline_s, stop, &m.compute_s));
  r.compute_s = m.compute_s;
  if (planned.outcome() != gpb::GRASP_OUTCOME_OK || planned.grasps().empty()) {
    r.reason = absl::StrCat("no grasp: ", planned.message());
    return r;
  }
  for (int i = 0; i < planned.grasps_size(); ++i) {
    const gpb::Grasp& g = planned.grasps(i);
    GraspOption option;
    option.index = i;
    option.part_type = g.part_type();
    const cpb::Vector3& p = g.x_base_tcp_grasp().translation();
    option.p_base_tcp = {p.x(), p.y(), p.z()};
    option.score = g.score();
    r.options.push_back(option);
  }
  m.grasps.assign(planned.grasps().begin(), planned.grasps().end());
  return r;
}

absl::StatusOr<StepReport> GrpcCellPort::PlanPick(int option_index, const StopFn& stop) {
  Impl& m = *impl_;
  m.compute_s = 0.0;
  StepReport r;
  m.pick_plan.reset();
  if (option_index < 0 || option_index >= static_cast<int>(m.grasps.size()) ||
      !m.detection.has_value()) {
    r.ok = false;
    r.reason = absl::StrCat("option ", option_index, " is not one of the ", m.grasps.size(),
                            " grasps of the last PlanGrasps");
    return r;
  }
  const gpb::Grasp& g = m.grasps[option_index];
  if (m.o.pick_placement_check != PickPlacementCheck::kNone) {
    CELL_ASSIGN_OR_RETURN(const std::string why,
                          m.PlacementCheck(g, m.o.pick_placement_check, stop));
    if (!why.empty()) {
      r.ok = false;
      r.reason =
          absl::StrCat("the part could not be put ",
                       m.o.pick_placement_check == PickPlacementCheck::kFixture ? "into the fixture"
                                                                                : "on the conveyor",
                       " as this grasp holds it: ", why);
      r.compute_s = m.compute_s;
      return r;
    }
  }
  CELL_ASSIGN_OR_RETURN(const rpb::RobotState state, m.State());
  mpb::PlanPickRequest request;
  request.set_group(m.o.group);
  *request.mutable_start() = m.StartOf(state);
  mpb::PickGoal* goal = request.mutable_goal();
  *goal->mutable_x_base_tcp_pregrasp() = g.x_base_tcp_pregrasp();
  *goal->mutable_x_base_tcp_grasp() = g.x_base_tcp_grasp();
  *goal->mutable_x_base_tcp_lift() = g.x_base_tcp_lift();
  CELL_ASSIGN_OR_RETURN(*goal->mutable_transfer_goal(), m.NamedPose(m.o.transfer_pose));
  goal->set_open_width(g.open_width());
  mpb::GripperCommand* close = goal->mutable_close();
  close->set_close(true);
  close->set_width(g.grasp_width());
  close->set_speed(g.close_speed() > 0 ? g.close_speed() : m.o.close_speed);
  close->set_force(g.grip_force() > 0 ? g.grip_force() : m.o.grip_force);
  mpb::AttachedObject* part = goal->mutable_part();
  part->set_id(internal::kHeldPartId);
  part->set_link("tcp");
  part->set_part_type(g.part_type());
  *part->mutable_pose() = g.x_tcp_part();
  for (const std::string& l : m.o.finger_links) part->add_touch_links(l);
  if (g.cloud_label() != 0) goal->add_part_cloud_labels(g.cloud_label());
  CELL_ASSIGN_OR_RETURN(*request.mutable_scene(), m.Scene());
  *request.mutable_scene()->mutable_occupancy()->mutable_cloud() = m.detection->scene_cloud();
  *request.mutable_options() = m.Planning(m.o.plan_budget_s);
  CELL_ASSIGN_OR_RETURN(mpb::PlanPickResponse planned,
                        Unary(kMotion, "PlanPick", *m.motion, &mpb::MotionPlanner::Stub::PlanPick,
                              request, m.PlanDeadline(m.o.plan_budget_s), stop, &m.compute_s));
  r.compute_s = m.compute_s;
  const mpb::MotionPlan& plan = planned.plan();
  if (plan.outcome() != mpb::PLAN_OUTCOME_SUCCESS) {
    r.ok = false;
    r.reason = absl::StrCat(internal::OutcomeName(plan.outcome()), " at '", plan.failed_segment(),
                            "': ", plan.reason());
    return r;
  }
  m.pick_grasp = g;
  m.pick_plan = std::move(*planned.mutable_plan());
  return r;
}

absl::StatusOr<PickReport> GrpcCellPort::ExecutePick(const StopFn& stop) {
  Impl& m = *impl_;
  m.compute_s = 0.0;
  PickReport r;
  if (!m.pick_plan.has_value()) {
    r.ok = false;
    r.outcome = HoldOutcome::kExecutionFailed;
    r.reason = "no planned pick (PlanPick first)";
    return r;
  }
  const mpb::MotionPlan plan = std::move(*m.pick_plan);
  m.pick_plan.reset();
  m.detection.reset();  // the bin changes: look again before the next pick
  m.grasps.clear();
  Held part;
  part.part_type = m.pick_grasp.part_type();
  CELL_ASSIGN_OR_RETURN(
      part.X_T_P, internal::PoseFromProto(m.pick_grasp.x_tcp_part(), m.pick_grasp.has_x_tcp_part(),
                                          "grasp x_tcp_part"));
  part.width = m.pick_grasp.grasp_width();
  CELL_ASSIGN_OR_RETURN(const double t0, m.Now());
  CELL_ASSIGN_OR_RETURN(const ExecResult run, m.ExecutePlan(plan, &part, stop));
  r.ok = run.ok;
  r.outcome = run.outcome;
  r.reason = run.reason;
  if (run.ok) {
    // Held at the end of the transfer, by the robot's own report.
    CELL_ASSIGN_OR_RETURN(const rpb::RobotState state, m.State());
    if (!state.gripper().object_held()) {
      m.held.reset();
      CELL_RETURN_IF_ERROR(m.ClearPayload());
      r.ok = false;
      r.outcome = HoldOutcome::kSlipped;
      r.reason = "the gripper holds nothing at the end of the transfer";
    }
  }
  CELL_ASSIGN_OR_RETURN(const double t1, m.Now());
  r.robot_s = t1 - t0;
  return r;
}

absl::StatusOr<StepReport> GrpcCellPort::ShakeBin(const StopFn& stop) {
  Impl& m = *impl_;
  StepReport r;
  CELL_ASSIGN_OR_RETURN(const rpb::ShakeBinResponse shook,
                        Unary(kRobot, "ShakeBin", *m.robot_stub, &rpb::Robot::Stub::ShakeBin,
                              rpb::ShakeBinRequest(), m.o.shake_deadline_s, stop));
  m.detection.reset();  // the pile moved
  m.grasps.clear();
  m.pick_plan.reset();
  r.robot_s = shook.shake_s() + shook.settle_s();
  if (!shook.settled()) {
    r.reason = absl::StrFormat("parts still moved %.1f s after the shake", shook.settle_s());
  }
  return r;
}

}  // namespace cell::supervisor
