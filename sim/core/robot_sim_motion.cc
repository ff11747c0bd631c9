// RobotSim: trajectory execution, progress, retreat and the gripper inside the control loop.
#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <map>
#include <string>
#include <utility>
#include <vector>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "sim/core/physics/world.h"
#include "sim/core/robot_sim.h"
#include "sim/core/robot_sim_internal.h"

namespace cell::sim {
void RobotSim::UpdateMotionLocked(Eigen::VectorXd& q_des, Eigen::VectorXd& qd_des,
                                  Eigen::VectorXd& qdd_des) {
  if (trajectory_ == nullptr) return;
  ActiveTrajectory& a = *trajectory_;
  const double s = a.options.speed_scaling;
  const double t = (world_->time() - a.start_time) * s;
  const JointSample d = a.sampler.Sample(t);
  q_des = a.q_start;
  for (size_t k = 0; k < a.indices.size(); ++k) {
    q_des[a.indices[k]] = d.q[k];
    qd_des[a.indices[k]] = d.qd[k] * s;
    qdd_des[a.indices[k]] = d.qdd[k] * s * s;
  }
  // The gripper is not part of an arm trajectory: it keeps its own target.
  const int finger = IndexOf(robot_->actuated_joints(), "finger_left");
  if (finger >= 0) q_des[finger] = world_->JointPositions()[finger];
  q_hold_ = q_des;
  if (std::fmod(world_->time(), 0.1) < world_->time_step()) {
    path_history_.push_back(world_->JointPositions());
    if (path_history_.size() > 600) path_history_.erase(path_history_.begin());
  }
}

void RobotSim::RecordProgressLocked(const Eigen::VectorXd& q_des,
                                    const std::vector<Contact>* contacts,
                                    const std::set<int>& held) {
  if (trajectory_ == nullptr) return;
  ActiveTrajectory& a = *trajectory_;
  const double now = world_->time();
  const double t = (now - a.start_time) * a.options.speed_scaling;
  const Eigen::VectorXd q = world_->JointPositions();
  const Eigen::VectorXd qd = world_->JointVelocities();
  ExecutionProgress& p = a.progress;
  p.time_from_start = std::min(t, a.sampler.duration());
  double max_err = 0.0;
  p.joint_error.resize(a.indices.size());
  p.positions.resize(a.indices.size());
  p.velocities.resize(a.indices.size());
  p.efforts.resize(a.indices.size());
  for (size_t k = 0; k < a.indices.size(); ++k) {
    const int i = a.indices[k];
    p.joint_error[k] = q_des[i] - q[i];
    p.positions[k] = q[i];
    p.velocities[k] = qd[i];
    p.efforts[k] = last_tau_[i];
    max_err = std::max(max_err, std::abs(p.joint_error[k]));
  }
  p.max_joint_error = std::max(p.max_joint_error, max_err);
  if (contacts != nullptr) {
    // Only a part the gripper holds is expected contact (open jaws touching one on both sides
    // are not holding it).
    AddRobotContactsLocked(*contacts, gripper_->holding ? held : std::set<int>{}, &a.contacts);
  }
  const auto tcp_des = robot_->ForwardKinematics(q_des, "tcp");
  const auto tcp = robot_->ForwardKinematics(q, "tcp");
  if (tcp_des.ok() && tcp.ok()) {
    p.tcp_error = (tcp_des->translation() - tcp->translation()).norm();
    p.tcp_rotation_error = RotationAngle(tcp_des->linear(), tcp->linear());
    p.max_tcp_error = std::max(p.max_tcp_error, p.tcp_error);
  }
  p.object_held = gripper_->holding;
  p.sim_time = now;

  if (a.options.path_tolerance > 0 && p.tcp_error > a.options.path_tolerance) {
    FinishTrajectoryLocked(
        ExecutionOutcome::kTrackingError,
        absl::StrCat("tcp error ", p.tcp_error * 1000, " mm > ", a.options.path_tolerance * 1000,
                     " mm at t=", t, " s", RobotContactsLocked()));
    return;
  }
  if (a.options.stop_on_object_lost && !gripper_->holding) {
    FinishTrajectoryLocked(ExecutionOutcome::kObjectLost,
                           "the gripper lost its object" + RobotContactsLocked());
    return;
  }
  if (a.cancel_requested) {
    FinishTrajectoryLocked(ExecutionOutcome::kCancelled, "cancelled");
    return;
  }
  if (t >= a.sampler.duration()) {
    const double goal = a.options.goal_tolerance > 0 ? a.options.goal_tolerance : 0.01;
    const double settle =
        a.options.goal_time_tolerance_s > 0 ? a.options.goal_time_tolerance_s : 1.0;
    if (max_err <= goal) {
      FinishTrajectoryLocked(
          a.retreat ? ExecutionOutcome::kWatchdogRetreat : ExecutionOutcome::kSucceeded,
          a.retreat ? retreat_reason_ : "");
      return;
    }
    if (t - a.sampler.duration() > settle * a.options.speed_scaling) {
      FinishTrajectoryLocked(
          ExecutionOutcome::kGoalNotReached,
          absl::StrCat("joint error ", max_err, " > goal tolerance ", goal, " after ", settle, " s",
                       WorstJointLocked(), RobotContactsLocked()));
      return;
    }
  }
  if (now >= a.next_progress) {
    ++p.sequence;
    a.next_progress = now + 1.0 / a.options.progress_rate_hz;
  }
}

void RobotSim::FinishTrajectoryLocked(ExecutionOutcome outcome, const std::string& message) {
  if (trajectory_ == nullptr) return;
  ExecutionProgress p = trajectory_->progress;
  p.done = true;
  p.outcome = outcome;
  p.message = message;
  ++p.sequence;
  // The last 64 ended trajectories stay queryable; the oldest goes first (ids are not in
  // lexicographic order: "traj-100" < "traj-11").
  if (finished_.insert_or_assign(p.id, p).second) finished_order_.push_back(p.id);
  while (finished_order_.size() > 64) {
    finished_.erase(finished_order_.front());
    finished_order_.pop_front();
  }
  // Hold where the arm is now (not where the trajectory wanted it).
  q_hold_ = world_->JointPositions();
  if (trajectory_->retreat) retreating_ = false;
  trajectory_.reset();
}

void RobotSim::StartRetreatLocked(const std::string& why) {
  retreat_reason_ = why;
  const bool was_moving = trajectory_ != nullptr;
  if (!was_moving) path_history_.clear();  // at rest: straight to the safe pose
  if (trajectory_ != nullptr) FinishTrajectoryLocked(ExecutionOutcome::kWatchdogRetreat, why);
  if (walk_ != nullptr && walk_->active) {
    // Stop walking where the base is; the station is unknown now.
    walk_->active = false;
    walk_->result.outcome = WalkOutcome::kWatchdogRetreat;
    walk_->result.X_W_base_odometry = X_W_base_odometry_;
    ++walk_->generation;
    station_.clear();
  }
  // Back along the way the interrupted trajectory came (newest first), a path known to be free,
  // then to the safe pose (a tucked posture taught for this), all at reduced speed.
  const auto& names = robot_->actuated_joints();
  JointTrajectory retreat;
  const int finger = IndexOf(names, "finger_left");
  for (int i = 0; i < static_cast<int>(names.size()); ++i) {
    if (i != finger) retreat.joint_names.push_back(names[i]);
  }
  std::vector<Eigen::VectorXd> waypoints = {world_->JointPositions()};
  for (auto it = path_history_.rbegin(); it != path_history_.rend(); ++it) {
    if ((*it - waypoints.back()).cwiseAbs().maxCoeff() > 0.05) waypoints.push_back(*it);
  }
  waypoints.push_back(robot_->named_poses().at("safe"));
  double t = 0.0;
  for (size_t w = 0; w < waypoints.size(); ++w) {
    if (w > 0) {
      double seg = 0.05;
      for (int i = 0; i < static_cast<int>(names.size()); ++i) {
        if (i == finger) continue;
        const double v =
            robot_->FindJoint(names[i])->limits.velocity * options_.retreat_speed_scaling;
        seg = std::max(seg, 1.875 * std::abs(waypoints[w][i] - waypoints[w - 1][i]) / v);
      }
      t += seg;
    }
    TrajectoryPoint p;
    p.time_from_start = t;
    for (int i = 0; i < static_cast<int>(names.size()); ++i) {
      if (i == finger) continue;
      // Clamp into limits (a history sample may sit a hair outside after a stop).
      const model::JointLimits& l = robot_->FindJoint(names[i])->limits;
      p.positions.push_back(std::clamp(waypoints[w][i], l.lower, l.upper));
      if (w == 0 || w + 1 == waypoints.size()) p.velocities.push_back(0.0);
    }
    if (w != 0 && w + 1 != waypoints.size()) p.velocities.clear();
    retreat.points.push_back(std::move(p));
  }
  // Velocities only at the ends: the sampler derives interior slopes.
  for (size_t w = 1; w + 1 < retreat.points.size(); ++w) retreat.points[w].velocities.clear();
  auto a = std::make_unique<ActiveTrajectory>(retreat);
  a->id = "watchdog-retreat";
  a->indices = JointIndices(*robot_, retreat);
  a->options.speed_scaling = 1.0;
  a->options.progress_rate_hz = 50.0;
  a->q_start = world_->JointPositions();
  a->start_time = world_->time();
  a->duration = a->sampler.duration();
  a->retreat = true;
  a->progress.id = a->id;
  a->progress.joint_names = retreat.joint_names;
  a->progress.duration = a->duration;
  trajectory_ = std::move(a);
  retreating_ = true;
  path_history_.clear();
}

void RobotSim::UpdateGripperLocked(double& finger_force) {
  const int finger = IndexOf(robot_->actuated_joints(), "finger_left");
  if (finger < 0) return;
  GripperState& g = *gripper_;
  const double dt = world_->time_step();
  const double p = world_->JointPositions()[finger];
  const double v = world_->JointVelocities()[finger];
  if (g.active) {
    const double step = g.command.speed / 2 * dt;  // each finger moves at half the width rate
    g.ramp =
        g.ramp < g.target ? std::min(g.target, g.ramp + step) : std::max(g.target, g.ramp - step);
  }
  double force_limit = g.force_limit;
  for (const ActiveFault& f : faults_) {
    if (f.command.type == FaultType::kPartSlip && g.holding && world_->time() >= f.starts) {
      // The grip weakens: to nothing for a drop, else to `magnitude` N (default 15 N), so the
      // part slides in the fingers under its weight and inertia.
      const double weak =
          f.command.drop ? 0.0 : (f.command.magnitude > 0 ? f.command.magnitude : 15.0);
      force_limit = std::min(force_limit, weak);
    }
  }
  // Position servo of the finger (N along its axis), limited to the commanded force.
  const double kp = 2000.0, kd = 20.0;  // a light jaw: kd·dt/m stays well below 1
  double force = kp * (g.ramp - p) - kd * v;
  // Gripping (the Robot API's contract: the force is the grip force when closing on an
  // object): once an object holds the jaws more than kBlocked behind the ramp, they press with
  // the commanded force, rising at kSqueezeRate, as an industrial gripper in grip mode does.
  // The servo alone would press with kp times the gap to the closed width (22 N on a 22 mm
  // part closed to 0), a grip that depends on the part's width.
  constexpr double kBlocked = 0.001;       // m
  constexpr double kSqueezeRate = 5000.0;  // N/s: the full 120 N within 25 ms
  const bool blocked = g.command.action == GripperAction::kClose && p - g.ramp > kBlocked;
  g.squeeze =
      blocked ? std::min(force_limit, std::max(g.squeeze, -force) + kSqueezeRate * dt) : 0.0;
  if (blocked) force = std::min(force, -g.squeeze - kd * v);
  finger_force = std::clamp(force, -force_limit, force_limit);
  g.measured_force = std::abs(finger_force);

  // Contact of both jaws with the same part = held.
  g.holding = !HeldPartsLocked().empty() && g.command.action == GripperAction::kClose;

  if (!g.active) return;
  const double now = world_->time();
  const bool at_target = std::abs(g.ramp - g.target) < 1e-9 && std::abs(p - g.target) < 5e-4;
  g.stalled_for =
      std::abs(v) < 2e-3 && std::abs(g.ramp - g.target) < 1e-9 ? g.stalled_for + dt : 0.0;
  const bool stalled = g.stalled_for > 0.05;
  if (at_target || stalled || now - g.started > 10.0) {
    g.active = false;
    GripperResult& r = g.result;
    r.width = 2 * p;
    r.force = g.measured_force;
    r.duration = now - g.started;
    r.sim_time = now;
    r.object_held = g.holding;
    if (g.command.action == GripperAction::kClose) {
      r.outcome = g.holding ? GripperOutcome::kObjectGripped
                            : (at_target ? GripperOutcome::kNoObject : GripperOutcome::kObstructed);
    } else {
      r.outcome = at_target ? GripperOutcome::kWidthReached : GripperOutcome::kObstructed;
    }
    ++g.generation;
  }
}

}  // namespace cell::sim

