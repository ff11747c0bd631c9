#pragma once
// The bin station's shaker: a short vibration of the bin that re-disturbs the pile when the
// robot finds nothing it can pick (the field report's fix: "a bin shake"). Like a vibratory
// table it moves the bin only: a horizontal orbit of `amplitude` with an upward bump twice per
// period (peak upward acceleration well above g, so parts hop and turn), under a sin² envelope
// that starts and ends the motion at rest. The bin returns exactly to where the cell puts it.
// Thread safety: a value type; RobotSim owns one under its mutex.
#include <optional>

#include "Eigen/Core"
#include "absl/status/status.h"

namespace cell::sim {

struct ShakeParams {
  double amplitude_m = 0.008;  ///< peak horizontal displacement (the bump is half of it)
  double frequency_hz = 6.0;   ///< orbit frequency
  double duration_s = 1.5;     ///< shaking time, without the settling after it
};

/// Limits the station accepts (a bigger shake throws parts over the rim).
inline constexpr double kShakeMaxAmplitude = 0.02;  // m
inline constexpr double kShakeMinFrequency = 1.0;   // Hz
inline constexpr double kShakeMaxFrequency = 10.0;  // Hz
inline constexpr double kShakeMaxDuration = 5.0;    // s

/// INVALID_ARGUMENT naming the field and value when a parameter is outside the limits above
/// (amplitude in (0, kShakeMaxAmplitude], frequency in [min, max], duration in (0, max]).
absl::Status ValidateShake(const ShakeParams& p);

/// The bin's displacement from rest `t` seconds into a shake (zero outside [0, duration]).
/// z is never negative: the bin lifts off its table and comes back.
Eigen::Vector3d ShakeOffset(const ShakeParams& p, double t);

class BinShaker {
 public:
  /// Starts a shake at `sim_time` (a running one is replaced). Precondition: p is valid.
  void Start(const ShakeParams& p, double sim_time);
  /// The offset to apply in the step ending at `sim_time` while shaking; one last zero when the
  /// shake has just ended; nullopt otherwise (the bin rests and is left alone).
  std::optional<Eigen::Vector3d> Step(double sim_time);
  bool active() const { return active_; }
  int shakes() const { return shakes_; }  ///< started since construction

 private:
  ShakeParams params_;
  double start_ = 0.0;
  bool active_ = false;
  int shakes_ = 0;
};

}  // namespace cell::sim
