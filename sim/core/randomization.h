#pragma once
// Domain randomization of an episode (issue 3 item 6), seeded: light colour temperature and
// intensity of several lights, oil stains and dark spots on parts, depth-hole statistics, floor
// unevenness, walking stop error, arm vibration after a walk, warm-joint damping, and the
// difference between the true camera and its nominal calibration.
//
// RandomizationConfig holds ranges (from sim/config/randomization.yaml); Sample() draws one
// episode's values. Thread safety: plain values.

#include <cstdint>
#include <random>
#include <string>
#include <vector>

#include "Eigen/Core"
#include "absl/status/statusor.h"

namespace cell::sim {

struct RandomizationConfig {
  int lights_min = 2, lights_max = 4;
  double light_temperature_min_k = 3500, light_temperature_max_k = 6500;
  double light_intensity_min = 0.6, light_intensity_max = 1.4;
  bool oil_stains = true;
  double stain_coverage_min = 0.15, stain_coverage_max = 0.45;
  double depth_hole_scale = 1.0;
  double floor_unevenness = 0.02;       ///< m, peak
  double walk_stop_error_min = 0.02;    ///< m
  double walk_stop_error_max = 0.03;    ///< m
  double walk_yaw_error_max = 0.01;     ///< rad
  double vibration_amplitude = 0.0015;  ///< m
  double vibration_frequency_hz = 4.0;
  double vibration_decay_s = 0.8;
  double warm_damping_increase = 0.15;
  double initial_joint_temperature_degc = 22.0;
  double camera_error_scale = 1.0;
  // True camera error at scale 1: focal length and principal point offsets, distortion,
  // mounting offset (translation, m; rotation, rad).
  double camera_focal_error = 0.006;  ///< fraction of fx, fy
  double camera_center_error_px = 2.0;
  double camera_k1 = -0.02;
  double camera_mount_error_m = 0.0015;
  double camera_mount_error_rad = 0.004;
};

/// Every value of the preset NONE: nominal lights, clean parts, no holes, flat floor, exact
/// stops, no vibration, no warming, true camera = nominal.
RandomizationConfig NoRandomization();

/// Reads sim/config/randomization.yaml. INVALID_ARGUMENT naming the key for unknown keys,
/// reversed ranges, negative values.
absl::StatusOr<RandomizationConfig> LoadRandomizationConfig(const std::string& path);
absl::Status ValidateRandomization(const RandomizationConfig& config);

struct LightSample {
  Eigen::Vector3d p_W;
  double kelvin = 5000;
  double intensity = 1.0;
};

struct CameraError {
  double fx_scale = 1.0, fy_scale = 1.0;
  double cx_offset = 0.0, cy_offset = 0.0;
  double k1 = 0.0;
  Eigen::Vector3d mount_translation = Eigen::Vector3d::Zero();  ///< in the camera link frame
  Eigen::Vector3d mount_rotation = Eigen::Vector3d::Zero();     ///< rotation vector, rad
};

struct EpisodeRandomization {
  std::vector<LightSample> lights;
  double stain_coverage = 0.0;
  double depth_hole_scale = 0.0;
  double floor_height_at_bin = 0.0;  ///< m, floor offset under the base at each station
  double floor_height_at_cnc = 0.0;
  CameraError camera;
};

/// Draws an episode. `cell_center_W` and the light height place the lights around the cell.
EpisodeRandomization Sample(const RandomizationConfig& config, std::mt19937_64& rng,
                            const Eigen::Vector3d& cell_center_W);

/// A walk's stop error: translation magnitude in [min, max] in a random direction, yaw error.
struct StopError {
  Eigen::Vector2d dxy = Eigen::Vector2d::Zero();  ///< m, in the station frame
  double dyaw = 0.0;                              ///< rad
};
StopError SampleStopError(const RandomizationConfig& config, std::mt19937_64& rng);

/// Arm vibration offset of the base at time `t_since_stop` after a walk: a decaying
/// oscillation in x and y (m) with random phase.
Eigen::Vector3d VibrationOffset(const RandomizationConfig& config, double t_since_stop,
                                double phase);

}  // namespace cell::sim
