#pragma once
// Kinematic and inertial model of a robot, read from a URDF (urdfdom) plus a companion limits
// file (YAML: acceleration and jerk limits, planning groups, named poses). The same files are
// loaded by the simulator, motion planning, grasp reachability and calibration.
//
// Frames: every pose is relative to the robot's root link ("base_link" for the humanoid), i.e.
// X_base_link. Joint positions are in radians (revolute) or metres (prismatic).
// Thread safety: immutable after loading; safe to share by const reference.

#include <map>
#include <optional>
#include <string>
#include <vector>

#include "Eigen/Core"
#include "Eigen/Geometry"
#include "absl/status/statusor.h"
#include "services/common/model/shapes.h"

namespace cell::model {

enum class JointType { kFixed, kRevolute, kContinuous, kPrismatic };

struct JointLimits {
  double lower = 0.0;         ///< rad or m
  double upper = 0.0;         ///< rad or m
  double velocity = 0.0;      ///< rad/s or m/s
  double effort = 0.0;        ///< N·m or N
  double acceleration = 0.0;  ///< rad/s² or m/s² (limits file)
  double jerk = 0.0;          ///< rad/s³ or m/s³ (limits file)
};

struct Joint {
  std::string name;
  JointType type = JointType::kFixed;
  std::string parent_link;
  std::string child_link;
  Eigen::Isometry3d X_parent_joint = Eigen::Isometry3d::Identity();  ///< joint frame at q = 0
  Eigen::Vector3d axis = Eigen::Vector3d::UnitZ();                   ///< in the joint frame
  JointLimits limits;
  double damping = 0.0;   ///< viscous, N·m·s/rad (URDF <dynamics>)
  double friction = 0.0;  ///< Coulomb, N·m (URDF <dynamics>)
  /// Reflected rotor inertia of the drive, kg·m² (kg for prismatic joints), from the limits file.
  double armature = 0.0;
  std::optional<std::string> mimic;  ///< joint this one mimics (multiplier 1, offset 0)
};

struct Link {
  std::string name;
  double mass = 0.0;                                      ///< kg
  Eigen::Vector3d p_link_com = Eigen::Vector3d::Zero();   ///< centre of mass in the link
  Eigen::Matrix3d inertia_com = Eigen::Matrix3d::Zero();  ///< about the COM, link axes
  std::vector<PlacedShape> collision;                     ///< X_link_shape
  std::vector<PlacedShape> visual;
  Material material;
};

class RobotModel {
 public:
  /// Parses `urdf_path`; `limits_path` ("" for none) adds acceleration/jerk limits, groups and
  /// named poses. `package://` mesh paths resolve relative to the URDF's folder.
  /// INVALID_ARGUMENT naming the file and element for anything malformed (missing limits on an
  /// actuated joint, unknown joint in the limits file, non-positive limits). NOT_FOUND when a
  /// file, or a collision mesh the URDF names, does not exist (visual meshes are not checked).
  /// Mimic joints must have multiplier 1 and offset 0. Continuous joints get lower = -inf,
  /// upper = +inf.
  static absl::StatusOr<RobotModel> Load(const std::string& urdf_path,
                                         const std::string& limits_path);

  const std::string& name() const { return name_; }
  const std::string& root_link() const { return root_link_; }
  const std::vector<Link>& links() const { return links_; }
  /// In tree order (a joint's parent link appears before its child link).
  const std::vector<Joint>& joints() const { return joints_; }
  const Link* FindLink(const std::string& name) const;
  const Joint* FindJoint(const std::string& name) const;

  /// Actuated (non-fixed, non-mimic) joints, in tree order. This is the order of `q` below.
  const std::vector<std::string>& actuated_joints() const { return actuated_; }
  /// Named groups from the limits file, e.g. "arm" (waist + 7 arm joints), "gripper".
  const std::map<std::string, std::vector<std::string>>& groups() const { return groups_; }
  /// Named configurations of the actuated joints ("home", "safe", "bin_view"...).
  const std::map<std::string, Eigen::VectorXd>& named_poses() const { return named_poses_; }

  /// Pose of every link in the root frame for actuated positions `q` (size = actuated joints;
  /// mimic joints follow their master). Precondition: q.size() == actuated_joints().size().
  std::map<std::string, Eigen::Isometry3d> LinkPoses(const Eigen::VectorXd& q) const;
  /// X_base_link of one link (or of any frame a fixed joint attaches, e.g. "tcp").
  /// NOT_FOUND for an unknown link.
  absl::StatusOr<Eigen::Isometry3d> ForwardKinematics(const Eigen::VectorXd& q,
                                                      const std::string& link) const;

 private:
  std::string name_;
  std::string root_link_;
  std::vector<Link> links_;
  std::vector<Joint> joints_;
  std::vector<std::string> actuated_;
  std::map<std::string, std::vector<std::string>> groups_;
  std::map<std::string, Eigen::VectorXd> named_poses_;
  std::vector<int> q_index_;       // per joint: index into q (the master's for a mimic), -1 fixed
  std::vector<int> parent_joint_;  // per link: index of the joint whose child it is, -1 root
};

}  // namespace cell::model
