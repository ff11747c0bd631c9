#pragma once
// Internals of the localizer shared by localization.cc, localization_fiducials.cc and
// localization_geometry.cc. Not part of the API.
//
// Thread safety: pure functions.

#include <string>
#include <vector>

#include "Eigen/Core"
#include "Eigen/Geometry"
#include "absl/status/statusor.h"
#include "services/common/model/cell_description.h"
#include "services/perception/core/localization.h"
#include "services/perception/core/scene.h"

namespace cell::perception::internal {

using Matrix6d = Eigen::Matrix<double, 6, 6>;

/// One measurement of a target's pose in B. `seen` false: the target was not found well enough
/// (`message` says why); the other fields are then unset.
struct TargetMeasurement {
  bool seen = false;
  std::string message;
  Eigen::Isometry3d X_B_target = Eigen::Isometry3d::Identity();
  double residual = 0.0;         ///< m
  double position_stddev = 0.0;  ///< m, the base's position
  double rotation_stddev = 0.0;  ///< rad
  std::vector<int> fiducial_ids;
  int tags_decoded = 0;  ///< target tags decoded (fiducial method)
};

/// Twists ξ = (ω, v) at the base's origin (in B) that a fit may use, as columns: all six, or
/// for an upright base (LocalizerConfig::upright_base) the rotation about the world's vertical
/// `up_B` and the three translations.
using TwistBasis = Eigen::Matrix<double, 6, Eigen::Dynamic>;
TwistBasis MakeTwistBasis(bool upright, const Eigen::Vector3d& up_B);

/// Position and rotation stddevs (sqrt of the traces) of Σ = σ² · basis · H⁻¹ · basisᵀ, H the
/// information of the fit's parameters along `basis`. Infinite when H is singular.
void StddevsInBasis(const Eigen::MatrixXd& H, const TwistBasis& basis, double sigma2,
                    double* position_stddev, double* rotation_stddev);

/// The base's orientation with the prior's roll and pitch and the measured heading: the yaw
/// (about the world's z) of X_W_base · X_W_base_prior⁻¹ applied to the prior.
Eigen::Isometry3d UprightBase(const Eigen::Isometry3d& X_W_base,
                              const Eigen::Isometry3d& X_W_base_prior);

/// Small rigid motion exp(ξ) for ξ = (ω, v) (rotation vector, translation), applied on the left.
Eigen::Isometry3d TwistToPose(const Eigen::Matrix<double, 6, 1>& xi);

/// Fiducial ids over the fixture's footprint and beside the bin (see Localizer::TargetFiducials).
std::vector<int> FixtureFiducialIds(const model::CellDescription& cell);
std::vector<int> BinFiducialIds(const model::CellDescription& cell);

/// Detects the target's tags (tag36h11) in the colour image, refines their corners and solves
/// one PnP over all of them for X_C_target; the result is X_B_target = X_BC · X_C_target.
/// `tags` are the target's fiducials, X_W_target its frame in the cell. Not seen when fewer
/// than `config.min_fiducials` target tags decode. INTERNAL when OpenCV throws.
absl::StatusOr<TargetMeasurement> MeasureFiducials(const LocalizationRequest& request,
                                                   const std::vector<model::Fiducial>& tags,
                                                   const Eigen::Isometry3d& X_W_target,
                                                   const LocalizerConfig& config);

/// ICP of the fixture (solids of category fixture and pin, and the marker plates on it) against
/// the depth cloud cropped around the prior, from several starts.
absl::StatusOr<TargetMeasurement> MeasureFixtureGeometry(const LocalizationRequest& request,
                                                         const model::CellDescription& cell,
                                                         const LocalizerConfig& config);

/// RefineBin from the prior bin pose; stddevs from the point-to-plane information of the bin's
/// inner surfaces at the refined pose (its planar degrees of freedom: x, y, z, yaw).
absl::StatusOr<TargetMeasurement> MeasureBinGeometry(const LocalizationRequest& request,
                                                     const model::CellDescription& cell,
                                                     const LocalizerConfig& config);

}  // namespace cell::perception::internal
