#include "sim/core/shaker.h"

#include <cmath>

#include "absl/strings/str_cat.h"

namespace cell::sim {

absl::Status ValidateShake(const ShakeParams& p) {
  if (!(p.amplitude_m > 0.0 && p.amplitude_m <= kShakeMaxAmplitude)) {
    return absl::InvalidArgumentError(
        absl::StrCat("amplitude_m = ", p.amplitude_m, " outside (0, ", kShakeMaxAmplitude, "] m"));
  }
  if (!(p.frequency_hz >= kShakeMinFrequency && p.frequency_hz <= kShakeMaxFrequency)) {
    return absl::InvalidArgumentError(absl::StrCat("frequency_hz = ", p.frequency_hz, " outside [",
                                                   kShakeMinFrequency, ", ", kShakeMaxFrequency,
                                                   "] Hz"));
  }
  if (!(p.duration_s > 0.0 && p.duration_s <= kShakeMaxDuration)) {
    return absl::InvalidArgumentError(
        absl::StrCat("duration_s = ", p.duration_s, " outside (0, ", kShakeMaxDuration, "] s"));
  }
  return absl::OkStatus();
}

Eigen::Vector3d ShakeOffset(const ShakeParams& p, double t) {
  if (!(t > 0.0 && t < p.duration_s)) return Eigen::Vector3d::Zero();
  const double envelope = std::pow(std::sin(M_PI * t / p.duration_s), 2);
  const double w = 2.0 * M_PI * p.frequency_hz;
  const double a = envelope * p.amplitude_m;
  // An ellipse whose axes turn slowly, so the parts are pushed from every side; the bump is
  // (1 - cos 2wt)/2 ≥ 0, twice per orbit.
  const double turn = 0.5 * w * t / 7.0;
  const Eigen::Vector2d e(a * std::sin(w * t), 0.6 * a * std::cos(w * t));
  const Eigen::Vector2d xy(std::cos(turn) * e.x() - std::sin(turn) * e.y(),
                           std::sin(turn) * e.x() + std::cos(turn) * e.y());
  return Eigen::Vector3d(xy.x(), xy.y(), 0.5 * a * 0.5 * (1.0 - std::cos(2.0 * w * t)));
}

void BinShaker::Start(const ShakeParams& p, double sim_time) {
  params_ = p;
  start_ = sim_time;
  active_ = true;
  ++shakes_;
}

std::optional<Eigen::Vector3d> BinShaker::Step(double sim_time) {
  if (!active_) return std::nullopt;
  const double t = sim_time - start_;
  if (t >= params_.duration_s) {
    active_ = false;
    return Eigen::Vector3d::Zero();
  }
  return ShakeOffset(params_, t);
}

}  // namespace cell::sim
