#pragma once
// Joint temperatures and the damping they cause. The field report: warm joints have ~15 % more
// viscous damping than cold ones, which gave 5 mm of tracking error until a temperature model
// was identified. Each joint heats with the mechanical and copper losses of its motion and
// cools toward ambient (first-order thermal model); its viscous damping grows linearly with
// temperature, from `damping_cold` at `t_cold` to damping_cold · (1 + rise) at `t_hot`.
//
// Units: °C, s, N·m·s/rad. Thread safety: not thread-safe; owned by the simulation thread.

#include <vector>

#include "Eigen/Core"

namespace cell::sim {

struct ThermalParams {
  double ambient_c = 22.0;
  double t_cold_c = 22.0;
  double t_hot_c = 62.0;
  double damping_rise = 0.15;     ///< fractional damping increase from cold to hot
  double heat_per_joule = 0.02;   ///< °C per J of dissipated energy
  double copper_loss = 0.002;     ///< W per (N·m)² of torque
  double cooling_time_s = 600.0;  ///< time constant toward ambient
};

class ThermalModel {
 public:
  ThermalModel(int joints, const ThermalParams& params);

  /// Advances by dt with the joints' torques and velocities.
  void Step(const Eigen::VectorXd& tau, const Eigen::VectorXd& qd, double dt);
  /// Sets every joint to `celsius` (Reset, fault injection).
  void SetTemperature(int joint, double celsius);
  void SetAll(double celsius);

  const Eigen::VectorXd& temperatures() const { return temperature_; }
  /// Damping factor (1 cold, 1 + rise hot, clamped) per joint.
  Eigen::VectorXd DampingFactors() const;
  const ThermalParams& params() const { return params_; }

 private:
  ThermalParams params_;
  Eigen::VectorXd temperature_;
};

}  // namespace cell::sim
