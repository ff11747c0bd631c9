// Localizer: request validation, which fiducials belong to which target, the choice of method
// and the results derived from the measured target pose.
#include "services/perception/core/localization.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "Eigen/Eigenvalues"

#include "absl/strings/str_cat.h"
#include "absl/strings/str_join.h"
#include "services/common/core/status_macros.h"
#include "services/perception/core/localization_internal.h"

namespace cell::perception {
namespace internal {

TwistBasis MakeTwistBasis(bool upright, const Eigen::Vector3d& up_B) {
  if (!upright) return Matrix6d::Identity();
  TwistBasis b = TwistBasis::Zero(6, 4);
  b.block<3, 1>(0, 0) = up_B.normalized();
  b.block<3, 3>(3, 1) = Eigen::Matrix3d::Identity();
  return b;
}

void StddevsInBasis(const Eigen::MatrixXd& H, const TwistBasis& basis, double sigma2,
                    double* position_stddev, double* rotation_stddev) {
  const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(H);
  const double inf = std::numeric_limits<double>::infinity();
  if (eig.info() != Eigen::Success || H.rows() != basis.cols() ||
      !(eig.eigenvalues().minCoeff() > 1e-12 * std::max(1.0, eig.eigenvalues().maxCoeff()))) {
    *position_stddev = *rotation_stddev = inf;
    return;
  }
  const Eigen::MatrixXd cov_k = sigma2 * eig.eigenvectors() *
                                eig.eigenvalues().cwiseInverse().asDiagonal() *
                                eig.eigenvectors().transpose();
  const Matrix6d cov = basis * cov_k * basis.transpose();
  *rotation_stddev = std::sqrt(std::max(0.0, cov.topLeftCorner<3, 3>().trace()));
  *position_stddev = std::sqrt(std::max(0.0, cov.bottomRightCorner<3, 3>().trace()));
}

Eigen::Isometry3d UprightBase(const Eigen::Isometry3d& X_W_base,
                              const Eigen::Isometry3d& X_W_base_prior) {
  const Eigen::Matrix3d R = X_W_base.linear() * X_W_base_prior.linear().transpose();
  const double yaw = std::atan2(R(1, 0) - R(0, 1), R(0, 0) + R(1, 1));
  Eigen::Isometry3d out = X_W_base;
  out.linear() =
      Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()).matrix() * X_W_base_prior.linear();
  return out;
}

Eigen::Isometry3d TwistToPose(const Eigen::Matrix<double, 6, 1>& xi) {
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  const Eigen::Vector3d w = xi.head<3>();
  if (w.norm() > 0.0) X.linear() = Eigen::AngleAxisd(w.norm(), w.normalized()).matrix();
  X.translation() = xi.tail<3>();
  return X;
}

namespace {

// The x-y extent and z range of a solid's shapes in its own frame.
bool SolidBounds(const model::Solid& solid, Eigen::Vector3d* lo, Eigen::Vector3d* hi) {
  *lo = Eigen::Vector3d::Constant(std::numeric_limits<double>::infinity());
  *hi = -*lo;
  for (const model::PlacedShape& s : solid.shapes) {
    auto mesh = model::Tessellate(s.shape, 16);
    if (!mesh.ok()) continue;
    for (const Eigen::Vector3f& v : mesh->vertices) {
      const Eigen::Vector3d p = s.X_parent_shape * v.cast<double>();
      *lo = lo->cwiseMin(p);
      *hi = hi->cwiseMax(p);
    }
  }
  return (*hi - *lo).allFinite();
}

bool OverFixture(const model::CellDescription& cell, const Eigen::Vector3d& p_W) {
  const model::Solid* plate = cell.FindSolid(cell.fixture.solid);
  Eigen::Vector3d lo, hi;
  if (plate == nullptr || !SolidBounds(*plate, &lo, &hi)) return false;
  const Eigen::Vector3d p = plate->X_W_solid.inverse() * p_W;
  return p.x() >= lo.x() && p.x() <= hi.x() && p.y() >= lo.y() && p.y() <= hi.y() &&
         p.z() >= lo.z() && p.z() <= hi.z() + 0.05;
}

}  // namespace

std::vector<int> FixtureFiducialIds(const model::CellDescription& cell) {
  std::vector<int> ids;
  for (const model::Fiducial& f : cell.fiducials) {
    if (OverFixture(cell, f.X_W_tag.translation())) ids.push_back(f.id);
  }
  return ids;
}

std::vector<int> BinFiducialIds(const model::CellDescription& cell) {
  constexpr double kRadius = 0.5;  // m, horizontally from the bin frame's origin
  std::vector<int> ids;
  const Eigen::Vector2d bin = cell.bin.X_W_bin.translation().head<2>();
  const Eigen::Vector2d fixture = cell.fixture.X_W_fixture.translation().head<2>();
  for (const model::Fiducial& f : cell.fiducials) {
    const Eigen::Vector2d p = f.X_W_tag.translation().head<2>();
    if (OverFixture(cell, f.X_W_tag.translation())) continue;
    if ((p - bin).norm() <= kRadius && (p - bin).norm() < (p - fixture).norm()) {
      ids.push_back(f.id);
    }
  }
  return ids;
}

}  // namespace internal

