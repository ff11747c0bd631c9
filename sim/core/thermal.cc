#include "sim/core/thermal.h"

#include <algorithm>
#include <cmath>

namespace cell::sim {

ThermalModel::ThermalModel(int joints, const ThermalParams& params)
    : params_(params), temperature_(Eigen::VectorXd::Constant(joints, params.ambient_c)) {}

void ThermalModel::Step(const Eigen::VectorXd& tau, const Eigen::VectorXd& qd, double dt) {
  const double decay = std::exp(-dt / params_.cooling_time_s);
  for (int i = 0; i < temperature_.size(); ++i) {
    const double power = std::abs(tau[i] * qd[i]) + params_.copper_loss * tau[i] * tau[i];
    temperature_[i] = params_.ambient_c + (temperature_[i] - params_.ambient_c) * decay +
                      params_.heat_per_joule * power * dt;
  }
}

void ThermalModel::SetTemperature(int joint, double celsius) { temperature_[joint] = celsius; }

void ThermalModel::SetAll(double celsius) { temperature_.setConstant(celsius); }

Eigen::VectorXd ThermalModel::DampingFactors() const {
  Eigen::VectorXd f(temperature_.size());
  const double span = params_.t_hot_c - params_.t_cold_c;
  for (int i = 0; i < f.size(); ++i) {
    const double x = std::clamp((temperature_[i] - params_.t_cold_c) / span, 0.0, 1.0);
    f[i] = 1.0 + params_.damping_rise * x;
  }
  return f;
}

}  // namespace cell::sim
