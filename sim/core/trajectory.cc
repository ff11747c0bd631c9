#include "sim/core/trajectory.h"

#include <cmath>
#include <set>

#include "absl/strings/str_cat.h"
#include "services/common/core/status_macros.h"

namespace cell::sim {
namespace {

const model::Joint* ActuatedJoint(const model::RobotModel& robot, const std::string& name) {
  for (const auto& a : robot.actuated_joints()) {
    if (a == name) return robot.FindJoint(name);
  }
  return nullptr;
}

absl::Status CheckVector(const std::string& field, const std::vector<double>& values,
                         size_t expected, bool optional) {
  if (optional && values.empty()) return absl::OkStatus();
  if (values.size() != expected) {
    return absl::InvalidArgumentError(absl::StrCat(
        field, " has ", values.size(), " values, expected ", expected, " (one per joint name)"));
  }
  for (size_t i = 0; i < values.size(); ++i) {
    if (!std::isfinite(values[i])) {
      return absl::InvalidArgumentError(
          absl::StrCat(field, "[", i, "] = ", values[i], " is not finite"));
    }
  }
  return absl::OkStatus();
}

}  // namespace

absl::Status ValidateTrajectory(const model::RobotModel& robot, const JointTrajectory& traj) {
  if (traj.joint_names.empty()) {
    return absl::InvalidArgumentError("trajectory.joint_names is empty");
  }
  std::set<std::string> seen;
  std::vector<const model::Joint*> joints;
  for (size_t j = 0; j < traj.joint_names.size(); ++j) {
    const std::string& name = traj.joint_names[j];
    const model::Joint* joint = ActuatedJoint(robot, name);
    if (joint == nullptr) {
      std::string known;
      for (const auto& a : robot.actuated_joints()) known += (known.empty() ? "" : ", ") + a;
      return absl::InvalidArgumentError(absl::StrCat("trajectory.joint_names[", j, "] '", name,
                                                     "' is not an actuated joint of ", robot.name(),
                                                     " (", known, ")"));
    }
    if (!seen.insert(name).second) {
      return absl::InvalidArgumentError(
          absl::StrCat("trajectory.joint_names[", j, "] '", name, "' appears twice"));
    }
    joints.push_back(joint);
  }
  if (traj.points.empty()) return absl::InvalidArgumentError("trajectory.points is empty");
  const size_t n = joints.size();
  double previous = -1.0;
  for (size_t p = 0; p < traj.points.size(); ++p) {
    const TrajectoryPoint& point = traj.points[p];
    const std::string field = absl::StrCat("trajectory.points[", p, "]");
    if (!std::isfinite(point.time_from_start) || point.time_from_start < 0.0) {
      return absl::InvalidArgumentError(absl::StrCat(
          field, ".time_from_start = ", point.time_from_start, " s must be finite and >= 0"));
    }
    if (point.time_from_start <= previous) {
      return absl::InvalidArgumentError(
          absl::StrCat(field, ".time_from_start = ", point.time_from_start,
                       " s is not after the previous point's ", previous, " s"));
    }
    previous = point.time_from_start;
    CELL_RETURN_IF_ERROR(CheckVector(field + ".positions", point.positions, n, false));
    CELL_RETURN_IF_ERROR(CheckVector(field + ".velocities", point.velocities, n, true));
    CELL_RETURN_IF_ERROR(CheckVector(field + ".accelerations", point.accelerations, n, true));
    for (size_t j = 0; j < n; ++j) {
      const model::JointLimits& l = joints[j]->limits;
      const double q = point.positions[j];
      const bool bounded = joints[j]->type != model::JointType::kContinuous;
      if (bounded && (q < l.lower - 1e-9 || q > l.upper + 1e-9)) {
        return absl::InvalidArgumentError(absl::StrCat(field, ".positions[", j, "] (",
                                                       joints[j]->name, ") = ", q, " outside [",
                                                       l.lower, ", ", l.upper, "]"));
      }
      if (!point.velocities.empty() && l.velocity > 0 &&
          std::abs(point.velocities[j]) > l.velocity * (1 + 1e-9)) {
        return absl::InvalidArgumentError(absl::StrCat(field, ".velocities[", j, "] (",
                                                       joints[j]->name, ") = ", point.velocities[j],
                                                       " exceeds the limit ", l.velocity));
      }
    }
  }
  return absl::OkStatus();
}

std::vector<int> JointIndices(const model::RobotModel& robot, const JointTrajectory& traj) {
  std::vector<int> indices;
  const auto& actuated = robot.actuated_joints();
  for (const auto& name : traj.joint_names) {
    for (size_t i = 0; i < actuated.size(); ++i) {
      if (actuated[i] == name) indices.push_back(static_cast<int>(i));
    }
  }
  return indices;
}

TrajectorySampler::TrajectorySampler(const JointTrajectory& traj) {
  const int n = static_cast<int>(traj.joint_names.size());
  auto vec = [n](const std::vector<double>& v) {
    Eigen::VectorXd out = Eigen::VectorXd::Zero(n);
    for (int i = 0; i < n && i < static_cast<int>(v.size()); ++i) out[i] = v[i];
    return out;
  };
  hold_ = vec(traj.points.front().positions);
  duration_ = traj.points.back().time_from_start;
  for (size_t p = 0; p + 1 < traj.points.size(); ++p) {
    const TrajectoryPoint& a = traj.points[p];
    const TrajectoryPoint& b = traj.points[p + 1];
    const double h = b.time_from_start - a.time_from_start;
    const Eigen::VectorXd q0 = vec(a.positions), q1 = vec(b.positions);
    // Without velocities, use the chord slopes (zero at the ends): a C1 path.
    auto slope = [&](size_t i) -> Eigen::VectorXd {
      const TrajectoryPoint& pt = traj.points[i];
      if (!pt.velocities.empty()) return vec(pt.velocities);
      if (i == 0 || i + 1 == traj.points.size()) return Eigen::VectorXd::Zero(n);
      const TrajectoryPoint& prev = traj.points[i - 1];
      const TrajectoryPoint& next = traj.points[i + 1];
      return (vec(next.positions) - vec(prev.positions)) /
             (next.time_from_start - prev.time_from_start);
    };
    const Eigen::VectorXd v0 = slope(p), v1 = slope(p + 1);
    const Eigen::VectorXd a0 = vec(a.accelerations), a1 = vec(b.accelerations);
    Segment s;
    s.t0 = a.time_from_start;
    s.t1 = b.time_from_start;
    s.coefficients.resize(n, 6);
    // Quintic with position, velocity and acceleration at both ends (accelerations 0 when not
    // given, which keeps the commanded jerk bounded at points).
    const double h2 = h * h, h3 = h2 * h, h4 = h3 * h, h5 = h4 * h;
    for (int j = 0; j < n; ++j) {
      const double c0 = q0[j], c1 = v0[j], c2 = a0[j] / 2;
      const double d = q1[j] - q0[j] - v0[j] * h - a0[j] * h2 / 2;
      const double dv = v1[j] - v0[j] - a0[j] * h;
      const double da = a1[j] - a0[j];
      const double c3 = (20 * d - 8 * dv * h + da * h2) / (2 * h3);
      const double c4 = (-30 * d + 14 * dv * h - 2 * da * h2) / (2 * h4);
      const double c5 = (12 * d - 6 * dv * h + da * h2) / (2 * h5);
      s.coefficients.row(j) << c0, c1, c2, c3, c4, c5;
    }
    segments_.push_back(std::move(s));
  }
  if (!segments_.empty()) {
    // Hold the last point after the end.
    hold_ = vec(traj.points.back().positions);
  }
}

JointSample TrajectorySampler::Sample(double t) const {
  JointSample out;
  const int n = static_cast<int>(hold_.size());
  if (segments_.empty() || t >= duration_) {
    out.q = hold_;
    out.qd = Eigen::VectorXd::Zero(n);
    out.qdd = Eigen::VectorXd::Zero(n);
    if (!segments_.empty() && t >= duration_) {
      // Exactly the end state of the last segment (its velocity may be non-zero by request).
      return Sample(std::nextafter(duration_, 0.0));
    }
    return out;
  }
  size_t i = 0;
  while (i + 1 < segments_.size() && t >= segments_[i].t1) ++i;
  const Segment& s = segments_[i];
  const double tau = std::max(0.0, t - s.t0);
  const Eigen::MatrixXd& c = s.coefficients;
  const double t2 = tau * tau, t3 = t2 * tau, t4 = t3 * tau, t5 = t4 * tau;
  out.q = c.col(0) + c.col(1) * tau + c.col(2) * t2 + c.col(3) * t3 + c.col(4) * t4 + c.col(5) * t5;
  out.qd =
      c.col(1) + 2 * c.col(2) * tau + 3 * c.col(3) * t2 + 4 * c.col(4) * t3 + 5 * c.col(5) * t4;
  out.qdd = 2 * c.col(2) + 6 * c.col(3) * tau + 12 * c.col(4) * t2 + 20 * c.col(5) * t3;
  return out;
}

}  // namespace cell::sim
