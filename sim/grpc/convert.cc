#include "sim/grpc/convert.h"

#include <openssl/evp.h>

#include <chrono>
#include <cmath>
#include <fstream>
#include <iterator>
#include <memory>

#include "absl/strings/str_cat.h"

namespace cell::sim {
namespace {

namespace cpb = ::cell::common::v1;
namespace rpb = ::cell::robot::v1;

using internal::IndexOf;

cpb::Vector3 ToVector3(const Eigen::Vector3d& v) {
  cpb::Vector3 out;
  out.set_x(v.x());
  out.set_y(v.y());
  out.set_z(v.z());
  return out;
}

}  // namespace

// --- Internal -------------------------------------------------------------------------------

int internal::IndexOf(const std::vector<std::string>& names, const std::string& name) {
  for (size_t i = 0; i < names.size(); ++i) {
    if (names[i] == name) return static_cast<int>(i);
  }
  return -1;
}

absl::Status internal::CheckFinite(absl::string_view field, double value) {
  if (std::isfinite(value)) return absl::OkStatus();
  return absl::InvalidArgumentError(absl::StrCat(field, " = ", value, " is not finite"));
}

// --- Geometry and time ----------------------------------------------------------------------

absl::StatusOr<Eigen::Isometry3d> PoseFromProto(const cpb::Pose& pose, absl::string_view field) {
  const cpb::Vector3& t = pose.translation();
  const cpb::Quaternion& r = pose.rotation();
  for (auto [name, v] : {std::pair{"translation.x", t.x()}, std::pair{"translation.y", t.y()},
                         std::pair{"translation.z", t.z()}, std::pair{"rotation.w", r.w()},
                         std::pair{"rotation.x", r.x()}, std::pair{"rotation.y", r.y()},
                         std::pair{"rotation.z", r.z()}}) {
    if (!std::isfinite(v)) {
      return absl::InvalidArgumentError(absl::StrCat(field, ".", name, " = ", v, " is not finite"));
    }
  }
  Eigen::Quaterniond q(r.w(), r.x(), r.y(), r.z());
  const double norm = q.norm();
  if (std::abs(norm - 1.0) > 1e-3) {
    return absl::InvalidArgumentError(
        absl::StrCat(field, ".rotation (w ", r.w(), ", x ", r.x(), ", y ", r.y(), ", z ", r.z(),
                     ") has norm ", norm, ", expected a unit quaternion (within 1e-3)"));
  }
  q.normalize();
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.linear() = q.toRotationMatrix();
  X.translation() = Eigen::Vector3d(t.x(), t.y(), t.z());
  return X;
}

void PoseToProto(const Eigen::Isometry3d& X_AB, cpb::Pose* out) {
  *out->mutable_translation() = ToVector3(X_AB.translation());
  const Eigen::Quaterniond q(X_AB.rotation());
  cpb::Quaternion* r = out->mutable_rotation();
  r->set_w(q.w());
  r->set_x(q.x());
  r->set_y(q.y());
  r->set_z(q.z());
}

void StampToProto(double robot_time_s, cpb::Stamp* out) {
  out->set_robot_time_s(robot_time_s);
  const auto now = std::chrono::system_clock::now().time_since_epoch();
  const auto ns = std::chrono::duration_cast<std::chrono::nanoseconds>(now).count();
  out->mutable_wall_time()->set_seconds(ns / 1000000000);
  out->mutable_wall_time()->set_nanos(static_cast<int32_t>(ns % 1000000000));
}

// --- Robot model ----------------------------------------------------------------------------

bool IsGripperJoint(const model::RobotModel& robot, const std::string& joint) {
  auto it = robot.groups().find("gripper");
  if (it == robot.groups().end()) return joint == "finger_left";
  return IndexOf(it->second, joint) >= 0;
}

std::vector<int> ArmJointIndices(const model::RobotModel& robot) {
  std::vector<int> indices;
  const auto& actuated = robot.actuated_joints();
  for (size_t i = 0; i < actuated.size(); ++i) {
    if (!IsGripperJoint(robot, actuated[i])) indices.push_back(static_cast<int>(i));
  }
  return indices;
}

std::string FlangeLink(const model::RobotModel& robot) {
  if (robot.FindLink(kFlangeFrame) != nullptr) return kFlangeFrame;
  std::string link = "camera_optical";
  for (size_t guard = 0; guard <= robot.joints().size(); ++guard) {
    const model::Joint* parent = nullptr;
    for (const model::Joint& j : robot.joints()) {
      if (j.child_link == link) parent = &j;
    }
    if (parent == nullptr || parent->type != model::JointType::kFixed) return link;
    link = parent->parent_link;
  }
  return link;
}

Eigen::Isometry3d FlangeToFrame(const model::RobotModel& robot, const std::string& frame) {
  const Eigen::VectorXd q = Eigen::VectorXd::Zero(robot.actuated_joints().size());
  const auto X_base_flange = robot.ForwardKinematics(q, FlangeLink(robot));
  const auto X_base_frame = robot.ForwardKinematics(q, frame);
  if (!X_base_flange.ok() || !X_base_frame.ok()) return Eigen::Isometry3d::Identity();
  return X_base_flange->inverse() * *X_base_frame;
}

absl::StatusOr<std::string> Sha256OfFiles(const std::vector<std::string>& paths) {
  std::unique_ptr<EVP_MD_CTX, decltype(&EVP_MD_CTX_free)> ctx(EVP_MD_CTX_new(), EVP_MD_CTX_free);
  if (ctx == nullptr || EVP_DigestInit_ex(ctx.get(), EVP_sha256(), nullptr) != 1) {
    return absl::InternalError("OpenSSL SHA-256 is not available");
  }
  for (const std::string& path : paths) {
    std::ifstream in(path, std::ios::binary);
    if (!in) return absl::NotFoundError(absl::StrCat("cannot read ", path));
    const std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    EVP_DigestUpdate(ctx.get(), bytes.data(), bytes.size());
  }
  unsigned char digest[EVP_MAX_MD_SIZE];
  unsigned int size = 0;
  EVP_DigestFinal_ex(ctx.get(), digest, &size);
  std::string hex;
  static constexpr char kHex[] = "0123456789abcdef";
  for (unsigned int i = 0; i < size; ++i) {
    hex += kHex[digest[i] >> 4];
    hex += kHex[digest[i] & 15];
  }
  return hex;
}

void RobotDescriptionToProto(const model::RobotModel& robot, const model::CellDescription& cell,
                             rpb::GetRobotInfoResponse* out) {
  out->set_robot_name(robot.name());
  const auto& actuated = robot.actuated_joints();
  for (int i : ArmJointIndices(robot)) {
    const model::Joint& j = *robot.FindJoint(actuated[i]);
    rpb::JointInfo* info = out->add_joints();
    info->set_name(j.name);
    info->set_type(j.type == model::JointType::kPrismatic ? rpb::JOINT_TYPE_PRISMATIC
                                                          : rpb::JOINT_TYPE_REVOLUTE);
    info->set_position_min(j.limits.lower);
    info->set_position_max(j.limits.upper);
    info->set_velocity_max(j.limits.velocity);
    info->set_acceleration_max(j.limits.acceleration);
    info->set_jerk_max(j.limits.jerk);
    info->set_effort_max(j.limits.effort);
  }
  if (const model::Joint* finger = robot.FindJoint("finger_left"); finger != nullptr) {
    // Both fingers move symmetrically: the opening is twice the finger joint's position.
    rpb::GripperInfo* g = out->mutable_gripper();
    g->set_width_min(2 * finger->limits.lower);
    g->set_width_max(2 * finger->limits.upper);
    g->set_force_max(finger->limits.effort);
    g->set_speed_max(2 * finger->limits.velocity);
    PoseToProto(FlangeToFrame(robot, "tcp"), g->mutable_x_flange_tcp());
  }
  for (const model::Station& s : cell.stations) {
    rpb::StationInfo* station = out->add_stations();
    station->set_station_id(s.name);
    PoseToProto(s.X_W_base, station->mutable_x_world_station());
  }
  if (auto safe = robot.named_poses().find("safe"); safe != robot.named_poses().end()) {
    for (int i : ArmJointIndices(robot)) out->add_safe_pose_positions(safe->second[i]);
  }
  out->set_simulated(true);
}

// --- State ----------------------------------------------------------------------------------

cpb::SafetyStatus SafetyStatusOf(const SafetySnapshot& s) {
  if (s.stopped) {
    return s.cause == SafetyCause::kEmergencyStop ? cpb::SAFETY_STATUS_EMERGENCY_STOP
                                                  : cpb::SAFETY_STATUS_PROTECTIVE_STOP;
  }
  if (s.retreating) return cpb::SAFETY_STATUS_WATCHDOG_RETREAT;
  if (s.watchdog_tripped) return cpb::SAFETY_STATUS_WATCHDOG_HOLD;
  return cpb::SAFETY_STATUS_NORMAL;
}

void SafetyStateToProto(const SafetySnapshot& s, double sim_time, cpb::SafetyState* out) {
  out->set_status(SafetyStatusOf(s));
  cpb::StopCause cause = cpb::STOP_CAUSE_NONE;
  if (s.stopped) {
    switch (s.cause) {
      case SafetyCause::kNone:
        cause = cpb::STOP_CAUSE_NONE;
        break;
      case SafetyCause::kEmergencyStop:
        cause = cpb::STOP_CAUSE_EMERGENCY_STOP;
        break;
      case SafetyCause::kLightCurtain:
        cause = cpb::STOP_CAUSE_LIGHT_CURTAIN;
        break;
      case SafetyCause::kDoorInterlock:
        cause = cpb::STOP_CAUSE_DOOR_INTERLOCK;
        break;
      case SafetyCause::kWatchdog:
        cause = cpb::STOP_CAUSE_HEARTBEAT_TIMEOUT;
        break;
    }
    out->set_message(absl::StrCat(s.reason, " at ", s.stopped_at, " s"));
    StampToProto(s.stopped_at, out->mutable_since());
    out->mutable_since()->clear_wall_time();  // the core records the stop on the robot clock
  } else if (s.retreating || s.watchdog_tripped) {
    cause = cpb::STOP_CAUSE_HEARTBEAT_TIMEOUT;
    out->set_message(s.reason);
  }
  out->set_cause(cause);
  out->set_emergency_stop_pressed(s.inputs.estop_pressed);
  out->set_light_curtain_interrupted(s.inputs.light_curtain_interrupted);
  out->set_door_interlock_open(s.inputs.door_interlock_open);
  out->set_brakes_engaged(s.stopped);
  out->set_reset_required(s.stopped);
  out->set_reset_possible(s.stopped && !s.inputs.estop_pressed &&
                          !s.inputs.light_curtain_interrupted && !s.inputs.door_interlock_open);
  const bool heartbeat = s.watchdog_armed && !s.watchdog_tripped;
  out->set_heartbeat_active(heartbeat);
  out->set_operational_mode(heartbeat ? cpb::OPERATIONAL_MODE_AUTOMATIC_EXTERNAL
                                      : cpb::OPERATIONAL_MODE_AUTOMATIC);
  StampToProto(sim_time, out->mutable_stamp());
}

void ArmJointStateToProto(const model::RobotModel& robot, const Eigen::VectorXd& q,
                          const Eigen::VectorXd& qd, const Eigen::VectorXd& tau,
                          const Eigen::VectorXd& temperature, double sim_time,
                          cpb::JointState* out) {
  for (int i : ArmJointIndices(robot)) {
    out->add_names(robot.actuated_joints()[i]);
    if (i < q.size()) out->add_positions(q[i]);
    if (i < qd.size()) out->add_velocities(qd[i]);
    if (i < tau.size()) out->add_efforts(tau[i]);
    if (i < temperature.size()) out->add_temperatures_degc(temperature[i]);
  }
  StampToProto(sim_time, out->mutable_stamp());
}

void RobotStateToProto(const RobotSnapshot& s, const model::RobotModel& robot,
                       const std::string& trajectory_id, const std::string& dynamics_model_id,
                       uint64_t sequence, rpb::RobotState* out) {
  out->set_sequence(sequence);
  ArmJointStateToProto(robot, s.q, s.qd, s.tau, s.temperature, s.sim_time, out->mutable_joints());
  rpb::GripperState* g = out->mutable_gripper();
  g->set_width(s.gripper_width);
  g->set_force(s.gripper_force);
  const int finger = IndexOf(robot.actuated_joints(), "finger_left");
  g->set_moving(finger >= 0 && finger < s.qd.size() && std::abs(s.qd[finger]) > 1e-3);
  g->set_object_held(s.object_held);
  PoseToProto(s.X_W_base_odometry, out->mutable_x_world_base_odometry());
  out->set_station_id(s.station);
  out->set_walking(s.moving && trajectory_id.empty());
  PoseToProto(s.X_base_tcp, out->mutable_x_base_tcp());
  SafetyStateToProto(s.safety, s.sim_time, out->mutable_safety());
  out->set_trajectory_id(trajectory_id);
  if (s.dynamics_model) out->set_dynamics_model_id(dynamics_model_id);
  StampToProto(s.sim_time, out->mutable_stamp());
  if (s.payload.has_value()) out->set_payload_mass(s.payload->mass);
}

}  // namespace cell::sim