namespace {

using internal::TargetMeasurement;

absl::Status ValidatePose(const Eigen::Isometry3d& X, const char* field) {
  if (!X.matrix().allFinite()) {
    return absl::InvalidArgumentError(absl::StrCat(field, " is not finite"));
  }
  const Eigen::Matrix3d R = X.linear();
  if (!((R.transpose() * R - Eigen::Matrix3d::Identity()).norm() < 1e-6) ||
      !(R.determinant() > 0.0)) {
    return absl::InvalidArgumentError(absl::StrCat(field, " rotation is not orthonormal"));
  }
  return absl::OkStatus();
}

absl::Status ValidateRequest(const LocalizationRequest& r) {
  const Intrinsics& k = r.intrinsics;
  if (!(std::isfinite(k.fx) && std::isfinite(k.fy) && std::isfinite(k.cx) && std::isfinite(k.cy) &&
        k.fx > 0.0 && k.fy > 0.0)) {
    return absl::InvalidArgumentError(absl::StrCat("intrinsics fx, fy, cx, cy = ", k.fx, ", ", k.fy,
                                                   ", ", k.cx, ", ", k.cy,
                                                   " (need finite, positive focal lengths)"));
  }
  if (!k.distortion.empty() && k.distortion.size() != 5) {
    return absl::InvalidArgumentError(absl::StrCat(
        "intrinsics distortion has ", k.distortion.size(), " coefficients (need 0 or 5)"));
  }
  for (double d : k.distortion) {
    if (!std::isfinite(d)) return absl::InvalidArgumentError("intrinsics distortion not finite");
  }
  if (r.image.width != k.width || r.image.height != k.height || k.width <= 0 || k.height <= 0) {
    return absl::InvalidArgumentError(absl::StrCat("image.width x image.height = ", r.image.width,
                                                   "x", r.image.height, " differs from intrinsics ",
                                                   k.width, "x", k.height));
  }
  const size_t n = static_cast<size_t>(k.width) * k.height;
  if (!r.image.depth.empty() && r.image.depth.size() != n) {
    return absl::InvalidArgumentError(absl::StrCat("image.depth has ", r.image.depth.size(),
                                                   " values for ", k.width, "x", k.height));
  }
  if (!r.image.rgb.empty() && r.image.rgb.size() != 3 * n) {
    return absl::InvalidArgumentError(absl::StrCat("image.rgb has ", r.image.rgb.size(),
                                                   " bytes for ", k.width, "x", k.height, " RGB"));
  }
  if (r.image.rgb.empty() && r.image.depth.empty()) {
    return absl::InvalidArgumentError("image has neither image.rgb nor image.depth");
  }
  CELL_RETURN_IF_ERROR(ValidatePose(r.X_BC, "X_BC"));
  CELL_RETURN_IF_ERROR(ValidatePose(r.X_W_base_prior, "X_W_base_prior"));
  if (!(std::isfinite(r.depth_min) && std::isfinite(r.depth_max) && r.depth_min >= 0.0f &&
        r.depth_min < r.depth_max)) {
    return absl::InvalidArgumentError(
        absl::StrCat("depth_min, depth_max = ", r.depth_min, ", ", r.depth_max));
  }
  if (r.method == LocalizationMethod::kFiducials && r.image.rgb.empty()) {
    return absl::InvalidArgumentError("image.rgb is empty: the fiducial method needs colour");
  }
  if (r.method == LocalizationMethod::kGeometry && r.image.depth.empty()) {
    return absl::InvalidArgumentError("image.depth is empty: the geometry method needs depth");
  }
  return absl::OkStatus();
}

const char* MethodName(LocalizationMethod m) {
  switch (m) {
    case LocalizationMethod::kFiducials:
      return "fiducials";
    case LocalizationMethod::kGeometry:
      return "geometry";
    default:
      return "auto";
  }
}

}  // namespace

