// GrpcCellPort's helpers (grpc_cell_port_internal.h): the status mapping of cell_port.h, the
// stop watch that cancels a call, deadlines and conversions.
#include <cmath>

#include "absl/strings/cord.h"
#include "services/common/grpc/status.h"
#include "services/supervisor/grpc/grpc_cell_port_internal.h"

namespace cell::supervisor {

std::string ServiceOf(const absl::Status& status) {
  const auto payload = status.GetPayload(kServicePayloadUrl);
  return payload.has_value() ? std::string(*payload) : "";
}

namespace internal {

absl::Status Unavailable(const char* service, const std::string& detail) {
  absl::Status s = absl::UnavailableError(absl::StrCat(service, " unavailable: ", detail));
  s.SetPayload(kServicePayloadUrl, absl::Cord(service));
  return s;
}

absl::Status MapError(const char* service, const char* call, const grpc::Status& status) {
  const absl::Status s = common::FromGrpcStatus(status);
  const std::string detail = absl::StrCat(call, ": ", s.message());
  const bool robot = std::string(service) == kRobot;
  switch (s.code()) {
    case absl::StatusCode::kUnavailable:
    case absl::StatusCode::kDeadlineExceeded:
      return Unavailable(service,
                         absl::StrCat(detail, " (", absl::StatusCodeToString(s.code()), ")"));
    case absl::StatusCode::kFailedPrecondition:
      // The robot refuses because of its safety state (or a refused IO): the supervisor reads
      // Safety(). A planning service that is not ready (perception loading its models) is a
      // service the supervisor must wait for.
      if (robot) return absl::FailedPreconditionError(absl::StrCat("robot refused ", detail));
      return Unavailable(service, absl::StrCat(detail, " (not ready)"));
    default:
      return absl::Status(s.code(), absl::StrCat(service, " ", detail));
  }
}

StopWatch::StopWatch(grpc::ClientContext& context, const StopFn& stop) {
  if (!stop) return;
  if (stop()) {
    fired_ = true;
    context.TryCancel();
    return;
  }
  thread_ = std::thread([this, &context, stop] {
    while (!done_.load()) {
      if (stop()) {
        fired_ = true;
        context.TryCancel();
        return;
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
  });
}

StopWatch::~StopWatch() {
  done_ = true;
  if (thread_.joinable()) thread_.join();
}

void SetDeadline(grpc::ClientContext& context, double seconds) {
  context.set_deadline(std::chrono::system_clock::now() +
                       std::chrono::microseconds(static_cast<int64_t>(seconds * 1e6)));
}

void PoseToProto(const Eigen::Isometry3d& X, cpb::Pose* out) {
  const Eigen::Quaterniond q(X.linear());
  out->mutable_translation()->set_x(X.translation().x());
  out->mutable_translation()->set_y(X.translation().y());
  out->mutable_translation()->set_z(X.translation().z());
  out->mutable_rotation()->set_w(q.w());
  out->mutable_rotation()->set_x(q.x());
  out->mutable_rotation()->set_y(q.y());
  out->mutable_rotation()->set_z(q.z());
}

cpb::Pose ToProto(const Eigen::Isometry3d& X) {
  cpb::Pose p;
  PoseToProto(X, &p);
  return p;
}

absl::StatusOr<Eigen::Isometry3d> PoseFromProto(const cpb::Pose& pose, bool has,
                                                const std::string& field) {
  if (!has) return absl::InvalidArgumentError(absl::StrCat(field, " is unset"));
  const cpb::Quaternion& r = pose.rotation();
  Eigen::Quaterniond q(r.w(), r.x(), r.y(), r.z());
  const double n = q.norm();
  if (!std::isfinite(n) || std::abs(n - 1.0) > 1e-3) {
    return absl::InvalidArgumentError(
        absl::StrCat(field, ".rotation has norm ", n, ": not a unit quaternion"));
  }
  q.normalize();
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.linear() = q.toRotationMatrix();
  X.translation() =
      Eigen::Vector3d(pose.translation().x(), pose.translation().y(), pose.translation().z());
  if (!X.matrix().allFinite()) return absl::InvalidArgumentError(absl::StrCat(field, ": NaN"));
  return X;
}

Eigen::Isometry3d LookAt(const Eigen::Vector3d& eye, const Eigen::Vector3d& target) {
  const Eigen::Vector3d z = (target - eye).normalized();
  const Eigen::Vector3d x = z.cross(Eigen::Vector3d::UnitZ()).normalized();
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.linear().col(0) = x;
  X.linear().col(1) = z.cross(x);
  X.linear().col(2) = z;
  X.translation() = eye;
  return X;
}

double YawClosestTo(const Eigen::Matrix3d& R_B_belt, const Eigen::Matrix3d& R_P_T,
                    const Eigen::Matrix3d& R_B_hold) {
  const Eigen::Matrix3d M = R_P_T * R_B_hold.transpose() * R_B_belt;
  return std::atan2(M(0, 1) - M(1, 0), M(0, 0) + M(1, 1));
}

double Duration(const cpb::JointTrajectory& t) {
  return t.points().empty() ? 0.0 : t.points(t.points_size() - 1).time_from_start_s();
}

cpb::JointTrajectory Reversed(const cpb::JointTrajectory& t) {
  cpb::JointTrajectory out;
  *out.mutable_joint_names() = t.joint_names();
  const double T = Duration(t);
  for (int i = t.points_size() - 1; i >= 0; --i) {
    const cpb::JointTrajectoryPoint& p = t.points(i);
    cpb::JointTrajectoryPoint* r = out.add_points();
    r->set_time_from_start_s(T - p.time_from_start_s());
    *r->mutable_positions() = p.positions();
    for (double v : p.velocities()) r->add_velocities(-v);
    *r->mutable_accelerations() = p.accelerations();
  }
  return out;
}

std::string OutcomeName(mpb::PlanOutcome o) {
  std::string name = mpb::PlanOutcome_Name(o);
  const std::string prefix = "PLAN_OUTCOME_";
  return name.rfind(prefix, 0) == 0 ? name.substr(prefix.size()) : name;
}

std::string OutcomeName(rpb::ExecutionOutcome o) {
  std::string name = rpb::ExecutionOutcome_Name(o);
  const std::string prefix = "EXECUTION_OUTCOME_";
  return name.rfind(prefix, 0) == 0 ? name.substr(prefix.size()) : name;
}

}  // namespace internal
}  // namespace cell::supervisor
