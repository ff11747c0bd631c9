#pragma once
// Kinematic tree of a robot for the planner's hot loops: forward kinematics of every link,
// geometric Jacobians, joint limits and planning groups, built once from a model::RobotModel.
//
// Why our own tree instead of KDL (style.md §16): the planner evaluates FK of all links millions
// of times per request (collision checks of every sampled state). KDL has no mimic joints
// (kdl_parser drops them), its chain solvers give one chain's tip rather than every link of the
// tree in one pass, and its frames are not Eigen types (a conversion per link per call). Here the
// per-joint fixed transforms are precomputed, joints whose axis is a coordinate axis rotate two
// columns instead of multiplying a rotation matrix, and nothing is allocated once the output
// vector has the right size (~170-190 ns for all 13-17 links of the Panda / humanoid).
// RobotModel::LinkPoses (map-based) is the reference the tests compare against.
//
// Conventions (all motion modules): `q` is an Eigen::VectorXd over RobotModel::actuated_joints(),
// in that order (radians for revolute/continuous joints, metres for prismatic ones); mimic joints
// (multiplier 1, offset 0) follow their master's entry. Link poses X_base_link are in the robot's
// root frame ("base"), indexed like RobotModel::links(). A planning group is a std::vector<int>
// of q indices.
//
// Thread safety: immutable after setup. AddGroups is the only mutator; call it before the object
// is shared. Every const method is safe to call concurrently (no internal scratch state).

#include <map>
#include <string>
#include <vector>

#include "Eigen/Core"
#include "Eigen/Geometry"
#include "absl/status/statusor.h"
#include "services/common/model/robot_model.h"

namespace cell::motion {

class Kinematics {
 public:
  /// Builds the tree. The robot is kept by reference and must outlive this object.
  /// INVALID_ARGUMENT if a group of the limits file names a joint that is not actuated (the model
  /// loader already rejects that, so this only guards hand-made models).
  static absl::StatusOr<Kinematics> Create(const model::RobotModel& robot);

  const model::RobotModel& robot() const { return *robot_; }
  /// Number of actuated joints, the size of q.
  int num_positions() const { return static_cast<int>(lower_.size()); }
  int num_links() const { return static_cast<int>(link_parent_joint_.size()); }
  /// Index of `link` in robot().links(), -1 if unknown.
  int LinkIndex(const std::string& link) const;
  /// Index of actuated joint `joint` in q, -1 if unknown (or fixed, or a mimic joint).
  int PositionIndex(const std::string& joint) const;
  /// Name of the actuated joint at q index i. Precondition: 0 <= i < num_positions().
  const std::string& JointName(int i) const;

  /// Pose of every link in the root frame. Resizes *X to num_links() when needed; allocation
  /// free when it already has that size. Precondition: q.size() == num_positions().
  void LinkPoses(const Eigen::VectorXd& q, std::vector<Eigen::Isometry3d>* X) const;
  /// X_base_link of one link, composing only the joints on its path from the root.
  /// Preconditions: q.size() == num_positions(), 0 <= link < num_links().
  Eigen::Isometry3d LinkPose(const Eigen::VectorXd& q, int link) const;

  /// 6 x joints.size() geometric Jacobian of the origin of `link` in the root frame: rows 0-2
  /// linear velocity (m/s per unit joint rate), rows 3-5 angular velocity (rad/s), so that
  /// [v; w] = J * qdot(joints). A joint not on the link's path gives a zero column; a joint that
  /// mimic joints follow sums their contributions. Preconditions as LinkPose, joints in range.
  Eigen::MatrixXd Jacobian(const Eigen::VectorXd& q, int link,
                           const std::vector<int>& joints) const;
  /// Same, written into *J (resized to 6 x joints.size()); *X_base_link gets the link's pose
  /// when not null. Allocation free when *J already has that shape.
  void Jacobian(const Eigen::VectorXd& q, int link, const std::vector<int>& joints,
                Eigen::MatrixXd* J, Eigen::Isometry3d* X_base_link = nullptr) const;

  /// Per q index, from the URDF (position, velocity) and the limits file (acceleration, jerk;
  /// 0 when the robot has no limits file). Continuous joints have lower = -inf, upper = +inf.
  const Eigen::VectorXd& lower() const { return lower_; }
  const Eigen::VectorXd& upper() const { return upper_; }
  const Eigen::VectorXd& velocity() const { return velocity_; }
  const Eigen::VectorXd& acceleration() const { return acceleration_; }
  const Eigen::VectorXd& jerk() const { return jerk_; }
  /// True when every entry of q lies within [lower - tolerance, upper + tolerance].
  bool WithinLimits(const Eigen::VectorXd& q, double tolerance = 0.0) const;

  /// q indices of a group, in q order. Groups come from the limits file and AddGroups.
  /// NOT_FOUND naming the group and the known ones.
  absl::StatusOr<std::vector<int>> Group(const std::string& name) const;
  /// Names of all groups, sorted.
  std::vector<std::string> GroupNames() const;
  /// Tip link of a group if known (an SRDF chain's tip_link), else "".
  std::string GroupTip(const std::string& name) const;
  /// Adds (or replaces) groups given by actuated joint names, e.g. Srdf::groups, and their tips
  /// (Srdf::group_tips). Setup only, not thread-safe. Precondition (CELL_DEMAND): every name is
  /// an actuated joint and every tip a link; LoadSrdf guarantees both.
  void AddGroups(const std::map<std::string, std::vector<std::string>>& by_joint_names,
                 const std::map<std::string, std::string>& tips = {});

 private:
  // How a joint moves its child: kRotX..kRotZ rotate about a coordinate axis of the joint frame
  // (the sign of the axis folded into `sign`), kRotGeneral about an arbitrary unit axis.
  enum class Motion { kFixed, kRotX, kRotY, kRotZ, kRotGeneral, kPrismatic };
  struct JointData {
    Motion motion = Motion::kFixed;
    int parent_link = -1;
    int child_link = -1;
    int q = -1;                      // q index (the master's for a mimic joint), -1 for fixed
    bool identity_rotation = false;  // R_parent_joint == I
    double sign = 1.0;
    Eigen::Matrix3d R_parent_joint = Eigen::Matrix3d::Identity();
    Eigen::Vector3d p_parent_joint = Eigen::Vector3d::Zero();
    Eigen::Vector3d axis = Eigen::Vector3d::UnitZ();  // joint frame, unit
  };

  Kinematics() = default;
  // X_child = X_parent * X_parent_joint * motion(q_j), written into *X_child (which may be
  // &X_parent: every read happens before the first write).
  void Compose(const JointData& j, const Eigen::Isometry3d& X_parent, double qj,
               Eigen::Isometry3d* X_child) const;

  const model::RobotModel* robot_ = nullptr;
  std::vector<JointData> joints_;            // tree order (parents before children)
  std::vector<int> link_parent_joint_;       // per link: index into joints_, -1 for the root
  std::vector<std::vector<int>> link_path_;  // per link: joints_ indices root -> link
  int root_link_ = 0;
  Eigen::VectorXd lower_, upper_, velocity_, acceleration_, jerk_;
  std::map<std::string, int> link_index_;
  std::map<std::string, int> position_index_;
  std::map<std::string, std::vector<int>> groups_;
  std::map<std::string, std::string> group_tips_;
};

}  // namespace cell::motion
