#pragma once
// Helpers shared by the physics tests: the repo's models, gravity torques computed from the
// robot model (independently of Bullet), and the lowest / highest point of placed primitives.

#include <cstdlib>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "Eigen/Core"
#include "Eigen/Geometry"
#include "absl/status/statusor.h"
#include "services/common/model/cell_description.h"
#include "services/common/model/part_library.h"
#include "services/common/model/robot_model.h"
#include "sim/core/physics/world.h"

namespace cell::sim::testing {

inline std::string SourceDir() {
  const char* dir = std::getenv("CELL_SOURCE_DIR");
  return dir != nullptr ? dir : ".";
}

struct Models {
  model::RobotModel robot;
  model::CellDescription cell;
  model::PartLibrary parts;
};

/// The humanoid from sim/assets (loaded once).
inline absl::StatusOr<const model::RobotModel*> LoadRobot() {
  static absl::StatusOr<model::RobotModel> robot =
      model::RobotModel::Load(SourceDir() + "/sim/assets/robot/humanoid.urdf",
                              SourceDir() + "/sim/assets/robot/limits.yaml");
  if (!robot.ok()) return robot.status();
  return &*robot;
}

/// The humanoid, the cell and the part library from sim/assets (loaded once).
inline absl::StatusOr<const Models*> LoadModels() {
  static absl::StatusOr<std::unique_ptr<Models>> models =
      []() -> absl::StatusOr<std::unique_ptr<Models>> {
    const std::string assets = SourceDir() + "/sim/assets";
    auto robot = LoadRobot();
    if (!robot.ok()) return robot.status();
    auto cell = model::LoadCellDescription(assets + "/cell/cell.yaml");
    if (!cell.ok()) return cell.status();
    auto parts = model::PartLibrary::Load(assets + "/parts");
    if (!parts.ok()) return parts.status();
    return std::make_unique<Models>(Models{**robot, std::move(*cell), std::move(*parts)});
  }();
  if (!models.ok()) return models.status();
  return models->get();
}

/// Joint torques that hold the robot still against gravity at `q` (base at X_W_base), from
/// the model's link masses: tau_i = -sum over links j below joint i of m_j g · dp_j/dq_i.
inline Eigen::VectorXd GravityTorques(const model::RobotModel& robot,
                                      const Eigen::Isometry3d& X_W_base, const Eigen::VectorXd& q,
                                      const Eigen::Vector3d& g_W) {
  const std::map<std::string, Eigen::Isometry3d> X_base = robot.LinkPoses(q);
  std::map<std::string, const model::Joint*> joint_into;
  for (const model::Joint& j : robot.joints()) joint_into[j.child_link] = &j;
  const std::vector<std::string>& actuated = robot.actuated_joints();
  Eigen::VectorXd tau = Eigen::VectorXd::Zero(static_cast<int>(actuated.size()));
  for (int i = 0; i < tau.size(); ++i) {
    const model::Joint* joint = robot.FindJoint(actuated[i]);
    const Eigen::Isometry3d X_W_child = X_W_base * X_base.at(joint->child_link);
    const Eigen::Vector3d a_W = X_W_child.linear() * joint->axis.normalized();
    const Eigen::Vector3d o_W = X_W_child.translation();
    for (const model::Link& link : robot.links()) {
      // Is `link` below joint i?
      bool below = false;
      for (std::string l = link.name; joint_into.count(l) != 0; l = joint_into[l]->parent_link) {
        if (joint_into[l] == joint) {
          below = true;
          break;
        }
      }
      if (!below || link.mass <= 0.0) continue;
      const Eigen::Vector3d p_W = X_W_base * X_base.at(link.name) * link.p_link_com;
      const Eigen::Vector3d dp =
          joint->type == model::JointType::kPrismatic ? a_W : Eigen::Vector3d(a_W.cross(p_W - o_W));
      tau[i] -= link.mass * g_W.dot(dp);
    }
  }
  return tau;
}

/// Diagonal of the joint-space mass matrix at `q`: the inertia of everything below joint i
/// about (or along) its axis. Used to scale PD gains per joint.
inline Eigen::VectorXd MassMatrixDiagonal(const model::RobotModel& robot,
                                          const Eigen::VectorXd& q) {
  const std::map<std::string, Eigen::Isometry3d> X_base = robot.LinkPoses(q);
  std::map<std::string, const model::Joint*> joint_into;
  for (const model::Joint& j : robot.joints()) joint_into[j.child_link] = &j;
  const std::vector<std::string>& actuated = robot.actuated_joints();
  Eigen::VectorXd m = Eigen::VectorXd::Zero(static_cast<int>(actuated.size()));
  for (int i = 0; i < m.size(); ++i) {
    const model::Joint* joint = robot.FindJoint(actuated[i]);
    if (joint->type != model::JointType::kPrismatic) m[i] += joint->armature;  // drive's rotor
    const Eigen::Isometry3d& X_child = X_base.at(joint->child_link);
    const Eigen::Vector3d a = X_child.linear() * joint->axis.normalized();
    for (const model::Link& link : robot.links()) {
      bool below = false;
      for (std::string l = link.name; joint_into.count(l) != 0; l = joint_into[l]->parent_link) {
        if (joint_into[l] == joint) {
          below = true;
          break;
        }
      }
      if (!below || link.mass <= 0.0) continue;
      if (joint->type == model::JointType::kPrismatic) {
        m[i] += link.mass;
        continue;
      }
      const Eigen::Isometry3d& X_link = X_base.at(link.name);
      const Eigen::Vector3d r = X_link * link.p_link_com - X_child.translation();
      const Eigen::Matrix3d I = X_link.linear() * link.inertia_com * X_link.linear().transpose();
      m[i] += link.mass * a.cross(r).squaredNorm() + a.dot(I * a);
    }
  }
  return m;
}

/// Index of an actuated joint in q, -1 if it is not actuated.
inline int IndexOf(const model::RobotModel& robot, const std::string& joint) {
  const auto& names = robot.actuated_joints();
  for (size_t i = 0; i < names.size(); ++i) {
    if (names[i] == joint) return static_cast<int>(i);
  }
  return -1;
}

/// The arm reaching forward with the gripper pointing straight down (j1 + j4 + j6 = 0 keeps
/// the hand vertical), jaws 20 mm open.
inline Eigen::VectorXd ArmForward(const model::RobotModel& robot) {
  Eigen::VectorXd q = Eigen::VectorXd::Zero(static_cast<int>(robot.actuated_joints().size()));
  q[IndexOf(robot, "arm_joint_1")] = 0.3;
  q[IndexOf(robot, "arm_joint_4")] = 0.9;
  q[IndexOf(robot, "arm_joint_6")] = -1.2;
  q[IndexOf(robot, "finger_left")] = 0.02;
  return q;
}

/// A joint PD (gains from the mass matrix diagonal for a `hz` bandwidth, critically damped)
/// toward q_ref, plus the model's gravity torques.
inline Eigen::VectorXd HoldTorques(const model::RobotModel& robot, const PhysicsWorld& world,
                                   const Eigen::VectorXd& q_ref, bool gravity = true,
                                   double hz = 8.0) {
  const Eigen::VectorXd q = world.JointPositions();
  const Eigen::VectorXd v = world.JointVelocities();
  const Eigen::VectorXd m = MassMatrixDiagonal(robot, q);
  const double w = 2 * M_PI * hz;
  Eigen::VectorXd tau = (w * w * m).cwiseProduct(q_ref - q) - (2 * w * m).cwiseProduct(v);
  if (gravity) tau += GravityTorques(robot, world.BasePose(), q, Eigen::Vector3d(0, 0, -9.81));
  return tau;
}

/// Lowest (sign = -1) or highest (sign = +1) z over primitives placed in a frame at X_W_frame.
inline double ExtremeZ(const std::vector<model::PlacedShape>& shapes,
                       const Eigen::Isometry3d& X_W_frame, double sign) {
  double best = -sign * 1e9;
  auto take = [&](double z) { best = sign > 0 ? std::max(best, z) : std::min(best, z); };
  for (const model::PlacedShape& placed : shapes) {
    const Eigen::Isometry3d X = X_W_frame * placed.X_parent_shape;
    const Eigen::Vector3d c = X.translation();
    const model::Shape& s = placed.shape;
    switch (s.type) {
      case model::ShapeType::kBox:
        for (int k = 0; k < 8; ++k) {
          const Eigen::Vector3d corner((k & 1 ? 0.5 : -0.5) * s.size.x(),
                                       (k & 2 ? 0.5 : -0.5) * s.size.y(),
                                       (k & 4 ? 0.5 : -0.5) * s.size.z());
          take((X * corner).z());
        }
        break;
      case model::ShapeType::kCylinder: {
        const double az = X.linear()(2, 2);
        const double reach =
            std::abs(az) * s.length / 2 + s.radius * std::sqrt(std::max(0.0, 1 - az * az));
        take(c.z() + sign * reach);
        break;
      }
      case model::ShapeType::kSphere:
        take(c.z() + sign * s.radius);
        break;
      case model::ShapeType::kMesh:
        break;
    }
  }
  return best;
}

/// A pose of a part with P's axes along W's and its lowest point `gap` above height z at (x, y).
inline Eigen::Isometry3d PoseAbove(const model::PartType& part, double x, double y, double z,
                                   double gap = 0.0) {
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.translation() = Eigen::Vector3d(x, y, 0);
  X.translation().z() = z + gap - ExtremeZ(part.collision, X, -1);
  return X;
}

/// The part with this id (a default PartBody with id -1 if there is none).
inline PartBody FindPart(const PhysicsWorld& world, int id) {
  for (const PartBody& p : world.Parts()) {
    if (p.id == id) return p;
  }
  return PartBody{};
}

/// Steps until every part sleeps or `seconds` pass; returns whether all sleep.
inline bool SettleParts(PhysicsWorld& world, double seconds) {
  const int steps = static_cast<int>(seconds / world.time_step());
  for (int i = 0; i < steps; ++i) {
    world.Step();
    bool all = true;
    for (const PartBody& p : world.Parts()) all = all && p.sleeping;
    if (all) return true;
  }
  return false;
}

}  // namespace cell::sim::testing