namespace cell::sim {
std::string RobotSim::WorstJointLocked() const {
  if (trajectory_ == nullptr) return "";
  const ActiveTrajectory& a = *trajectory_;
  const ExecutionProgress& p = a.progress;
  size_t worst = 0;
  for (size_t k = 0; k < p.joint_error.size(); ++k) {
    if (std::abs(p.joint_error[k]) > std::abs(p.joint_error[worst])) worst = k;
  }
  if (worst >= p.joint_error.size()) return "";
  const std::string& joint = robot_->actuated_joints()[a.indices[worst]];
  std::string out =
      absl::StrCat(" (", joint, " off by ", p.joint_error[worst], " at ", p.positions[worst],
                   " moving ", p.velocities[worst], "/s, effort ", p.efforts[worst]);
  if (const model::Joint* j = robot_->FindJoint(joint); j != nullptr) {
    absl::StrAppend(&out, " of ", j->limits.effort, ", limits [", j->limits.lower, ", ",
                    j->limits.upper, "]");
  }
  return out + ")";
}

void RobotSim::AddRobotContactsLocked(const std::vector<Contact>& contacts,
                                      const std::set<int>& held,
                                      std::map<std::string, StrongestContact>* strongest) const {
  std::map<int, std::string> part_names;
  for (const PartRecord& r : part_records_) part_names[r.body] = r.id;
  auto name = [&](const std::string& body) -> std::string {
    if (body.rfind("part:", 0) == 0) {
      const int id = std::atoi(body.c_str() + 5);
      auto it = part_names.find(id);
      return it != part_names.end() ? it->second : body;
    }
    const size_t colon = body.find(':');
    return colon == std::string::npos ? body : body.substr(colon + 1);
  };
  std::map<std::string, StrongestContact>& pairs = *strongest;
  auto keep = [&](const std::string& key, const Contact& c) {
    StrongestContact& k = pairs[key];
    if (c.normal_force > k.force) k = {c.normal_force, c.p_W};
  };
  for (const Contact& c : contacts) {
    const bool a_link = c.body_a.rfind("link:", 0) == 0;
    const bool b_link = c.body_b.rfind("link:", 0) == 0;
    auto is_held = [&](const std::string& body) {
      return body.rfind("part:", 0) == 0 && held.count(std::atoi(body.c_str() + 5)) > 0;
    };
    if (!a_link && !b_link) {
      // The held part caught on something drags the arm too.
      const bool a_held = is_held(c.body_a), b_held = is_held(c.body_b);
      if (a_held == b_held || c.normal_force <= 5.0) continue;
      keep(
          "held " + name(a_held ? c.body_a : c.body_b) + " ~ " + name(a_held ? c.body_b : c.body_a),
          c);
      continue;
    }
    const std::string& link = a_link ? c.body_a : c.body_b;
    const std::string& other = a_link ? c.body_b : c.body_a;
    if (is_held(other)) continue;
    if (c.normal_force <= 5.0) continue;
    keep(name(link) + " ~ " + name(other), c);
  }
}

std::string RobotSim::RobotContactsLocked() const {
  if (trajectory_ == nullptr || trajectory_->contacts.empty()) return "";
  std::vector<std::pair<double, std::string>> sorted;
  for (const auto& [pair, c] : trajectory_->contacts) sorted.emplace_back(c.force, pair);
  std::sort(sorted.rbegin(), sorted.rend());
  std::string out = "; on the way the robot pressed on ";
  for (size_t i = 0; i < sorted.size() && i < 4; ++i) {
    const Eigen::Vector3d& p = trajectory_->contacts.at(sorted[i].second).p_W;
    absl::StrAppend(
        &out, i > 0 ? ", " : "", sorted[i].second, " (",
        static_cast<int>(std::lround(sorted[i].first)),
        absl::StrFormat(" N at most, at (%.3f, %.3f, %.3f) m in world)", p.x(), p.y(), p.z()));
  }
  return out;
}
}  // namespace cell::sim
