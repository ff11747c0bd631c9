#include "services/motion/core/kinematics.h"

#include <algorithm>
#include <cmath>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_join.h"
#include "services/common/core/status_macros.h"

namespace cell::motion {
namespace {

// Rotates the columns a, b of M by angle (c, s): M * R where R rotates about the third axis.
inline void RotateColumns(Eigen::Matrix3d* M, int a, int b, double c, double s) {
  const Eigen::Vector3d ca = M->col(a), cb = M->col(b);
  M->col(a) = c * ca + s * cb;
  M->col(b) = c * cb - s * ca;
}

}  // namespace

absl::StatusOr<Kinematics> Kinematics::Create(const model::RobotModel& robot) {
  Kinematics k;
  k.robot_ = &robot;
  const std::vector<model::Link>& links = robot.links();
  const std::vector<model::Joint>& joints = robot.joints();
  const std::vector<std::string>& actuated = robot.actuated_joints();
  for (size_t i = 0; i < links.size(); ++i) k.link_index_[links[i].name] = static_cast<int>(i);
  for (size_t i = 0; i < actuated.size(); ++i) k.position_index_[actuated[i]] = static_cast<int>(i);
  auto root = k.link_index_.find(robot.root_link());
  if (root == k.link_index_.end()) {
    return absl::InvalidArgumentError(
        absl::StrCat("robot '", robot.name(), "': root link '", robot.root_link(), "' unknown"));
  }
  k.root_link_ = root->second;

  const int n = static_cast<int>(actuated.size());
  k.lower_.resize(n);
  k.upper_.resize(n);
  k.velocity_.resize(n);
  k.acceleration_.resize(n);
  k.jerk_.resize(n);
  k.link_parent_joint_.assign(links.size(), -1);
  for (const model::Joint& j : joints) {
    JointData d;
    auto parent = k.link_index_.find(j.parent_link);
    auto child = k.link_index_.find(j.child_link);
    if (parent == k.link_index_.end() || child == k.link_index_.end()) {
      return absl::InvalidArgumentError(absl::StrCat("joint '", j.name, "': link '", j.parent_link,
                                                     "' or '", j.child_link, "' unknown"));
    }
    d.parent_link = parent->second;
    d.child_link = child->second;
    if (k.link_parent_joint_[d.parent_link] < 0 && d.parent_link != k.root_link_) {
      return absl::InvalidArgumentError(
          absl::StrCat("joint '", j.name, "': parent link '", j.parent_link,
                       "' appears before the joint that attaches it (joints not in tree order)"));
    }
    d.R_parent_joint = j.X_parent_joint.linear();
    d.p_parent_joint = j.X_parent_joint.translation();
    d.identity_rotation = d.R_parent_joint.isIdentity(1e-15);
    d.axis = j.axis.normalized();
    if (j.type != model::JointType::kFixed) {
      const std::string& source = j.mimic ? *j.mimic : j.name;
      auto q = k.position_index_.find(source);
      if (q == k.position_index_.end()) {
        return absl::InvalidArgumentError(
            absl::StrCat("joint '", j.name, "': '", source, "' is not an actuated joint"));
      }
      d.q = q->second;
      if (j.type == model::JointType::kPrismatic) {
        d.motion = Motion::kPrismatic;
      } else {
        d.motion = Motion::kRotGeneral;
        for (int a = 0; a < 3; ++a) {
          if (std::abs(std::abs(d.axis[a]) - 1.0) < 1e-12) {
            d.motion = a == 0 ? Motion::kRotX : (a == 1 ? Motion::kRotY : Motion::kRotZ);
            d.sign = d.axis[a] > 0 ? 1.0 : -1.0;
          }
        }
      }
      if (!j.mimic) {
        k.lower_[d.q] = j.limits.lower;
        k.upper_[d.q] = j.limits.upper;
        k.velocity_[d.q] = j.limits.velocity;
        k.acceleration_[d.q] = j.limits.acceleration;
        k.jerk_[d.q] = j.limits.jerk;
      }
    }
    k.link_parent_joint_[d.child_link] = static_cast<int>(k.joints_.size());
    k.joints_.push_back(d);
  }
  k.link_path_.resize(links.size());
  for (size_t l = 0; l < links.size(); ++l) {
    std::vector<int>& path = k.link_path_[l];
    for (int ji = k.link_parent_joint_[l]; ji >= 0;
         ji = k.link_parent_joint_[k.joints_[ji].parent_link]) {
      path.push_back(ji);
    }
    std::reverse(path.begin(), path.end());
  }
  for (const auto& [name, members] : robot.groups()) {
    std::vector<int> idx;
    for (const std::string& joint : members) {
      const int i = k.PositionIndex(joint);
      if (i < 0) {
        return absl::InvalidArgumentError(
            absl::StrCat("group '", name, "': joint '", joint, "' is not an actuated joint"));
      }
      idx.push_back(i);
    }
    std::sort(idx.begin(), idx.end());
    idx.erase(std::unique(idx.begin(), idx.end()), idx.end());
    k.groups_[name] = std::move(idx);
  }
  return k;
}

int Kinematics::LinkIndex(const std::string& link) const {
  auto it = link_index_.find(link);
  return it == link_index_.end() ? -1 : it->second;
}

int Kinematics::PositionIndex(const std::string& joint) const {
  auto it = position_index_.find(joint);
  return it == position_index_.end() ? -1 : it->second;
}

const std::string& Kinematics::JointName(int i) const {
  CELL_DEMAND(i >= 0 && i < num_positions());
  return robot_->actuated_joints()[i];
}

void Kinematics::Compose(const JointData& j, const Eigen::Isometry3d& X_parent, double qj,
                         Eigen::Isometry3d* X_child) const {
  const auto R_parent = X_parent.linear();
  Eigen::Matrix3d M;
  if (j.identity_rotation) {
    M = R_parent;
  } else {
    M.noalias() = R_parent * j.R_parent_joint;
  }
  Eigen::Vector3d p = X_parent.translation();
  p.noalias() += R_parent * j.p_parent_joint;
  double s = 0.0, c = 1.0;
  if (j.motion == Motion::kRotX || j.motion == Motion::kRotY || j.motion == Motion::kRotZ) {
    ::sincos(j.sign * qj, &s, &c);  // glibc: one call for both
  }
  switch (j.motion) {
    case Motion::kFixed:
      break;
    case Motion::kRotX:
      RotateColumns(&M, 1, 2, c, s);
      break;
    case Motion::kRotY:
      RotateColumns(&M, 2, 0, c, s);
      break;
    case Motion::kRotZ:
      RotateColumns(&M, 0, 1, c, s);
      break;
    case Motion::kRotGeneral:
      M = M * Eigen::AngleAxisd(qj, j.axis).toRotationMatrix();
      break;
    case Motion::kPrismatic:
      p += qj * (M * j.axis);
      break;
  }
  X_child->linear() = M;
  X_child->translation() = p;
  X_child->makeAffine();
}

void Kinematics::LinkPoses(const Eigen::VectorXd& q, std::vector<Eigen::Isometry3d>* X) const {
  CELL_DEMAND(q.size() == num_positions());
  if (static_cast<int>(X->size()) != num_links()) X->resize(num_links());
  std::vector<Eigen::Isometry3d>& poses = *X;
  poses[root_link_].setIdentity();
  for (const JointData& j : joints_) {
    Compose(j, poses[j.parent_link], j.q >= 0 ? q[j.q] : 0.0, &poses[j.child_link]);
  }
}

Eigen::Isometry3d Kinematics::LinkPose(const Eigen::VectorXd& q, int link) const {
  CELL_DEMAND(q.size() == num_positions());
  CELL_DEMAND(link >= 0 && link < num_links());
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  for (int ji : link_path_[link]) {
    const JointData& j = joints_[ji];
    Compose(j, X, j.q >= 0 ? q[j.q] : 0.0, &X);
  }
  return X;
}

Eigen::MatrixXd Kinematics::Jacobian(const Eigen::VectorXd& q, int link,
                                     const std::vector<int>& joints) const {
  Eigen::MatrixXd J;
  Jacobian(q, link, joints, &J);
  return J;
}

void Kinematics::Jacobian(const Eigen::VectorXd& q, int link, const std::vector<int>& joints,
                          Eigen::MatrixXd* J, Eigen::Isometry3d* X_base_link) const {
  CELL_DEMAND(q.size() == num_positions());
  CELL_DEMAND(link >= 0 && link < num_links());
  const int cols = static_cast<int>(joints.size());
  J->resize(6, cols);
  J->setZero();
  // Column of a revolute joint: [z x (p_link - p_joint); z]. The link's position is known only
  // at the end of the walk, so the walk stores [-z x p_joint; z] (prismatic: [axis; 0]) and
  // adds z x p_link afterwards; both are linear in z, so mimic contributions simply add up.
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  for (int ji : link_path_[link]) {
    const JointData& j = joints_[ji];
    Compose(j, X, j.q >= 0 ? q[j.q] : 0.0, &X);
    if (j.q < 0) continue;
    const Eigen::Vector3d a_W = X.linear() * j.axis;
    for (int c = 0; c < cols; ++c) {
      if (joints[c] != j.q) continue;
      if (j.motion == Motion::kPrismatic) {
        J->col(c).head<3>() += a_W;
      } else {
        J->col(c).head<3>() -= a_W.cross(X.translation());
        J->col(c).tail<3>() += a_W;
      }
    }
  }
  const Eigen::Vector3d p_link = X.translation();
  for (int c = 0; c < cols; ++c) {
    const Eigen::Vector3d w = J->col(c).tail<3>();
    J->col(c).head<3>() += w.cross(p_link);
  }
  if (X_base_link != nullptr) *X_base_link = X;
}

bool Kinematics::WithinLimits(const Eigen::VectorXd& q, double tolerance) const {
  CELL_DEMAND(q.size() == num_positions());
  for (int i = 0; i < num_positions(); ++i) {
    if (!(q[i] >= lower_[i] - tolerance && q[i] <= upper_[i] + tolerance)) return false;
  }
  return true;
}

absl::StatusOr<std::vector<int>> Kinematics::Group(const std::string& name) const {
  auto it = groups_.find(name);
  if (it == groups_.end()) {
    return absl::NotFoundError(absl::StrCat("robot '", robot_->name(), "' has no group '", name,
                                            "' (groups: ", absl::StrJoin(GroupNames(), ", "), ")"));
  }
  return it->second;
}

std::vector<std::string> Kinematics::GroupNames() const {
  std::vector<std::string> names;
  for (const auto& [name, members] : groups_) names.push_back(name);
  return names;
}

std::string Kinematics::GroupTip(const std::string& name) const {
  auto it = group_tips_.find(name);
  return it == group_tips_.end() ? std::string() : it->second;
}

void Kinematics::AddGroups(const std::map<std::string, std::vector<std::string>>& by_joint_names,
                           const std::map<std::string, std::string>& tips) {
  for (const auto& [name, members] : by_joint_names) {
    std::vector<int> idx;
    for (const std::string& joint : members) {
      const int i = PositionIndex(joint);
      CELL_DEMAND(i >= 0);
      idx.push_back(i);
    }
    std::sort(idx.begin(), idx.end());
    idx.erase(std::unique(idx.begin(), idx.end()), idx.end());
    groups_[name] = std::move(idx);
  }
  for (const auto& [name, tip] : tips) {
    CELL_DEMAND(LinkIndex(tip) >= 0);
    group_tips_[name] = tip;
  }
}

}  // namespace cell::motion
