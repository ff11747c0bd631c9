#include "sim/core/test/sim_test_util.h"

#include <cmath>

#include "Eigen/Dense"

namespace cell::sim::testing {

std::vector<int> ArmIndices(const model::RobotModel& robot) {
  std::vector<int> out;
  const auto& names = robot.actuated_joints();
  const auto it = robot.groups().find("arm");
  for (size_t i = 0; i < names.size(); ++i) {
    bool in = it == robot.groups().end() ? names[i] != "finger_left" : false;
    if (it != robot.groups().end()) {
      for (const auto& n : it->second) in |= n == names[i];
    }
    if (in) out.push_back(static_cast<int>(i));
  }
  return out;
}

Eigen::VectorXd SidePose(const model::RobotModel& robot, double lift) {
  Eigen::VectorXd q = robot.named_poses().at("home");
  const auto& names = robot.actuated_joints();
  for (size_t i = 0; i < names.size(); ++i) {
    if (names[i] == "arm_joint_2") q[i] = lift;
    if (names[i] == "arm_joint_3") q[i] = 0.5;
    if (names[i] == "arm_joint_4") q[i] = 0.8;
  }
  return q;
}

JointTrajectory ArmMove(const model::RobotModel& robot, const Eigen::VectorXd& q_now,
                        const std::vector<Eigen::VectorXd>& goals, double seconds) {
  const std::vector<int> arm = ArmIndices(robot);
  JointTrajectory t;
  for (int i : arm) t.joint_names.push_back(robot.actuated_joints()[i]);
  // Start from the current state clamped into the limits (a joint at its limit may sit a hair
  // beyond it).
  Eigen::VectorXd start = q_now;
  for (int i : arm) {
    const model::JointLimits& l = robot.FindJoint(robot.actuated_joints()[i])->limits;
    start[i] = std::clamp(start[i], l.lower, l.upper);
  }
  std::vector<Eigen::VectorXd> points = {start};
  points.insert(points.end(), goals.begin(), goals.end());
  for (size_t p = 0; p < points.size(); ++p) {
    TrajectoryPoint pt;
    pt.time_from_start = seconds * static_cast<double>(p) / static_cast<double>(points.size() - 1);
    for (int i : arm) {
      pt.positions.push_back(points[p][i]);
      if (p == 0 || p + 1 == points.size()) pt.velocities.push_back(0.0);
    }
    t.points.push_back(pt);
  }
  return t;
}

ExecutionProgress Execute(RobotSim& sim, const JointTrajectory& t, ExecutionOptions options) {
  auto id = sim.StartTrajectory(t, options);
  if (!id.ok()) {
    ExecutionProgress p;
    p.done = true;
    p.message = std::string(id.status().message());
    return p;
  }
  uint64_t seq = 0;
  while (true) {
    auto p = sim.WaitProgress(*id, seq, [] { return false; });
    if (!p.ok() || !p->has_value()) return {};
    seq = (*p)->sequence;
    if ((*p)->done) return **p;
  }
}

std::optional<JointTrajectory> CartesianMove(const model::RobotModel& robot,
                                             const Eigen::VectorXd& q_now,
                                             const std::vector<Eigen::Isometry3d>& waypoints,
                                             double seconds_per_line, double step) {
  std::vector<Eigen::VectorXd> qs;
  std::vector<double> times;
  Eigen::VectorXd q = q_now;
  Eigen::Isometry3d from = *robot.ForwardKinematics(q_now, "tcp");
  double t = 0.0;
  for (const Eigen::Isometry3d& to : waypoints) {
    const double length = (to.translation() - from.translation()).norm();
    const double angle = Eigen::AngleAxisd(from.linear().transpose() * to.linear()).angle();
    const int n = std::max(2, static_cast<int>(std::ceil(std::max(length / step, angle / 0.1))));
    const Eigen::Quaterniond qa(from.linear()), qb(to.linear());
    for (int k = 1; k <= n; ++k) {
      const double s = static_cast<double>(k) / n;
      Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
      X.translation() = (1 - s) * from.translation() + s * to.translation();
      X.linear() = qa.slerp(s, qb).toRotationMatrix();
      auto solved = SolveIk(robot, X, q);
      if (!solved) return std::nullopt;
      q = *solved;
      qs.push_back(q);
      // Timing along each line: u = (1 - cos(πs)) / 2 over the evenly spaced points, so the
      // points are denser in time (the arm faster) near a line's ends.
      const double u = 0.5 - 0.5 * std::cos(M_PI * s);
      times.push_back(t + seconds_per_line * u);
    }
    t += seconds_per_line;
    from = to;
  }
  JointTrajectory traj = ArmMove(robot, q_now, {q_now}, 1.0);
  traj.points.resize(1);
  const std::vector<int> arm = ArmIndices(robot);
  for (size_t i = 0; i < qs.size(); ++i) {
    TrajectoryPoint p;
    p.time_from_start = times[i];
    for (int j : arm) p.positions.push_back(qs[i][j]);
    if (i + 1 == qs.size()) p.velocities.assign(arm.size(), 0.0);
    traj.points.push_back(p);
  }
  // Drop points that are not strictly later (a line's end is the next line's start).
  std::vector<TrajectoryPoint> kept = {traj.points.front()};
  for (size_t i = 1; i < traj.points.size(); ++i) {
    if (traj.points[i].time_from_start > kept.back().time_from_start + 1e-6) {
      kept.push_back(traj.points[i]);
    }
  }
  traj.points = kept;
  return traj;
}

std::optional<Eigen::VectorXd> SolveIk(const model::RobotModel& robot,
                                       const Eigen::Isometry3d& target,
                                       const Eigen::VectorXd& seed) {
  const std::vector<int> arm = ArmIndices(robot);
  Eigen::VectorXd q = seed;
  auto error = [&](const Eigen::VectorXd& x) {
    const Eigen::Isometry3d X = *robot.ForwardKinematics(x, "tcp");
    Eigen::Matrix<double, 6, 1> e;
    e.head<3>() = target.translation() - X.translation();
    const Eigen::AngleAxisd r(target.linear() * X.linear().transpose());
    e.tail<3>() = r.angle() * r.axis();
    return e;
  };
  for (int iter = 0; iter < 300; ++iter) {
    const Eigen::Matrix<double, 6, 1> e = error(q);
    if (e.head<3>().norm() < 5e-4 && e.tail<3>().norm() < 0.01) return q;
    Eigen::MatrixXd J(6, arm.size());
    for (size_t k = 0; k < arm.size(); ++k) {
      Eigen::VectorXd dq = q;
      dq[arm[k]] += 1e-6;
      J.col(k) = -(error(dq) - e) / 1e-6;
    }
    const double lambda = 0.01;
    const Eigen::MatrixXd JJt =
        J * J.transpose() + lambda * lambda * Eigen::MatrixXd::Identity(6, 6);
    const Eigen::VectorXd step = J.transpose() * JJt.ldlt().solve(e);
    for (size_t k = 0; k < arm.size(); ++k) {
      const model::JointLimits& l = robot.FindJoint(robot.actuated_joints()[arm[k]])->limits;
      q[arm[k]] = std::clamp(q[arm[k]] + std::clamp(step[k], -0.2, 0.2), l.lower, l.upper);
    }
  }
  return std::nullopt;
}

}  // namespace cell::sim::testing
