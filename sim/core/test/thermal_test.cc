#include "sim/core/thermal.h"

#include "gtest/gtest.h"

namespace cell::sim {
namespace {

TEST(ThermalModelTest, WorkHeatsIdleCoolsAndDampingRisesFifteenPercent) {
  ThermalParams p;
  ThermalModel m(2, p);
  EXPECT_DOUBLE_EQ(m.DampingFactors()[0], 1.0);
  Eigen::VectorXd tau(2), qd(2);
  tau << 60, 0;
  qd << 1.5, 0;
  for (int i = 0; i < 60 * 500; ++i) m.Step(tau, qd, 0.002);  // a minute of hard work
  EXPECT_GT(m.temperatures()[0], p.ambient_c + 20);
  EXPECT_NEAR(m.temperatures()[1], p.ambient_c, 1e-9);
  m.SetAll(p.t_hot_c);
  EXPECT_NEAR(m.DampingFactors()[0], 1.15, 1e-12);
  m.SetAll(200);
  EXPECT_NEAR(m.DampingFactors()[0], 1.15, 1e-12) << "clamped";
  const double hot = m.temperatures()[0];
  Eigen::VectorXd zero = Eigen::VectorXd::Zero(2);
  for (int i = 0; i < 600 * 500; ++i) m.Step(zero, zero, 0.002);  // ten idle minutes
  EXPECT_LT(m.temperatures()[0] - p.ambient_c, (hot - p.ambient_c) * 0.4);
}

}  // namespace
}  // namespace cell::sim
