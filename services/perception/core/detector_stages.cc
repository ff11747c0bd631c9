// Stages of Detector::Detect: request checks, de-duplication, ranking (detector_internal.h).
#include <algorithm>
#include <cmath>
#include <optional>

#include "Eigen/Eigenvalues"
#include "Eigen/LU"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "services/perception/core/detector_internal.h"

namespace cell::perception::internal {

absl::Status CheckRequest(const DetectRequest& r) {
  const RgbdImage& im = r.image;
  const Intrinsics& K = r.intrinsics;
  if (im.width <= 0 || im.height <= 0) {
    return absl::InvalidArgumentError(
        absl::StrCat("frame.depth: size ", im.width, "x", im.height, " is empty"));
  }
  if (K.width != im.width || K.height != im.height) {
    return absl::InvalidArgumentError(absl::StrCat("intrinsics: size ", K.width, "x", K.height,
                                                   " differs from the depth image's ", im.width,
                                                   "x", im.height));
  }
  for (const auto& [name, value] : {std::pair{"fx", K.fx}, {"fy", K.fy}}) {
    if (!std::isfinite(value) || value <= 0.0) {
      return absl::InvalidArgumentError(
          absl::StrCat("intrinsics.", name, ": ", value, " must be finite and positive"));
    }
  }
  if (!std::isfinite(K.cx) || !std::isfinite(K.cy)) {
    return absl::InvalidArgumentError("intrinsics.cx/cy: must be finite");
  }
  if (!K.distortion.empty() && K.distortion.size() != 5) {
    return absl::InvalidArgumentError(
        absl::StrCat("intrinsics.distortion_coeffs: ", K.distortion.size(),
                     " coefficients, Brown-Conrady takes 5"));
  }
  for (double d : K.distortion) {
    if (!std::isfinite(d)) {
      return absl::InvalidArgumentError("intrinsics.distortion_coeffs: not finite");
    }
  }
  const size_t n = static_cast<size_t>(im.width) * im.height;
  if (im.depth.size() != n) {
    return absl::InvalidArgumentError(absl::StrCat("frame.depth.data: ", im.depth.size(),
                                                   " pixels for a ", im.width, "x", im.height,
                                                   " image"));
  }
  if (!im.rgb.empty() && im.rgb.size() != 3 * n) {
    return absl::InvalidArgumentError(absl::StrCat("frame.color.data: ", im.rgb.size(),
                                                   " bytes for a ", im.width, "x", im.height,
                                                   " RGB image"));
  }
  bool any = false;
  for (float d : im.depth) {
    if (std::isfinite(d) && d > 0.0f) {
      any = true;
      break;
    }
  }
  if (!any) return absl::InvalidArgumentError("frame.depth.data: every pixel is a hole");
  if (!r.X_BC.matrix().allFinite()) {
    return absl::InvalidArgumentError("x_base_camera: not finite");
  }
  if (!(r.depth_min >= 0.0f) || !(r.depth_max > r.depth_min)) {
    return absl::InvalidArgumentError(absl::StrCat("frame.depth_min/depth_max: [", r.depth_min,
                                                   ", ", r.depth_max, "] is not a range"));
  }
  if (r.part_types.empty()) return absl::InvalidArgumentError("part_types: empty");
  if (r.bin.has_value() && !(r.bin->inner_size.minCoeff() > 0.0)) {
    return absl::InvalidArgumentError("roi.bin.inner_size: every extent must be positive");
  }
  if (r.X_B_box.has_value() && !(r.box_size.minCoeff() > 0.0)) {
    return absl::InvalidArgumentError("roi.box.size: every extent must be positive");
  }
  if (!(r.min_score >= 0.0 && r.min_score <= 1.0)) {
    return absl::InvalidArgumentError(
        absl::StrCat("options.min_score: ", r.min_score, " outside [0, 1]"));
  }
  if (r.max_instances < 0) {
    return absl::InvalidArgumentError(
        absl::StrCat("options.max_instances: ", r.max_instances, " is negative"));
  }
  if (!(r.scene_voxel >= 0.0f)) {
    return absl::InvalidArgumentError(
        absl::StrCat("options.scene_voxel_size: ", r.scene_voxel, " is negative"));
  }
  return absl::OkStatus();
}

std::vector<Candidate> Deduplicate(std::vector<Candidate> candidates) {
  // Best first: most explained points, then the lower ICP residual.
  std::stable_sort(candidates.begin(), candidates.end(),
                   [](const Candidate& a, const Candidate& b) {
                     if (a.verification.explained != b.verification.explained) {
                       return a.verification.explained > b.verification.explained;
                     }
                     return a.icp.rmse < b.icp.rmse;
                   });
  std::vector<Candidate> kept;
  for (Candidate& c : candidates) {
    if (c.verification.explained == 0) continue;
    bool duplicate = false;
    for (const Candidate& k : kept) {
      const double near = std::max(c.model->diameter, k.model->diameter) / 3.0;
      if ((k.centroid_B - c.centroid_B).norm() < near) {
        duplicate = true;
        break;
      }
    }
    if (!duplicate) kept.push_back(std::move(c));
  }
  return kept;
}

namespace {

// Position and rotation standard deviations from the ICP information matrix (rotation first):
// covariance = rmse² · (JᵀJ)⁻¹.
// The ICP twist (ω, v) moves points about the scene origin; the part's own position is its
// centroid c, which moves by v + ω × c.
void Uncertainty(const IcpResult& icp, const Eigen::Vector3d& c, double* pos, double* rot) {
  *pos = *rot = 1.0;
  Eigen::FullPivLU<Eigen::Matrix<double, 6, 6>> lu(icp.information);
  if (!lu.isInvertible() || icp.inliers < 6) return;
  const double sigma2 = std::max(icp.rmse * icp.rmse, 1e-8);
  const Eigen::Matrix<double, 6, 6> cov = sigma2 * lu.inverse();
  Eigen::Matrix<double, 3, 6> M;
  M.leftCols<3>() << 0, c.z(), -c.y(), -c.z(), 0, c.x(), c.y(), -c.x(), 0;  // -[c]x
  M.rightCols<3>().setIdentity();
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> er(cov.topLeftCorner<3, 3>());
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> et(M * cov * M.transpose());
  *rot = std::sqrt(std::max(0.0, er.eigenvalues().maxCoeff()));
  *pos = std::sqrt(std::max(0.0, et.eigenvalues().maxCoeff()));
}

// How well the camera sees the side of an annotated grasp: the largest cosine between a grasp
// approach and the viewing ray; 1 when the part has no annotations.
double GraspSideFacing(const PartModel& m, const Eigen::Isometry3d& X_BP,
                       const Eigen::Vector3d& view_B) {
  if (m.grasp_approaches_P.empty()) return 1.0;
  double best = -1.0;
  for (const Eigen::Vector3d& a : m.grasp_approaches_P) {
    best = std::max(best, (X_BP.linear() * a).dot(view_B));
  }
  return best;
}

// Fraction of the model's points (seen or hidden) whose projection falls outside the image
// shrunk by `margin_px`, or behind the camera.
double OutOfView(const PartModel& m, const Eigen::Isometry3d& X_BP, const DetectRequest& r,
                 double margin_px) {
  if (m.points.empty()) return 0.0;
  const Eigen::Isometry3d X_CP = r.X_BC.inverse() * X_BP;
  const double w = r.intrinsics.width, h = r.intrinsics.height;
  size_t out = 0;
  for (const Eigen::Vector3f& p : m.points.points) {
    const std::optional<Eigen::Vector2d> px =
        ProjectToPixel(r.intrinsics, X_CP * p.cast<double>(), 1e-3);
    out += !px.has_value() || px->x() < margin_px || px->y() < margin_px ||
           px->x() > w - 1 - margin_px || px->y() > h - 1 - margin_px;
  }
  return static_cast<double>(out) / static_cast<double>(m.points.size());
}

}  // namespace

std::vector<Instance> Rank(const std::vector<Candidate>& candidates, const DetectRequest& request,
                           const DetectorConfig& config, const Eigen::Isometry3d* X_B_bin) {
  const double min_score = request.min_score > 0.0 ? request.min_score : config.min_score;
  constexpr double kGraspSideMinCos = 0.3;  // approach within ~73° of the viewing ray
  std::vector<Instance> all;
  std::vector<double> height;
  for (const Candidate& c : candidates) {
    Instance in;
    const Verification& v = c.verification;
    in.part_type = c.model->part_type;
    in.X_BP = c.icp.X_SP;
    in.score = v.score;
    in.visibility = v.visibility;
    in.fit_rmse = c.icp.rmse;
    in.inlier_points = v.explained;
    in.free_space_violation = v.free_space_violation;
    in.estimator = c.model->estimator_kind;
    Uncertainty(c.icp, c.centroid_B, &in.position_stddev, &in.rotation_stddev);
    const Eigen::Vector3d view_B = (c.centroid_B - request.X_BC.translation()).normalized();
    if (X_B_bin != nullptr) {
      const Eigen::Vector3d p_bin = X_B_bin->inverse() * c.centroid_B;
      in.height_above_bin_floor = (X_B_bin->inverse() * in.X_BP).translation().z();
      height.push_back(p_bin.z());
    } else {
      height.push_back(-(c.centroid_B - request.X_BC.translation()).norm());
    }
    const double facing = GraspSideFacing(*c.model, in.X_BP, view_B);
    // max_out_of_view 1 (the default) never rejects: the projection of every model point is
    // skipped then.
    const double out_of_view = config.max_out_of_view < 1.0
                                   ? OutOfView(*c.model, in.X_BP, request, config.view_margin_px)
                                   : 0.0;
    const double covered = v.facing > 0 ? static_cast<double>(v.occluded) / v.facing : 1.0;
    if (v.score < min_score) {
      in.rejection = Rejection::kLowScore;
      in.rejection_detail = absl::StrFormat("score %.2f < %.2f", v.score, min_score);
    } else if (v.free_space_violation > config.max_free_space_violation) {
      in.rejection = Rejection::kFreeSpaceViolation;
      in.rejection_detail =
          absl::StrFormat("free-space violation %.2f > %.2f", v.free_space_violation,
                          config.max_free_space_violation);
    } else if (v.visibility < config.min_visibility) {
      in.rejection = Rejection::kOccluded;
      in.rejection_detail =
          absl::StrFormat("visibility %.2f < %.2f", v.visibility, config.min_visibility);
    } else if (covered > config.max_covered) {
      in.rejection = Rejection::kCovered;
      in.rejection_detail =
          absl::StrFormat("%.0f %% of the visible side lies under other parts", 100.0 * covered);
    } else if (in.position_stddev > config.max_position_stddev ||
               in.rotation_stddev > config.max_rotation_stddev) {
      in.rejection = Rejection::kUncertainPose;
      in.rejection_detail =
          absl::StrFormat("position σ %.1f mm, rotation σ %.2f°", 1e3 * in.position_stddev,
                          in.rotation_stddev * 180.0 / M_PI);
    } else if (out_of_view > config.max_out_of_view) {
      in.rejection = Rejection::kOutOfView;
      in.rejection_detail =
          absl::StrFormat("%.0f %% of the part lies beyond the image border (less %.0f px)",
                          100.0 * out_of_view, config.view_margin_px);
    } else if (facing < kGraspSideMinCos) {
      in.rejection = Rejection::kGraspSideHidden;
      in.rejection_detail = "no annotated grasp side faces the camera";
    }
    in.pickability = config.weight_visibility * v.visibility + config.weight_score * v.score +
                     config.weight_grasp_side * std::clamp(facing, 0.0, 1.0);
    all.push_back(std::move(in));
  }
  // On top: the height in the pile among the candidates, scaled to [0, 1].
  if (!height.empty()) {
    const auto [lo, hi] = std::minmax_element(height.begin(), height.end());
    for (size_t i = 0; i < all.size(); ++i) {
      const double top = *hi - *lo > 1e-6 ? (height[i] - *lo) / (*hi - *lo) : 1.0;
      all[i].pickability += config.weight_on_top * top;
    }
  }
  std::vector<Instance> pickable, rejected;
  for (Instance& in : all) (in.rejection == Rejection::kNone ? pickable : rejected).push_back(in);
  auto by_pickability = [](const Instance& a, const Instance& b) {
    return a.pickability > b.pickability;
  };
  std::stable_sort(pickable.begin(), pickable.end(), by_pickability);
  std::stable_sort(rejected.begin(), rejected.end(), by_pickability);
  const int limit = request.max_instances > 0 ? request.max_instances : config.max_instances;
  if (static_cast<int>(pickable.size()) > limit) pickable.resize(limit);
  for (size_t i = 0; i < pickable.size(); ++i) pickable[i].rank = static_cast<int>(i + 1);
  for (Instance& in : rejected) pickable.push_back(std::move(in));
  return pickable;
}

}  // namespace cell::perception::internal
