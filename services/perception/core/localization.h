#pragma once
// Where the fixture and the robot really are after a walk (the walking base stops 2-3 cm off
// its station): LocateFixture measures the fixture's pose in the base frame from its fiducials
// (AprilTag tag36h11 of the cell description, corners refined, pose by PnP over every visible
// tag's corners) or from its geometry (ICP of the fixture plate and pins of the cell
// description against the depth cloud, several starts around the prior); LocateStation
// measures the base's true pose at a station from the station's reference (the bin station:
// the bin's fiducials or the bin's walls; the cnc station: the fixture).
//
// Results: the target's true pose in the world is the cell description's, so the measured
// X_B_target gives the base's true pose X_W_base = X_W_target · X_B_target⁻¹, the correction
// X_W_base_prior⁻¹ · X_W_base and, at a station, X_station_base = X_W_station⁻¹ · X_W_base
// (LocateFixture: relative to the station nearest to the prior). Stddevs are those of the
// base's position and orientation (first-order, from the Jacobian of the fit at the solution).
// kAuto uses the fiducials when at least `min_fiducials` of the target's tags are decoded in the
// colour image (and the PnP succeeds), else the geometry. The fiducial method without colour is
// INVALID_ARGUMENT naming `image.rgb`; the geometry method without depth names `image.depth`.
//
// Frames: W world (cell description), B robot base, C camera optical frame, F fixture.
// Thread safety: Localizer is immutable after construction; its methods may run concurrently.

#include <string>
#include <vector>

#include "Eigen/Geometry"
#include "absl/status/statusor.h"
#include "services/common/model/cell_description.h"
#include "services/perception/core/scene.h"

namespace cell::perception {

enum class LocalizationMethod { kAuto, kFiducials, kGeometry };
enum class LocalizationOutcome { kOk, kNotVisible, kLowConfidence };

struct LocalizationRequest {
  RgbdImage image;  ///< colour needed for fiducials, depth for geometry
  Intrinsics intrinsics;
  Eigen::Isometry3d X_BC = Eigen::Isometry3d::Identity();
  float depth_min = 0.15f, depth_max = 3.0f;
  Eigen::Isometry3d X_W_base_prior = Eigen::Isometry3d::Identity();  ///< odometry
  LocalizationMethod method = LocalizationMethod::kAuto;
};

struct LocalizationQuality {
  LocalizationMethod method = LocalizationMethod::kAuto;  ///< the one used
  double residual = 0.0;         ///< m: corner reprojection at the target, or ICP RMS
  double position_stddev = 0.0;  ///< m
  double rotation_stddev = 0.0;  ///< rad
  std::vector<int> fiducial_ids;
};

struct LocalizationResult {
  LocalizationOutcome outcome = LocalizationOutcome::kNotVisible;
  std::string message;
  Eigen::Isometry3d X_B_target = Eigen::Isometry3d::Identity();      ///< fixture (LocateFixture)
  Eigen::Isometry3d X_W_base = Eigen::Isometry3d::Identity();        ///< implied true base pose
  Eigen::Isometry3d X_station_base = Eigen::Isometry3d::Identity();  ///< LocateStation
  Eigen::Isometry3d correction = Eigen::Isometry3d::Identity();      ///< X_prior_measured
  LocalizationQuality quality;
};

struct LocalizerConfig {
  double max_residual = 0.0015;        ///< m, above: LOW_CONFIDENCE
  double max_position_stddev = 0.001;  ///< m, above: LOW_CONFIDENCE
  int min_fiducials = 1;               ///< tags needed for the fiducial method
  /// The walking base stands upright: its roll and pitch are the prior's and the fits estimate
  /// x, y, z and the heading only (a tilt error of the target would otherwise move the base by
  /// the tilt times the target's distance, about 1 m). false: all six degrees of freedom.
  bool upright_base = true;
  // Fiducials.
  /// Adds the X-junctions of the tags' bit grids (saddle points) refined with cv::cornerSubPix
  /// to the PnP. The outer corners keep the detector's edge-fitted values: cornerSubPix on
  /// those L-shaped corners is biased by blur (0.3 px RMS on the synthetic test, 4x the error).
  bool refine_corners = true;
  double corner_noise_px = 0.1;  ///< least corner noise assumed for the stddevs, px
  int max_hamming = 1;           ///< decoded bits corrected at most
  // Geometry (fixture ICP).
  double model_spacing = 0.003;  ///< m, surface sampling of the fixture model
  double crop_margin = 0.05;     ///< m, scene box around the prior fixture model
  double start_offset = 0.03;    ///< m, starts at prior ± this in x and y
  double start_yaw = 0.0523599;  ///< rad (3°), starts at prior ± this in yaw
  int min_scene_points = 400;    ///< cropped scene points needed, else NOT_VISIBLE
  int min_inliers = 300;         ///< model points matched at the end, else NOT_VISIBLE
};

class Localizer {
 public:
  /// `cell` must outlive the localizer.
  Localizer(const model::CellDescription& cell, LocalizerConfig config = {});

  /// NOT_FOUND naming `fixture_id` (the fixture's solid name, e.g. "fixture_plate", or
  /// "fixture"); INVALID_ARGUMENT naming the field for an inconsistent frame.
  absl::StatusOr<LocalizationResult> LocateFixture(const LocalizationRequest& request,
                                                   const std::string& fixture_id) const;
  /// NOT_FOUND naming `station_id`.
  absl::StatusOr<LocalizationResult> LocateStation(const LocalizationRequest& request,
                                                   const std::string& station_id) const;

  /// The fiducial ids that locate `target` ("fixture" or the fixture's solid name, "bin", or a
  /// station name: "bin" → the bin, "cnc" → the fixture). The fixture's tags are those whose
  /// centre lies over the fixture solid's footprint (inside the x-y extent of its shapes, from
  /// its bottom to 5 cm above its top, in the solid's frame); the bin's are the other tags
  /// within 0.5 m of the bin frame's origin (horizontally) and nearer to the bin than to the
  /// fixture. NOT_FOUND for an unknown target.
  absl::StatusOr<std::vector<int>> TargetFiducials(const std::string& target) const;

 private:
  const model::CellDescription& cell_;
  LocalizerConfig config_;
};

}  // namespace cell::perception
