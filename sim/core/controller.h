#pragma once
// The robot's joint controller at the control rate, and the actuator "plant" effects that the
// physics engine does not model by itself (viscous damping that grows with temperature,
// Coulomb friction), applied as joint torques to Bullet.
//
//   τ_cmd  = M(q)·(q̈_d + ω²·(q_d − q) + 2ζω·(q̇_d − q̇)) + g(q) + c_nominal·q̇_d + τ_ff
//   τ_joint = clamp(τ_cmd, effort) − c_true(T)·q̇ − f_c·tanh(q̇/ε)
//
// a computed-torque controller: M(q) is the robot's joint-space mass matrix from its own model
// plus the payload the user declares (SetPayload: what the tool holds, as a rigid body on the
// "tcp" frame, like a real controller's payload setting), so every mode of the arm sees the
// same bandwidth ω, which keeps the explicitly applied torques stable at the control rate; g(q)
// the gravity torque of the robot's links and the payload. Without a declared payload a held
// part sags by its gravity torque over M·ω² (no integral term): ~0.015 rad for the 2.3 kg
// bracket. c_nominal is the URDF (cold) damping. τ_ff is the
// optional feedforward of an identified dynamics model (SetDynamicsModel): the difference
// between the model's damping at the joint's temperature and the nominal one, plus its
// Coulomb term. Without it, warm joints track worse (the field report's 5 mm).
//
// Thread safety: not thread-safe; owned by the simulation thread.

#include <optional>
#include <vector>

#include "Eigen/Core"
#include "Eigen/Geometry"
#include "services/common/model/robot_model.h"

namespace cell::sim {

/// Temperature-dependent friction model of one joint (what calibration identifies).
struct JointFrictionModel {
  double viscous_at_ref = 0.0;  ///< N·m·s/rad at ref_temperature_c
  double viscous_per_c = 0.0;   ///< N·m·s/rad per °C
  double coulomb = 0.0;         ///< N·m
  double ref_temperature_c = 22.0;
};

/// What the tool holds, as the user declares it to the controller (UR set_payload, ABB
/// loaddata): a rigid body attached to the "tcp" frame.
struct Payload {
  double mass = 0.0;                                      ///< kg
  Eigen::Vector3d p_tcp_com = Eigen::Vector3d::Zero();    ///< centre of mass in the tcp frame, m
  Eigen::Matrix3d inertia_com = Eigen::Matrix3d::Zero();  ///< kg·m², about the com, tcp axes
};

struct ControllerGains {
  double bandwidth = 25.0;  ///< rad/s, natural frequency of the position loop
  double damping_ratio = 1.0;
  double min_inertia = 0.001;     ///< kg·m² floor for the reflected inertia
  double control_period = 0.002;  ///< s; bounds the explicit damping terms for stability
};

class JointController {
 public:
  JointController(const model::RobotModel& robot, const ControllerGains& gains);

  /// Torque command for the actuated joints (RobotModel order). `X_W_base` orients gravity.
  Eigen::VectorXd Command(const Eigen::VectorXd& q, const Eigen::VectorXd& qd,
                          const Eigen::VectorXd& q_des, const Eigen::VectorXd& qd_des,
                          const Eigen::VectorXd& qdd_des, const Eigen::VectorXd& temperatures,
                          bool use_feedforward, const Eigen::Isometry3d& X_W_base) const;

  /// Plant torques added to the command: −c_true(T)·q̇ − Coulomb, with `damping_factors` from
  /// the thermal model (1 cold, 1.15 hot).
  Eigen::VectorXd PlantTorques(const Eigen::VectorXd& qd,
                               const Eigen::VectorXd& damping_factors) const;

  /// Installs (or removes, with nullopt) the identified friction model, one per joint.
  void SetDynamicsModel(std::optional<std::vector<JointFrictionModel>> model);
  bool has_dynamics_model() const { return dynamics_.has_value(); }

  /// Declares (or removes, with nullopt) the payload, used from the next Command(). The caller
  /// validates it (RobotSim::SetPayload). Precondition: the robot has a "tcp" frame.
  void SetPayload(std::optional<Payload> payload);
  const std::optional<Payload>& payload() const { return payload_; }

  /// Joint-space mass matrix at q (actuated joints; prismatic rows in kg), payload included.
  Eigen::MatrixXd MassMatrix(const Eigen::VectorXd& q) const;
  /// Gravity torque at q with the base oriented by X_W_base, payload included: τ = g(q) holds
  /// the arm still.
  Eigen::VectorXd GravityTorque(const Eigen::VectorXd& q, const Eigen::Isometry3d& X_W_base) const;
  /// Effective inertia of each joint with the others free: 1 / (M⁻¹)_ii.
  Eigen::VectorXd EffectiveInertia(const Eigen::VectorXd& q) const;

 private:
  /// World-frame (root-frame) joint axes and origins at one configuration.
  struct JointFrames;
  /// A rigid body: mass, com and inertia in the root frame, and the actuated joints moving it.
  struct Body;

  const model::RobotModel& robot_;
  void Compute(const Eigen::VectorXd& q, const Eigen::Isometry3d& X_W_base, Eigen::MatrixXd* M,
               Eigen::VectorXd* gravity) const;
  /// Adds `body`'s share to M and to the gravity torque (either may be null).
  void AddBody(const Body& body, const JointFrames& frames, const Eigen::Vector3d& g_root,
               Eigen::MatrixXd* M, Eigen::VectorXd* gravity) const;
  std::vector<std::vector<int>>
      movers_;         ///< per link (RobotModel order): actuated joints moving it
  int tcp_link_ = -1;  ///< index of the "tcp" link in RobotModel::links(), -1 without one
  std::optional<Payload> payload_;

  ControllerGains gains_;
  Eigen::VectorXd nominal_damping_, coulomb_, effort_;
  mutable Eigen::VectorXd inertia_;  ///< effective inertia at the last Command()
  std::optional<std::vector<JointFrictionModel>> dynamics_;
  std::vector<std::vector<std::string>> subtrees_;  ///< links moved by each actuated joint
};

}  // namespace cell::sim