Localizer::Localizer(const model::CellDescription& cell, LocalizerConfig config)
    : cell_(cell), config_(config) {}

absl::StatusOr<std::vector<int>> Localizer::TargetFiducials(const std::string& target) const {
  if (target == "fixture" || target == "cnc" || target == cell_.fixture.solid) {
    return internal::FixtureFiducialIds(cell_);
  }
  if (target == "bin" || target == cell_.bin.solid) return internal::BinFiducialIds(cell_);
  return absl::NotFoundError(absl::StrCat("no localization target '", target, "' (known: fixture, ",
                                          cell_.fixture.solid, ", bin, cnc)"));
}

namespace {

// Measures `target` ("fixture" or "bin") with the request's method.
absl::StatusOr<TargetMeasurement> Measure(const LocalizationRequest& request,
                                          const model::CellDescription& cell,
                                          const LocalizerConfig& config, bool fixture,
                                          const std::vector<int>& ids, LocalizationMethod* used) {
  const Eigen::Isometry3d X_W_target = fixture ? cell.fixture.X_W_fixture : cell.bin.X_W_bin;
  TargetMeasurement fiducial;
  const bool try_fiducials =
      request.method == LocalizationMethod::kFiducials ||
      (request.method == LocalizationMethod::kAuto && !request.image.rgb.empty());
  if (try_fiducials) {
    std::vector<model::Fiducial> tags;
    for (const model::Fiducial& f : cell.fiducials) {
      if (std::find(ids.begin(), ids.end(), f.id) != ids.end()) tags.push_back(f);
    }
    CELL_ASSIGN_OR_RETURN(fiducial, internal::MeasureFiducials(request, tags, X_W_target, config));
    *used = LocalizationMethod::kFiducials;
    if (fiducial.seen || request.method == LocalizationMethod::kFiducials) return fiducial;
    if (request.image.depth.empty()) return fiducial;
  }
  *used = LocalizationMethod::kGeometry;
  absl::StatusOr<TargetMeasurement> geometry =
      fixture ? internal::MeasureFixtureGeometry(request, cell, config)
              : internal::MeasureBinGeometry(request, cell, config);
  if (geometry.ok() && !geometry->seen && try_fiducials) {
    geometry->message =
        absl::StrCat("fiducials: ", fiducial.message, "; geometry: ", geometry->message);
  }
  return geometry;
}

}  // namespace

