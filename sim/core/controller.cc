#include "sim/core/controller.h"

#include <algorithm>
#include <cmath>

#include "services/common/core/status_macros.h"

namespace cell::sim {
namespace {

// Index of each joint's child link subtree: links moved by joint j.
std::vector<std::vector<std::string>> Subtrees(const model::RobotModel& robot) {
  std::vector<std::vector<std::string>> out;
  for (const std::string& name : robot.actuated_joints()) {
    std::vector<std::string> links = {robot.FindJoint(name)->child_link};
    for (size_t k = 0; k < links.size(); ++k) {
      for (const auto& j : robot.joints()) {
        if (j.parent_link == links[k]) links.push_back(j.child_link);
      }
    }
    out.push_back(links);
  }
  return out;
}

// World-frame axis and origin of joint `name` at link poses `poses` (root frame).
void JointFrame(const model::RobotModel& robot, const std::string& name,
                const std::map<std::string, Eigen::Isometry3d>& poses, Eigen::Vector3d* axis,
                Eigen::Vector3d* origin) {
  const model::Joint* j = robot.FindJoint(name);
  const Eigen::Isometry3d X_root_joint = poses.at(j->parent_link) * j->X_parent_joint;
  *axis = X_root_joint.linear() * j->axis.normalized();
  *origin = X_root_joint.translation();
}

}  // namespace

JointController::JointController(const model::RobotModel& robot, const ControllerGains& gains)
    : robot_(robot), gains_(gains) {
  const int n = static_cast<int>(robot.actuated_joints().size());
  nominal_damping_.resize(n);
  coulomb_.resize(n);
  effort_.resize(n);
  subtrees_ = Subtrees(robot);
  for (int i = 0; i < n; ++i) {
    const model::Joint* j = robot.FindJoint(robot.actuated_joints()[i]);
    nominal_damping_[i] = j->damping;
    coulomb_[i] = j->friction;
    effort_[i] = j->limits.effort;
  }
  for (const model::Link& link : robot.links()) {
    if (link.name == "tcp") tcp_link_ = static_cast<int>(movers_.size());
    std::vector<int> joints;
    for (int i = 0; i < n; ++i) {
      for (const std::string& l : subtrees_[i]) {
        if (l == link.name) joints.push_back(i);
      }
    }
    movers_.push_back(joints);
  }
  Eigen::VectorXd q_home = Eigen::VectorXd::Zero(n);
  if (auto it = robot.named_poses().find("home"); it != robot.named_poses().end()) {
    q_home = it->second;
  }
  inertia_ = EffectiveInertia(q_home);
}

struct JointController::JointFrames {
  std::vector<Eigen::Vector3d> axis, origin;
  std::vector<bool> prismatic;
};

struct JointController::Body {
  double mass = 0.0;
  Eigen::Vector3d c = Eigen::Vector3d::Zero();  ///< com, root frame
  Eigen::Matrix3d I = Eigen::Matrix3d::Zero();  ///< about the com, root axes
  const std::vector<int>* movers = nullptr;
};

void JointController::AddBody(const Body& body, const JointFrames& f, const Eigen::Vector3d& g_root,
                              Eigen::MatrixXd* M, Eigen::VectorXd* gravity) const {
  const std::vector<int>& movers = *body.movers;
  // Jacobian columns of the body's com (linear) and rotation (angular) per moving joint.
  std::vector<Eigen::Vector3d> lin, ang;
  for (int i : movers) {
    lin.push_back(f.prismatic[i] ? f.axis[i]
                                 : Eigen::Vector3d(f.axis[i].cross(body.c - f.origin[i])));
    ang.push_back(f.prismatic[i] ? Eigen::Vector3d::Zero() : f.axis[i]);
    if (gravity != nullptr) (*gravity)[i] -= lin.back().dot(body.mass * g_root);
  }
  if (M == nullptr) return;
  for (size_t a = 0; a < movers.size(); ++a) {
    for (size_t b = 0; b < movers.size(); ++b) {
      (*M)(movers[a], movers[b]) += body.mass * lin[a].dot(lin[b]) + ang[a].dot(body.I * ang[b]);
    }
  }
}

void JointController::Compute(const Eigen::VectorXd& q, const Eigen::Isometry3d& X_W_base,
                              Eigen::MatrixXd* M, Eigen::VectorXd* gravity) const {
  const int n = static_cast<int>(robot_.actuated_joints().size());
  const auto poses = robot_.LinkPoses(q);
  const Eigen::Vector3d g_root = X_W_base.linear().transpose() * Eigen::Vector3d(0, 0, -9.81);
  JointFrames frames{std::vector<Eigen::Vector3d>(n), std::vector<Eigen::Vector3d>(n),
                     std::vector<bool>(n)};
  for (int i = 0; i < n; ++i) {
    const model::Joint* j = robot_.FindJoint(robot_.actuated_joints()[i]);
    JointFrame(robot_, j->name, poses, &frames.axis[i], &frames.origin[i]);
    frames.prismatic[i] = j->type == model::JointType::kPrismatic;
  }
  if (M != nullptr) M->setZero(n, n);
  if (gravity != nullptr) gravity->setZero(n);
  auto add = [&](double mass, const Eigen::Isometry3d& X_root_frame, const Eigen::Vector3d& p_com,
                 const Eigen::Matrix3d& inertia_com, const std::vector<int>& movers) {
    const Eigen::Matrix3d& R = X_root_frame.linear();
    AddBody({mass, X_root_frame * p_com, R * inertia_com * R.transpose(), &movers}, frames, g_root,
            M, gravity);
  };
  const auto& links = robot_.links();
  for (size_t k = 0; k < links.size(); ++k) {
    const model::Link& link = links[k];
    if (link.mass <= 0 || movers_[k].empty()) continue;
    add(link.mass, poses.at(link.name), link.p_link_com, link.inertia_com, movers_[k]);
  }
  // The payload: one more body, rigid on the tcp frame (the jaws hold it there).
  if (payload_.has_value() && payload_->mass > 0) {
    const std::string& tcp = links[static_cast<size_t>(tcp_link_)].name;
    add(payload_->mass, poses.at(tcp), payload_->p_tcp_com, payload_->inertia_com,
        movers_[static_cast<size_t>(tcp_link_)]);
  }
  if (M != nullptr) {
    for (int i = 0; i < n; ++i) {
      const model::Joint* j = robot_.FindJoint(robot_.actuated_joints()[i]);
      if (!frames.prismatic[i]) (*M)(i, i) += j->armature;  // the drive's reflected rotor inertia
      (*M)(i, i) = std::max((*M)(i, i), gains_.min_inertia);
    }
  }
}

Eigen::MatrixXd JointController::MassMatrix(const Eigen::VectorXd& q) const {
  Eigen::MatrixXd M;
  Compute(q, Eigen::Isometry3d::Identity(), &M, nullptr);
  return M;
}

Eigen::VectorXd JointController::GravityTorque(const Eigen::VectorXd& q,
                                               const Eigen::Isometry3d& X_W_base) const {
  Eigen::VectorXd g;
  Compute(q, X_W_base, nullptr, &g);
  return g;
}

Eigen::VectorXd JointController::EffectiveInertia(const Eigen::VectorXd& q) const {
  const Eigen::MatrixXd Minv = MassMatrix(q).inverse();
  Eigen::VectorXd I(Minv.rows());
  for (int i = 0; i < I.size(); ++i) I[i] = 1.0 / Minv(i, i);
  return I;
}

Eigen::VectorXd JointController::Command(const Eigen::VectorXd& q, const Eigen::VectorXd& qd,
                                         const Eigen::VectorXd& q_des,
                                         const Eigen::VectorXd& qd_des,
                                         const Eigen::VectorXd& qdd_des,
                                         const Eigen::VectorXd& temperatures, bool use_feedforward,
                                         const Eigen::Isometry3d& X_W_base) const {
  Eigen::MatrixXd M;
  Eigen::VectorXd g;
  Compute(q, X_W_base, &M, &g);
  const Eigen::MatrixXd Minv = M.inverse();
  for (int i = 0; i < inertia_.size(); ++i) inertia_[i] = 1.0 / Minv(i, i);
  const double w = gains_.bandwidth;
  const Eigen::VectorXd u =
      qdd_des + w * w * (q_des - q) + 2.0 * gains_.damping_ratio * w * (qd_des - qd);
  Eigen::VectorXd tau = M * u + g + nominal_damping_.cwiseProduct(qd_des);
  const double dt = gains_.control_period;
  if (use_feedforward && dynamics_.has_value()) {
    for (int i = 0; i < tau.size() && i < static_cast<int>(dynamics_->size()); ++i) {
      const JointFrictionModel& m = (*dynamics_)[i];
      const double c = m.viscous_at_ref + m.viscous_per_c * (temperatures[i] - m.ref_temperature_c);
      const double width = std::max(0.01, m.coulomb / (0.125 * inertia_[i] / dt));
      tau[i] += (c - nominal_damping_[i]) * qd_des[i] + m.coulomb * std::tanh(qd_des[i] / width);
    }
  }
  for (int i = 0; i < tau.size(); ++i) tau[i] = std::clamp(tau[i], -effort_[i], effort_[i]);
  return tau;
}

Eigen::VectorXd JointController::PlantTorques(const Eigen::VectorXd& qd,
                                              const Eigen::VectorXd& damping_factors) const {
  Eigen::VectorXd tau(qd.size());
  const double dt = gains_.control_period;
  for (int i = 0; i < qd.size(); ++i) {
    const double bound = 0.25 * inertia_[i] / dt;  // explicit-integration stability
    const double c = std::min(nominal_damping_[i] * damping_factors[i], bound);
    const double width = std::max(0.01, coulomb_[i] / (0.125 * inertia_[i] / dt));
    tau[i] = -c * qd[i] - coulomb_[i] * std::tanh(qd[i] / width);
  }
  return tau;
}

void JointController::SetDynamicsModel(std::optional<std::vector<JointFrictionModel>> model) {
  dynamics_ = std::move(model);
}

void JointController::SetPayload(std::optional<Payload> payload) {
  CELL_DEMAND(!payload.has_value() || tcp_link_ >= 0);
  payload_ = std::move(payload);
}

}  // namespace cell::sim
