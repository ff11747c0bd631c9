// GrpcCellPort: construction, the robot state and scene every step starts from, and the steps
// that are one robot call (machine IO, safety, time, health). The bin station's steps are in
// grpc_cell_port_bin.cc, the cnc station's in grpc_cell_port_cnc.cc, the execution of plans in
// grpc_cell_port_robot.cc.
#include <algorithm>
#include <cmath>

#include "services/common/core/config.h"
#include "services/common/core/status_macros.h"
#include "services/common/grpc/client.h"
#include "services/supervisor/grpc/grpc_cell_port_internal.h"

namespace cell::supervisor {

using internal::kMotion;
using internal::kPerception;
using internal::kRobot;
using internal::Unary;

namespace {

absl::Status CheckPositive(const char* field, double v) {
  if (std::isfinite(v) && v > 0) return absl::OkStatus();
  return absl::InvalidArgumentError(absl::StrCat(field, " = ", v, " must be > 0"));
}

absl::Status Validate(const GrpcCellPortOptions& o) {
  for (const auto& [field, address] : {std::pair{"robot_address", o.robot_address},
                                       std::pair{"perception_address", o.perception_address},
                                       std::pair{"grasp_address", o.grasp_address},
                                       std::pair{"motion_address", o.motion_address}}) {
    if (!common::ValidateAddress(address).ok()) {
      return absl::InvalidArgumentError(absl::StrCat(field, " = '", address, "' is not host:port"));
    }
  }
  if (o.part_types.empty()) return absl::InvalidArgumentError("part_types is empty");
  if (!(o.speed_scaling > 0 && o.speed_scaling <= 1)) {
    return absl::InvalidArgumentError(
        absl::StrCat("speed_scaling = ", o.speed_scaling, " must lie in (0, 1]"));
  }
  for (const auto& [field, v] :
       {std::pair{"plan_budget_s", o.plan_budget_s},
        std::pair{"place_plan_budget_s", o.place_plan_budget_s},
        std::pair{"perception_deadline_s", o.perception_deadline_s},
        std::pair{"grasp_deadline_s", o.grasp_deadline_s},
        std::pair{"robot_deadline_s", o.robot_deadline_s},
        std::pair{"capture_deadline_s", o.capture_deadline_s},
        std::pair{"gripper_deadline_s", o.gripper_deadline_s},
        std::pair{"walk_deadline_s", o.walk_deadline_s},
        std::pair{"door_deadline_s", o.door_deadline_s},
        std::pair{"shake_deadline_s", o.shake_deadline_s},
        std::pair{"motion_deadline_factor", o.motion_deadline_factor},
        std::pair{"health_deadline_s", o.health_deadline_s},
        std::pair{"close_speed", o.close_speed}, std::pair{"grip_force", o.grip_force},
        std::pair{"open_force", o.open_force}, std::pair{"at_pose_tolerance", o.at_pose_tolerance},
        std::pair{"conveyor_place_from_end", o.conveyor_place_from_end},
        std::pair{"carry_velocity_scaling", o.carry_velocity_scaling},
        std::pair{"carry_acceleration_scaling", o.carry_acceleration_scaling}}) {
    CELL_RETURN_IF_ERROR(CheckPositive(field, v));
  }
  return absl::OkStatus();
}

}  // namespace

absl::StatusOr<std::unique_ptr<GrpcCellPort>> GrpcCellPort::Create(
    const GrpcCellPortOptions& options) {
  CELL_RETURN_IF_ERROR(Validate(options));
  auto impl = std::make_unique<Impl>();
  impl->o = options;
  CELL_ASSIGN_OR_RETURN(impl->cell, model::LoadCellDescription(options.cell_path));
  CELL_ASSIGN_OR_RETURN(impl->parts, model::PartLibrary::Load(options.parts_dir));
  CELL_ASSIGN_OR_RETURN(impl->robot,
                        model::RobotModel::Load(options.urdf_path, options.limits_path));
  for (const std::string& t : options.part_types) {
    if (impl->parts.Find(t) == nullptr) {
      return absl::InvalidArgumentError(
          absl::StrCat("part_types: '", t, "' is not in the part library ", options.parts_dir));
    }
  }
  if (impl->robot.groups().count(options.group) == 0) {
    return absl::InvalidArgumentError(
        absl::StrCat("group = '", options.group, "' is not a group of ", options.limits_path));
  }
  for (const std::string& pose :
       {options.bin_view_pose, options.safe_pose, options.transfer_pose}) {
    CELL_RETURN_IF_ERROR(impl->NamedPose(pose).status());
  }
  for (const std::string& s : {options.bin_station, options.cnc_station}) {
    if (impl->cell.FindStation(s) == nullptr) {
      return absl::InvalidArgumentError(
          absl::StrCat("station '", s, "' is not in the cell description ", options.cell_path));
    }
  }
  auto channel = [](const std::string& address) { return common::MakeChannel(address); };
  const auto robot = channel(options.robot_address);
  const auto perception = channel(options.perception_address);
  const auto grasp = channel(options.grasp_address);
  const auto motion = channel(options.motion_address);
  impl->robot_stub = rpb::Robot::NewStub(robot);
  impl->perception = ppb::Perception::NewStub(perception);
  impl->grasp = gpb::GraspPlanner::NewStub(grasp);
  impl->motion = mpb::MotionPlanner::NewStub(motion);
  for (const auto& [name, ch] : {std::pair{kRobot, robot}, std::pair{kPerception, perception},
                                 std::pair{internal::kGrasp, grasp}, std::pair{kMotion, motion}}) {
    impl->health.push_back({name, grpc::health::v1::Health::NewStub(ch)});
  }
  return std::unique_ptr<GrpcCellPort>(new GrpcCellPort(std::move(impl)));
}

GrpcCellPort::GrpcCellPort(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
GrpcCellPort::~GrpcCellPort() = default;

Eigen::Isometry3d GrpcCellPort::X_world_base() const { return impl_->X_W_B; }
bool GrpcCellPort::base_localized() const { return impl_->localized; }

// ---- Impl: state, poses, scene ------------------------------------------------------------

absl::StatusOr<rpb::RobotState> GrpcCellPort::Impl::State() {
  return Unary(kRobot, "GetJointState", *robot_stub, &rpb::Robot::Stub::GetJointState,
               rpb::GetJointStateRequest(), o.robot_deadline_s);
}

absl::StatusOr<double> GrpcCellPort::Impl::Now() {
  CELL_ASSIGN_OR_RETURN(const rpb::RobotState s, State());
  return s.stamp().robot_time_s();
}

absl::StatusOr<rpb::GetMachineStateResponse> GrpcCellPort::Impl::MachineState() {
  return Unary(kRobot, "GetMachineState", *robot_stub, &rpb::Robot::Stub::GetMachineState,
               rpb::GetMachineStateRequest(), o.robot_deadline_s);
}

absl::StatusOr<rpb::GripperInfo> GrpcCellPort::Impl::GripperLimits() {
  if (!gripper_info.has_value()) {
    CELL_ASSIGN_OR_RETURN(
        const rpb::GetRobotInfoResponse info,
        Unary(kRobot, "GetRobotInfo", *robot_stub, &rpb::Robot::Stub::GetRobotInfo,
              rpb::GetRobotInfoRequest(), o.robot_deadline_s));
    gripper_info = info.gripper();
  }
  return *gripper_info;
}

cpb::JointState GrpcCellPort::Impl::StartOf(const rpb::RobotState& state) const {
  cpb::JointState s;
  *s.mutable_names() = state.joints().names();
  *s.mutable_positions() = state.joints().positions();
  const model::Joint* finger = robot.FindJoint(o.finger_joint);
  if (finger != nullptr) {
    s.add_names(o.finger_joint);
    s.add_positions(
        std::clamp(state.gripper().width() / 2, finger->limits.lower, finger->limits.upper));
  }
  return s;
}

absl::StatusOr<cpb::JointState> GrpcCellPort::Impl::NamedPose(const std::string& name) const {
  const auto pose = robot.named_poses().find(name);
  if (pose == robot.named_poses().end()) {
    return absl::InvalidArgumentError(
        absl::StrCat("named pose '", name, "' is not in ", o.limits_path));
  }
  const std::vector<std::string>& names = robot.actuated_joints();
  cpb::JointState s;
  for (const std::string& j : robot.groups().at(o.group)) {
    const auto it = std::find(names.begin(), names.end(), j);
    if (it == names.end()) continue;
    s.add_names(j);
    s.add_positions(pose->second[static_cast<int>(it - names.begin())]);
  }
  return s;
}

bool GrpcCellPort::Impl::AtPose(const rpb::RobotState& state, const cpb::JointState& pose) const {
  const cpb::JointState& q = state.joints();
  for (int i = 0; i < pose.names_size(); ++i) {
    const auto it = std::find(q.names().begin(), q.names().end(), pose.names(i));
    if (it == q.names().end()) return false;
    const int k = static_cast<int>(it - q.names().begin());
    if (k >= q.positions_size() ||
        std::abs(q.positions(k) - pose.positions(i)) > o.at_pose_tolerance) {
      return false;
    }
  }
  return true;
}

absl::StatusOr<Eigen::Isometry3d> GrpcCellPort::Impl::BaseOrOdometry() {
  if (base_known) return X_W_B;
  CELL_ASSIGN_OR_RETURN(const rpb::RobotState s, State());
  CELL_ASSIGN_OR_RETURN(
      X_W_B, internal::PoseFromProto(s.x_world_base_odometry(), s.has_x_world_base_odometry(),
                                     "robot x_world_base_odometry"));
  base_known = true;
  station = s.station_id();
  return X_W_B;
}

absl::StatusOr<mpb::PlanningScene> GrpcCellPort::Impl::Scene() {
  CELL_ASSIGN_OR_RETURN(const Eigen::Isometry3d X, BaseOrOdometry());
  CELL_ASSIGN_OR_RETURN(const rpb::GetMachineStateResponse m, MachineState());
  mpb::PlanningScene scene;
  internal::PoseToProto(X, scene.mutable_x_world_base());
  if (m.door() != rpb::DOOR_STATE_CLOSED) {
    mpb::ArticulationState* door = scene.add_articulations();
    door->set_name(cell.door.solid);
    door->set_position(cell.door.travel);
  }
  if (held.has_value()) {
    mpb::AttachedObject* a = scene.add_attached();
    a->set_id(internal::kHeldPartId);
    a->set_link("tcp");
    a->set_part_type(held->part_type);
    internal::PoseToProto(held->X_T_P, a->mutable_pose());
    for (const std::string& l : o.finger_links) a->add_touch_links(l);
    scene.set_gripper_width(held->width);
  }
  return scene;
}

Eigen::Isometry3d GrpcCellPort::Impl::ConveyorPlaceFrame() const {
  const model::Conveyor& c = cell.conveyor;
  return c.X_W_belt * Eigen::Translation3d(-c.length / 2 + o.conveyor_place_from_end, 0, 0);
}

std::vector<std::string> GrpcCellPort::Impl::FixtureSolids() const {
  std::vector<std::string> out;
  for (const model::Solid& s : cell.solids) {
    if (s.category == "fixture" || s.category == "pin") out.push_back(s.name);
  }
  return out;
}

mpb::PlanningOptions GrpcCellPort::Impl::Planning(double budget_s) const {
  mpb::PlanningOptions p;
  p.set_timeout_s(budget_s);
  p.set_seed(o.plan_seed);
  if (held.has_value()) {
    // The part hangs in the jaws by friction: gentler limits whenever one is held.
    p.set_velocity_scaling(o.carry_velocity_scaling);
    p.set_acceleration_scaling(o.carry_acceleration_scaling);
    p.set_jerk_scaling(o.carry_acceleration_scaling);
  }
  return p;
}

absl::Status GrpcCellPort::Impl::PingPerception(bool need_models) {
  CELL_ASSIGN_OR_RETURN(
      const ppb::ListPartModelsResponse models,
      Unary(kPerception, "ListPartModels", *perception, &ppb::Perception::Stub::ListPartModels,
            ppb::ListPartModelsRequest(), std::min(o.perception_deadline_s, 5.0)));
  if (!need_models) return absl::OkStatus();
  std::vector<std::string> missing;
  for (const std::string& t : o.part_types) {
    const bool loaded =
        std::any_of(models.models().begin(), models.models().end(),
                    [&](const ppb::PartModelInfo& m) { return m.part_type() == t; });
    if (!loaded) missing.push_back(t);
  }
  if (missing.empty()) return absl::OkStatus();
  std::string list;
  for (const std::string& m : missing) absl::StrAppend(&list, list.empty() ? "" : ", ", m);
  return internal::Unavailable(kPerception,
                               absl::StrCat("part models not loaded yet (loading): ", list));
}

// ---- One-call steps ---------------------------------------------------------------------------

absl::StatusOr<MachineReport> GrpcCellPort::Machine() {
  CELL_ASSIGN_OR_RETURN(const rpb::GetMachineStateResponse m, impl_->MachineState());
  MachineReport r;
  r.door_open = m.door() == rpb::DOOR_STATE_OPEN;
  r.clamp_closed = m.clamp() == rpb::CLAMP_STATE_CLAMPED;
  r.machining = m.machining() == rpb::MACHINING_STATE_RUNNING;
  r.done = m.machining() == rpb::MACHINING_STATE_DONE;
  r.remaining_s = m.machining_remaining_s();
  // machining_cycles_total counts finished cycles; a running one has started too.
  r.cycles_started = static_cast<int>(m.machining_cycles_total()) + (r.machining ? 1 : 0);
  return r;
}

absl::StatusOr<StepReport> GrpcCellPort::SetDoor(bool open, const StopFn& stop) {
  StepReport r;
  rpb::SetDoorRequest request;
  request.set_target(open ? rpb::DOOR_STATE_OPEN : rpb::DOOR_STATE_CLOSED);
  CELL_ASSIGN_OR_RETURN(const rpb::SetDoorResponse response,
                        Unary(kRobot, "SetDoor", *impl_->robot_stub, &rpb::Robot::Stub::SetDoor,
                              request, impl_->o.door_deadline_s, stop));
  r.robot_s = response.duration_s();
  if (response.state() != request.target()) {
    r.ok = false;
    r.reason = absl::StrCat("door is ", rpb::DoorState_Name(response.state()), ", wanted ",
                            rpb::DoorState_Name(request.target()));
  }
  return r;
}

absl::StatusOr<StepReport> GrpcCellPort::SetClamp(bool closed) {
  StepReport r;
  CELL_ASSIGN_OR_RETURN(const double t0, impl_->Now());
  rpb::SetClampRequest request;
  request.set_target(closed ? rpb::CLAMP_STATE_CLAMPED : rpb::CLAMP_STATE_RELEASED);
  CELL_ASSIGN_OR_RETURN(const rpb::SetClampResponse response,
                        Unary(kRobot, "SetClamp", *impl_->robot_stub, &rpb::Robot::Stub::SetClamp,
                              request, impl_->o.robot_deadline_s));
  CELL_ASSIGN_OR_RETURN(const double t1, impl_->Now());
  r.robot_s = t1 - t0;
  if (response.state() != request.target()) {
    r.ok = false;
    r.reason = absl::StrCat("clamp is ", rpb::ClampState_Name(response.state()), ", wanted ",
                            rpb::ClampState_Name(request.target()));
  } else if (closed && !response.part_present()) {
    r.ok = false;
    r.reason = "clamped, but the fixture's part-present sensor sees no part";
  }
  return r;
}

absl::StatusOr<StepReport> GrpcCellPort::PressCycleStart(const StopFn& /*stop*/) {
  // robot.proto: the cycle-start signal is an IO call (no press motion).
  StepReport r;
  CELL_ASSIGN_OR_RETURN(
      const rpb::PressCycleStartResponse response,
      Unary(kRobot, "PressCycleStart", *impl_->robot_stub, &rpb::Robot::Stub::PressCycleStart,
            rpb::PressCycleStartRequest(), impl_->o.robot_deadline_s));
  if (response.machining() != rpb::MACHINING_STATE_RUNNING) {
    r.ok = false;
    r.reason = absl::StrCat("machine is ", rpb::MachiningState_Name(response.machining()),
                            " after cycle start");
  }
  return r;
}

absl::Status GrpcCellPort::StopMotion() {
  return Unary(kRobot, "CancelTrajectory", *impl_->robot_stub, &rpb::Robot::Stub::CancelTrajectory,
               rpb::CancelTrajectoryRequest(), impl_->o.robot_deadline_s)
      .status();
}

absl::StatusOr<bool> GrpcCellPort::Holding() {
  CELL_ASSIGN_OR_RETURN(const rpb::RobotState s, impl_->State());
  return s.gripper().object_held();
}

absl::StatusOr<double> GrpcCellPort::RobotTime() { return impl_->Now(); }

absl::StatusOr<SafetyReport> GrpcCellPort::Safety() {
  CELL_ASSIGN_OR_RETURN(
      const rpb::GetSafetyStateResponse response,
      Unary(kRobot, "GetSafetyState", *impl_->robot_stub, &rpb::Robot::Stub::GetSafetyState,
            rpb::GetSafetyStateRequest(), impl_->o.robot_deadline_s));
  const cpb::SafetyState& s = response.safety();
  SafetyReport r;
  r.emergency_stop = s.emergency_stop_pressed() || s.status() == cpb::SAFETY_STATUS_EMERGENCY_STOP;
  r.light_curtain = s.light_curtain_interrupted();
  r.door_open = s.door_interlock_open();
  r.protective_stop = s.status() == cpb::SAFETY_STATUS_PROTECTIVE_STOP;
  r.reset_required = s.reset_required();
  r.message = s.message();
  r.robot_time_s = s.stamp().robot_time_s();
  return r;
}

absl::Status GrpcCellPort::ResetSafety(const std::string& user) {
  rpb::ResetSafetyRequest request;
  request.set_operator_id(user);
  return Unary(kRobot, "ResetSafety", *impl_->robot_stub, &rpb::Robot::Stub::ResetSafety, request,
               impl_->o.robot_deadline_s)
      .status();
}

bool GrpcCellPort::Healthy(std::vector<std::string>* down) {
  bool all = true;
  for (Impl::HealthClient& h : impl_->health) {
    grpc::ClientContext context;
    internal::SetDeadline(context, impl_->o.health_deadline_s);
    grpc::health::v1::HealthCheckResponse response;
    const grpc::Status s =
        h.stub->Check(&context, grpc::health::v1::HealthCheckRequest(), &response);
    if (s.ok() && response.status() == grpc::health::v1::HealthCheckResponse::SERVING) continue;
    all = false;
    if (down != nullptr) down->push_back(h.service);
  }
  return all;
}

}  // namespace cell::supervisor
