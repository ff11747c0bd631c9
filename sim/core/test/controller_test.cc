// The joint controller's payload: the declared body adds exactly its Jacobian terms to g(q) and
// M(q), checked against Jacobians taken by finite differences of the model's forward kinematics
// of the tcp frame (independent of the controller's own analytic columns), at random
// configurations from a fixed seed.
#include "sim/core/controller.h"

#include <cstdlib>
#include <random>
#include <string>

#include "Eigen/Dense"
#include "gtest/gtest.h"

namespace cell::sim {
namespace {

std::string Root() {
  const char* d = std::getenv("CELL_SOURCE_DIR");
  return d != nullptr ? d : ".";
}

// Linear Jacobian of the point p_tcp (tcp frame) and angular Jacobian of the tcp frame, both
// in the root frame, by central differences.
void TcpJacobians(const model::RobotModel& robot, const Eigen::VectorXd& q,
                  const Eigen::Vector3d& p_tcp, Eigen::MatrixXd* Jv, Eigen::MatrixXd* Jw) {
  const int n = static_cast<int>(q.size());
  const double h = 1e-6;
  Jv->setZero(3, n);
  Jw->setZero(3, n);
  for (int i = 0; i < n; ++i) {
    Eigen::VectorXd a = q, b = q;
    a[i] -= h;
    b[i] += h;
    const Eigen::Isometry3d Xa = *robot.ForwardKinematics(a, "tcp");
    const Eigen::Isometry3d Xb = *robot.ForwardKinematics(b, "tcp");
    Jv->col(i) = (Xb * p_tcp - Xa * p_tcp) / (2 * h);
    const Eigen::AngleAxisd d(Xb.linear() * Xa.linear().transpose());
    Jw->col(i) = d.axis() * d.angle() / (2 * h);
  }
}

TEST(ControllerTest, PayloadAddsItsJacobianTermsToGravityAndMassMatrix) {
  auto robot = model::RobotModel::Load(Root() + "/sim/assets/robot/humanoid.urdf",
                                       Root() + "/sim/assets/robot/limits.yaml");
  ASSERT_TRUE(robot.ok()) << robot.status();
  JointController controller(*robot, ControllerGains{});
  const int n = static_cast<int>(robot->actuated_joints().size());

  Payload p;
  p.mass = 2.3;
  p.p_tcp_com = Eigen::Vector3d(0.01, -0.02, 0.04);
  const Eigen::Matrix3d R = Eigen::AngleAxisd(0.7, Eigen::Vector3d(1, 2, 3).normalized()).matrix();
  p.inertia_com = R * Eigen::Vector3d(0.004, 0.009, 0.011).asDiagonal() * R.transpose();

  std::mt19937_64 rng(5);
  Eigen::Isometry3d X_W_base = Eigen::Isometry3d::Identity();
  X_W_base.linear() = Eigen::AngleAxisd(0.05, Eigen::Vector3d::UnitX()).matrix();  // a slope
  const Eigen::Vector3d g_root = X_W_base.linear().transpose() * Eigen::Vector3d(0, 0, -9.81);
  for (int trial = 0; trial < 20; ++trial) {
    Eigen::VectorXd q(n);
    for (int i = 0; i < n; ++i) {
      const model::JointLimits& l = robot->FindJoint(robot->actuated_joints()[i])->limits;
      q[i] = std::uniform_real_distribution<double>(l.lower, l.upper)(rng);
    }
    controller.SetPayload(std::nullopt);
    const Eigen::VectorXd g0 = controller.GravityTorque(q, X_W_base);
    const Eigen::MatrixXd M0 = controller.MassMatrix(q);
    controller.SetPayload(p);
    const Eigen::VectorXd g1 = controller.GravityTorque(q, X_W_base);
    const Eigen::MatrixXd M1 = controller.MassMatrix(q);

    Eigen::MatrixXd Jv, Jw;
    TcpJacobians(*robot, q, p.p_tcp_com, &Jv, &Jw);
    const Eigen::Matrix3d R_tcp = robot->ForwardKinematics(q, "tcp")->linear();
    const Eigen::Matrix3d I_root = R_tcp * p.inertia_com * R_tcp.transpose();
    // τ = g(q) holds the weight m·g at the com: g gains −Jvᵀ·m·g.
    const Eigen::VectorXd dg = -Jv.transpose() * (p.mass * g_root);
    const Eigen::MatrixXd dM = p.mass * Jv.transpose() * Jv + Jw.transpose() * I_root * Jw;
    EXPECT_LT((g1 - g0 - dg).cwiseAbs().maxCoeff(), 1e-5) << "trial " << trial;
    EXPECT_LT((M1 - M0 - dM).cwiseAbs().maxCoeff(), 1e-5) << "trial " << trial;
    EXPECT_GT(dg.cwiseAbs().maxCoeff(), 1.0) << "the payload is felt (trial " << trial << ")";
  }
  // Cleared, the model is the robot's own again.
  controller.SetPayload(std::nullopt);
  EXPECT_FALSE(controller.payload().has_value());
}

}  // namespace
}  // namespace cell::sim
