#include "services/motion/core/robot_collision_model.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <numeric>

#include "absl/status/status.h"
#include "absl/strings/str_cat.h"
#include "services/common/core/status_macros.h"

namespace cell::motion {
namespace {

int Find(std::vector<int>& parent, int i) {
  while (parent[i] != i) i = parent[i] = parent[parent[i]];
  return i;
}

}  // namespace

absl::StatusOr<RobotCollisionModel> RobotCollisionModel::Create(
    const model::RobotModel& robot,
    const std::vector<std::pair<std::string, std::string>>& disabled_pairs,
    const Options& options) {
  RobotCollisionModel m;
  m.robot_ = &robot;
  const int n = static_cast<int>(robot.links().size());
  std::map<std::string, int> index;
  for (int i = 0; i < n; ++i) index[robot.links()[i].name] = i;
  for (size_t k = 0; k < disabled_pairs.size(); ++k) {
    const auto& [a, b] = disabled_pairs[k];
    for (const std::string* name : {&a, &b}) {
      if (!index.contains(*name)) {
        return absl::InvalidArgumentError(absl::StrCat("disabled collision pair ", k, " ('", a,
                                                       "', '", b, "'): unknown link '", *name,
                                                       "' of robot '", robot.name(), "'"));
      }
    }
  }
  for (int i = 0; i < n; ++i) {
    const model::Link& link = robot.links()[i];
    CELL_ASSIGN_OR_RETURN(
        internal::BodyGeometry body,
        internal::MakeBodyGeometry(link.collision, options.cover,
                                   absl::StrCat("link '", link.name, "' collision")));
    m.links_.push_back(std::move(body));
  }

  // Adjacency: rigid groups through fixed joints; groups joined by a moving joint.
  std::vector<int> group(n);
  std::iota(group.begin(), group.end(), 0);
  std::vector<std::pair<int, int>> moving;  // (parent link, child link) of moving joints
  for (const model::Joint& j : robot.joints()) {
    const int p = index.at(j.parent_link), c = index.at(j.child_link);
    if (j.type == model::JointType::kFixed) {
      group[Find(group, c)] = Find(group, p);
    } else {
      moving.emplace_back(p, c);
    }
  }
  m.disabled_.assign(n * n, 0);
  auto disable = [&](int a, int b) { m.disabled_[a * n + b] = m.disabled_[b * n + a] = 1; };
  for (int a = 0; a < n; ++a) {
    for (int b = 0; b < n; ++b) {
      if (a == b || Find(group, a) == Find(group, b)) disable(a, b);
    }
  }
  for (const auto& [p, c] : moving) {
    const int gp = Find(group, p), gc = Find(group, c);
    for (int a = 0; a < n; ++a) {
      for (int b = 0; b < n; ++b) {
        if (Find(group, a) == gp && Find(group, b) == gc) disable(a, b);
      }
    }
  }
  for (const auto& [a, b] : disabled_pairs) disable(index.at(a), index.at(b));
  for (int a = 0; a < n; ++a) {
    for (int b = a + 1; b < n; ++b) {
      if (!m.links_[a].empty() && !m.links_[b].empty() && !m.IsDisabled(a, b)) {
        m.self_pairs_.emplace_back(a, b);
      }
    }
  }

  // Chain lengths from each joint's origin (= its child link's frame) to every link below it.
  const std::vector<model::Joint>& joints = robot.joints();
  m.chain_.assign(joints.size(), std::vector<double>(n, -1.0));
  for (size_t j = 0; j < joints.size(); ++j) {
    m.chain_[j][index.at(joints[j].child_link)] = 0.0;
    for (size_t k = j + 1; k < joints.size(); ++k) {
      const double up = m.chain_[j][index.at(joints[k].parent_link)];
      if (up < 0) continue;
      double step = joints[k].X_parent_joint.translation().norm();
      if (joints[k].type == model::JointType::kPrismatic) {
        step += std::max(std::abs(joints[k].limits.lower), std::abs(joints[k].limits.upper));
      }
      m.chain_[j][index.at(joints[k].child_link)] = up + step;
    }
  }
  const std::vector<std::string>& actuated = robot.actuated_joints();
  m.terms_.resize(actuated.size());
  for (size_t a = 0; a < actuated.size(); ++a) {
    for (size_t j = 0; j < joints.size(); ++j) {
      const model::Joint& joint = joints[j];
      if (joint.type == model::JointType::kFixed) continue;
      const std::string& master = joint.mimic ? *joint.mimic : joint.name;
      if (master != actuated[a]) continue;
      m.terms_[a].push_back({static_cast<int>(j), joint.type == model::JointType::kPrismatic});
    }
  }
  m.lever_ = m.LeverArms(std::vector<double>(n, 0.0));
  return m;
}

int RobotCollisionModel::LinkIndex(const std::string& name) const {
  const std::vector<model::Link>& links = robot_->links();
  for (size_t i = 0; i < links.size(); ++i) {
    if (links[i].name == name) return static_cast<int>(i);
  }
  return -1;
}

std::vector<std::pair<std::string, std::string>> RobotCollisionModel::CollidingPairs(
    const std::vector<Eigen::Isometry3d>& X) const {
  CELL_DEMAND(static_cast<int>(X.size()) == num_links());
  std::vector<std::pair<std::string, std::string>> out;
  for (const auto& [a, b] : self_pairs_) {
    bool touching = false;
    for (const internal::ShapeGeometry& sa : links_[a].shapes) {
      for (const internal::ShapeGeometry& sb : links_[b].shapes) {
        touching = touching || internal::Collide(sa.fcl.get(), X[a] * sa.X_body_shape, sb.fcl.get(),
                                                 X[b] * sb.X_body_shape);
      }
    }
    if (touching) out.emplace_back(robot_->links()[a].name, robot_->links()[b].name);
  }
  return out;
}

int RobotCollisionModel::num_spheres() const {
  int count = 0;
  for (const internal::BodyGeometry& b : links_) count += static_cast<int>(b.cover.spheres.size());
  return count;
}

Eigen::VectorXd RobotCollisionModel::LeverArms(const std::vector<double>& reach) const {
  Eigen::VectorXd R = Eigen::VectorXd::Zero(static_cast<int>(terms_.size()));
  for (size_t a = 0; a < terms_.size(); ++a) {
    for (const Term& t : terms_[a]) {
      if (t.prismatic) {
        R[a] += 1.0;
        continue;
      }
      double arm = 0.0;
      for (int l = 0; l < num_links(); ++l) {
        const double c = chain_[t.joint][l];
        const double extent = std::max(links_[l].reach, reach[l]);
        if (c >= 0 && extent > 0) arm = std::max(arm, c + extent);
      }
      R[a] += arm;
    }
  }
  return R;
}

double RobotCollisionModel::DisplacementBound(const Eigen::VectorXd& dq,
                                              double attached_extent) const {
  CELL_DEMAND(dq.size() == lever_.size());
  if (attached_extent <= 0) return dq.cwiseAbs().dot(lever_);
  return dq.cwiseAbs().dot(LeverArms(std::vector<double>(num_links(), attached_extent)));
}

}  // namespace cell::motion