absl::StatusOr<LocalizationResult> Localizer::LocateFixture(const LocalizationRequest& request,
                                                            const std::string& fixture_id) const {
  if (fixture_id != "fixture" && fixture_id != cell_.fixture.solid) {
    return absl::NotFoundError(absl::StrCat("fixture_id '", fixture_id, "' is not the cell's ",
                                            "fixture (\"fixture\" or \"", cell_.fixture.solid,
                                            "\")"));
  }
  CELL_RETURN_IF_ERROR(ValidateRequest(request));
  LocalizationMethod used = request.method;
  CELL_ASSIGN_OR_RETURN(
      const TargetMeasurement m,
      Measure(request, cell_, config_, true, internal::FixtureFiducialIds(cell_), &used));
  // Relative to the station nearest to the prior.
  const model::Station* nearest = nullptr;
  for (const model::Station& s : cell_.stations) {
    if (nearest == nullptr ||
        (s.X_W_base.translation() - request.X_W_base_prior.translation()).norm() <
            (nearest->X_W_base.translation() - request.X_W_base_prior.translation()).norm()) {
      nearest = &s;
    }
  }
  LocalizationResult r;
  r.quality.method = used;
  if (!m.seen) {
    r.outcome = LocalizationOutcome::kNotVisible;
    r.message = m.message;
    return r;
  }
  r.X_B_target = m.X_B_target;
  r.X_W_base = cell_.fixture.X_W_fixture * m.X_B_target.inverse();
  r.correction = request.X_W_base_prior.inverse() * r.X_W_base;
  r.X_station_base = nearest != nullptr ? nearest->X_W_base.inverse() * r.X_W_base : r.X_W_base;
  r.quality.residual = m.residual;
  r.quality.position_stddev = m.position_stddev;
  r.quality.rotation_stddev = m.rotation_stddev;
  r.quality.fiducial_ids = m.fiducial_ids;
  const bool low =
      !(m.residual <= config_.max_residual) || !(m.position_stddev <= config_.max_position_stddev);
  r.outcome = low ? LocalizationOutcome::kLowConfidence : LocalizationOutcome::kOk;
  r.message = absl::StrCat(
      MethodName(used), ": ", m.message, "; base offset ",
      absl::StrCat(r.correction.translation().x() * 1e3, ", ", r.correction.translation().y() * 1e3,
                   ", ", r.correction.translation().z() * 1e3),
      " mm from the prior", low ? " (low confidence: residual or stddev above the limits)" : "");
  return r;
}

absl::StatusOr<LocalizationResult> Localizer::LocateStation(const LocalizationRequest& request,
                                                            const std::string& station_id) const {
  const model::Station* station = cell_.FindStation(station_id);
  if (station == nullptr) {
    std::vector<std::string> names;
    for (const model::Station& s : cell_.stations) names.push_back(s.name);
    return absl::NotFoundError(absl::StrCat("station_id '", station_id, "' is not a station (",
                                            absl::StrJoin(names, ", "), ")"));
  }
  LocalizationResult r;
  if (station_id != "bin") {
    // Every other station is located from the fixture (the cnc station faces it).
    CELL_ASSIGN_OR_RETURN(r, LocateFixture(request, "fixture"));
    if (r.outcome != LocalizationOutcome::kNotVisible) {
      r.X_station_base = station->X_W_base.inverse() * r.X_W_base;
    }
    return r;
  }
  CELL_RETURN_IF_ERROR(ValidateRequest(request));
  LocalizationMethod used = request.method;
  CELL_ASSIGN_OR_RETURN(const TargetMeasurement m, Measure(request, cell_, config_, false,
                                                           internal::BinFiducialIds(cell_), &used));
  r.quality.method = used;
  if (!m.seen) {
    r.outcome = LocalizationOutcome::kNotVisible;
    r.message = m.message;
    return r;
  }
  r.X_B_target = m.X_B_target;
  r.X_W_base = cell_.bin.X_W_bin * m.X_B_target.inverse();
  r.correction = request.X_W_base_prior.inverse() * r.X_W_base;
  r.X_station_base = station->X_W_base.inverse() * r.X_W_base;
  r.quality.residual = m.residual;
  r.quality.position_stddev = m.position_stddev;
  r.quality.rotation_stddev = m.rotation_stddev;
  r.quality.fiducial_ids = m.fiducial_ids;
  const bool low =
      !(m.residual <= config_.max_residual) || !(m.position_stddev <= config_.max_position_stddev);
  r.outcome = low ? LocalizationOutcome::kLowConfidence : LocalizationOutcome::kOk;
  r.message = absl::StrCat(MethodName(used), ": ", m.message,
                           low ? " (low confidence: residual or stddev above the limits)" : "");
  return r;
}

}  // namespace cell::perception
