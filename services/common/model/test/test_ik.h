#pragma once
// Test helper: a small damped-least-squares IK over RobotModel::ForwardKinematics, used to show
// that the cell's geometry lets the arm reach what the cycle needs (motion planning proper comes
// later). Numerical Jacobian, joint limits clamped, deterministic restarts.

#include <algorithm>
#include <functional>
#include <optional>
#include <random>
#include <string>
#include <vector>

#include "Eigen/Core"
#include "Eigen/Geometry"
#include "services/common/model/robot_model.h"

namespace cell::model::testing {

struct IkTarget {
  std::string frame = "tcp";
  Eigen::Isometry3d X_base_target = Eigen::Isometry3d::Identity();  ///< in the robot's root frame
  bool free_roll = false;  ///< only the frame's z axis must match (rotation about it is free)
};

struct IkResult {
  Eigen::VectorXd q;
  double position_error = 0.0;  ///< m
  double angle_error = 0.0;     ///< rad
};

// Pose error (position, rotation vector) of frame pose X towards the target.
inline Eigen::Matrix<double, 6, 1> IkError(const Eigen::Isometry3d& X, const IkTarget& t) {
  Eigen::Matrix<double, 6, 1> e;
  e.head<3>() = t.X_base_target.translation() - X.translation();
  if (t.free_roll) {
    const Eigen::Vector3d z = X.linear().col(2), z_star = t.X_base_target.linear().col(2);
    const Eigen::Vector3d axis = z.cross(z_star);
    const double s = axis.norm(), c = z.dot(z_star);
    if (s > 1e-12) {
      e.tail<3>() = axis / s * std::atan2(s, c);
    } else if (c > 0) {
      e.tail<3>().setZero();
    } else {
      e.tail<3>() = X.linear().col(0) * M_PI;  // opposite: turn about any perpendicular axis
    }
  } else {
    const Eigen::AngleAxisd aa(t.X_base_target.linear() * X.linear().transpose());
    e.tail<3>() = aa.angle() * aa.axis();
  }
  return e;
}

/// Solves for the joints in `joints` (names of actuated joints; the others stay at `q_seed`).
/// `accept` (optional) rejects converged solutions, e.g. ones whose elbow dips into the bin;
/// restarts continue until an accepted solution is found. Returns the best converged and
/// accepted solution, or nullopt.
inline std::optional<IkResult> SolveIk(
    const RobotModel& robot, const IkTarget& target, const std::vector<std::string>& joints,
    const Eigen::VectorXd& q_seed,
    const std::function<bool(const Eigen::VectorXd&)>& accept = nullptr, int restarts = 60,
    uint64_t seed = 7) {
  const std::vector<std::string>& act = robot.actuated_joints();
  std::vector<int> idx;
  for (const std::string& name : joints) {
    idx.push_back(static_cast<int>(std::find(act.begin(), act.end(), name) - act.begin()));
  }
  Eigen::VectorXd lo(idx.size()), hi(idx.size());
  for (size_t k = 0; k < idx.size(); ++k) {
    const Joint* j = robot.FindJoint(act[idx[k]]);
    lo[k] = j->limits.lower;
    hi[k] = j->limits.upper;
  }
  std::mt19937_64 rng(seed);
  for (int attempt = 0; attempt < restarts; ++attempt) {
    Eigen::VectorXd q = q_seed;
    if (attempt > 0) {
      for (size_t k = 0; k < idx.size(); ++k) {
        q[idx[k]] = std::uniform_real_distribution<double>(lo[k], hi[k])(rng);
      }
    }
    for (int it = 0; it < 300; ++it) {
      const Eigen::Isometry3d X = *robot.ForwardKinematics(q, target.frame);
      const Eigen::Matrix<double, 6, 1> e = IkError(X, target);
      if (e.head<3>().norm() < 1e-5 && e.tail<3>().norm() < 1e-4) break;
      Eigen::MatrixXd J(6, idx.size());
      for (size_t k = 0; k < idx.size(); ++k) {
        Eigen::VectorXd qd = q;
        qd[idx[k]] += 1e-6;
        const Eigen::Isometry3d Xd = *robot.ForwardKinematics(qd, target.frame);
        J.col(static_cast<int>(k)) = (e - IkError(Xd, target)) / 1e-6;
      }
      const double lambda = 1e-3 + 0.1 * e.norm();
      const Eigen::MatrixXd JJt =
          J * J.transpose() + lambda * lambda * Eigen::MatrixXd::Identity(6, 6);
      Eigen::VectorXd dq = J.transpose() * JJt.ldlt().solve(e);
      const double step = dq.cwiseAbs().maxCoeff();
      if (step > 0.3) dq *= 0.3 / step;
      for (size_t k = 0; k < idx.size(); ++k) {
        q[idx[k]] = std::clamp(q[idx[k]] + dq[static_cast<int>(k)], lo[k], hi[k]);
      }
    }
    const Eigen::Matrix<double, 6, 1> e =
        IkError(*robot.ForwardKinematics(q, target.frame), target);
    IkResult r{q, e.head<3>().norm(), e.tail<3>().norm()};
    if (r.position_error < 1e-4 && r.angle_error < 1e-3 && (!accept || accept(q))) return r;
  }
  return std::nullopt;
}

}  // namespace cell::model::testing
