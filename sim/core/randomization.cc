#include "sim/core/randomization.h"

#include <cmath>
#include <fstream>
#include <functional>
#include <map>

#include "absl/strings/str_cat.h"
#include "services/common/core/status_macros.h"
#include "yaml-cpp/yaml.h"

namespace cell::sim {

RandomizationConfig NoRandomization() {
  RandomizationConfig c;
  c.lights_min = c.lights_max = 2;
  c.light_temperature_min_k = c.light_temperature_max_k = 5000;
  c.light_intensity_min = c.light_intensity_max = 1.0;
  c.oil_stains = false;
  c.stain_coverage_min = c.stain_coverage_max = 0.0;
  c.depth_hole_scale = 0.0;
  c.floor_unevenness = 0.0;
  c.walk_stop_error_min = c.walk_stop_error_max = 0.0;
  c.walk_yaw_error_max = 0.0;
  c.vibration_amplitude = 0.0;
  c.warm_damping_increase = 0.0;
  c.camera_error_scale = 0.0;
  return c;
}

absl::Status ValidateRandomization(const RandomizationConfig& c) {
  auto range = [](const char* name, double lo, double hi) -> absl::Status {
    if (!std::isfinite(lo) || !std::isfinite(hi) || lo < 0 || hi < lo) {
      return absl::InvalidArgumentError(absl::StrCat("randomization ", name, ": range [", lo, ", ",
                                                     hi, "] must be finite, >= 0 and min <= max"));
    }
    return absl::OkStatus();
  };
  CELL_RETURN_IF_ERROR(range("lights", c.lights_min, c.lights_max));
  if (c.lights_min < 1) return absl::InvalidArgumentError("randomization lights_min must be >= 1");
  CELL_RETURN_IF_ERROR(
      range("light_temperature_k", c.light_temperature_min_k, c.light_temperature_max_k));
  if (c.light_temperature_min_k < 1000 || c.light_temperature_max_k > 40000) {
    return absl::InvalidArgumentError(
        "randomization light_temperature_k must lie in [1000, 40000] K");
  }
  CELL_RETURN_IF_ERROR(range("light_intensity", c.light_intensity_min, c.light_intensity_max));
  CELL_RETURN_IF_ERROR(range("stain_coverage", c.stain_coverage_min, c.stain_coverage_max));
  if (c.stain_coverage_max > 1) {
    return absl::InvalidArgumentError("randomization stain_coverage_max must be <= 1");
  }
  CELL_RETURN_IF_ERROR(range("walk_stop_error", c.walk_stop_error_min, c.walk_stop_error_max));
  for (auto [name, v] : std::vector<std::pair<const char*, double>>{
           {"depth_hole_scale", c.depth_hole_scale},
           {"floor_unevenness", c.floor_unevenness},
           {"walk_yaw_error_max", c.walk_yaw_error_max},
           {"vibration_amplitude", c.vibration_amplitude},
           {"vibration_frequency_hz", c.vibration_frequency_hz},
           {"vibration_decay_s", c.vibration_decay_s},
           {"warm_damping_increase", c.warm_damping_increase},
           {"camera_error_scale", c.camera_error_scale}}) {
    if (!std::isfinite(v) || v < 0) {
      return absl::InvalidArgumentError(
          absl::StrCat("randomization ", name, " = ", v, " must be finite and >= 0"));
    }
  }
  if (c.vibration_decay_s <= 0) {
    return absl::InvalidArgumentError("randomization vibration_decay_s must be > 0");
  }
  return absl::OkStatus();
}

absl::StatusOr<RandomizationConfig> LoadRandomizationConfig(const std::string& path) {
  YAML::Node root;
  try {
    root = YAML::LoadFile(path);
  } catch (const YAML::Exception& e) {
    return absl::InvalidArgumentError(absl::StrCat(path, ": ", e.what()));
  }
  RandomizationConfig c;
  std::map<std::string, std::function<void(const YAML::Node&)>> fields = {
      {"lights_min", [&](const YAML::Node& n) { c.lights_min = n.as<int>(); }},
      {"lights_max", [&](const YAML::Node& n) { c.lights_max = n.as<int>(); }},
      {"light_temperature_min_k",
       [&](const YAML::Node& n) { c.light_temperature_min_k = n.as<double>(); }},
      {"light_temperature_max_k",
       [&](const YAML::Node& n) { c.light_temperature_max_k = n.as<double>(); }},
      {"light_intensity_min", [&](const YAML::Node& n) { c.light_intensity_min = n.as<double>(); }},
      {"light_intensity_max", [&](const YAML::Node& n) { c.light_intensity_max = n.as<double>(); }},
      {"oil_stains", [&](const YAML::Node& n) { c.oil_stains = n.as<bool>(); }},
      {"stain_coverage_min", [&](const YAML::Node& n) { c.stain_coverage_min = n.as<double>(); }},
      {"stain_coverage_max", [&](const YAML::Node& n) { c.stain_coverage_max = n.as<double>(); }},
      {"depth_hole_scale", [&](const YAML::Node& n) { c.depth_hole_scale = n.as<double>(); }},
      {"floor_unevenness", [&](const YAML::Node& n) { c.floor_unevenness = n.as<double>(); }},
      {"walk_stop_error_min", [&](const YAML::Node& n) { c.walk_stop_error_min = n.as<double>(); }},
      {"walk_stop_error_max", [&](const YAML::Node& n) { c.walk_stop_error_max = n.as<double>(); }},
      {"walk_yaw_error_max", [&](const YAML::Node& n) { c.walk_yaw_error_max = n.as<double>(); }},
      {"vibration_amplitude", [&](const YAML::Node& n) { c.vibration_amplitude = n.as<double>(); }},
      {"vibration_frequency_hz",
       [&](const YAML::Node& n) { c.vibration_frequency_hz = n.as<double>(); }},
      {"vibration_decay_s", [&](const YAML::Node& n) { c.vibration_decay_s = n.as<double>(); }},
      {"warm_damping_increase",
       [&](const YAML::Node& n) { c.warm_damping_increase = n.as<double>(); }},
      {"initial_joint_temperature_degc",
       [&](const YAML::Node& n) { c.initial_joint_temperature_degc = n.as<double>(); }},
      {"camera_error_scale", [&](const YAML::Node& n) { c.camera_error_scale = n.as<double>(); }},
      {"camera_focal_error", [&](const YAML::Node& n) { c.camera_focal_error = n.as<double>(); }},
      {"camera_center_error_px",
       [&](const YAML::Node& n) { c.camera_center_error_px = n.as<double>(); }},
      {"camera_k1", [&](const YAML::Node& n) { c.camera_k1 = n.as<double>(); }},
      {"camera_mount_error_m",
       [&](const YAML::Node& n) { c.camera_mount_error_m = n.as<double>(); }},
      {"camera_mount_error_rad",
       [&](const YAML::Node& n) { c.camera_mount_error_rad = n.as<double>(); }},
  };
  if (!root.IsMap()) return absl::InvalidArgumentError(absl::StrCat(path, ": expected a map"));
  for (const auto& kv : root) {
    const std::string key = kv.first.as<std::string>();
    auto it = fields.find(key);
    if (it == fields.end()) {
      return absl::InvalidArgumentError(absl::StrCat(path, ": unknown key '", key, "'"));
    }
    try {
      it->second(kv.second);
    } catch (const YAML::Exception& e) {
      return absl::InvalidArgumentError(absl::StrCat(path, ": key '", key, "': ", e.what()));
    }
  }
  CELL_RETURN_IF_ERROR(ValidateRandomization(c));
  return c;
}

EpisodeRandomization Sample(const RandomizationConfig& c, std::mt19937_64& rng,
                            const Eigen::Vector3d& center) {
  auto uniform = [&](double lo, double hi) {
    return lo + (hi - lo) * std::uniform_real_distribution<double>(0.0, 1.0)(rng);
  };
  EpisodeRandomization e;
  const int lights = std::uniform_int_distribution<int>(c.lights_min, c.lights_max)(rng);
  for (int i = 0; i < lights; ++i) {
    LightSample l;
    const double angle = uniform(0, 2 * M_PI);
    const double radius = uniform(0.5, 2.5);
    l.p_W = center +
            Eigen::Vector3d(radius * std::cos(angle), radius * std::sin(angle), uniform(2.2, 3.2));
    l.kelvin = uniform(c.light_temperature_min_k, c.light_temperature_max_k);
    l.intensity = uniform(c.light_intensity_min, c.light_intensity_max);
    e.lights.push_back(l);
  }
  e.stain_coverage = c.oil_stains ? uniform(c.stain_coverage_min, c.stain_coverage_max) : 0.0;
  e.depth_hole_scale = c.depth_hole_scale;
  e.floor_height_at_bin = uniform(-c.floor_unevenness, c.floor_unevenness) * 0.25;
  e.floor_height_at_cnc = uniform(-c.floor_unevenness, c.floor_unevenness) * 0.25;
  const double s = c.camera_error_scale;
  std::normal_distribution<double> unit(0.0, 1.0);
  e.camera.fx_scale = 1.0 + s * c.camera_focal_error * unit(rng);
  e.camera.fy_scale = 1.0 + s * c.camera_focal_error * unit(rng);
  e.camera.cx_offset = s * c.camera_center_error_px * unit(rng);
  e.camera.cy_offset = s * c.camera_center_error_px * unit(rng);
  e.camera.k1 = s * c.camera_k1;
  e.camera.mount_translation =
      s * c.camera_mount_error_m * Eigen::Vector3d(unit(rng), unit(rng), unit(rng));
  e.camera.mount_rotation =
      s * c.camera_mount_error_rad * Eigen::Vector3d(unit(rng), unit(rng), unit(rng));
  return e;
}

StopError SampleStopError(const RandomizationConfig& c, std::mt19937_64& rng) {
  std::uniform_real_distribution<double> u(0.0, 1.0);
  StopError e;
  const double magnitude =
      c.walk_stop_error_min + (c.walk_stop_error_max - c.walk_stop_error_min) * u(rng);
  const double direction = 2 * M_PI * u(rng);
  e.dxy = magnitude * Eigen::Vector2d(std::cos(direction), std::sin(direction));
  e.dyaw = c.walk_yaw_error_max * (2 * u(rng) - 1);
  return e;
}

Eigen::Vector3d VibrationOffset(const RandomizationConfig& c, double t, double phase) {
  if (c.vibration_amplitude <= 0 || t < 0) return Eigen::Vector3d::Zero();
  const double envelope = c.vibration_amplitude * std::exp(-t / c.vibration_decay_s);
  const double w = 2 * M_PI * c.vibration_frequency_hz;
  return envelope * Eigen::Vector3d(std::sin(w * t + phase), std::sin(1.3 * w * t + 2 * phase), 0);
}

}  // namespace cell::sim
