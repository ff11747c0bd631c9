// The fiducial method: AprilTag 3 (tag36h11) detection on the grey image, corners refined with
// cv::cornerSubPix, one PnP over every visible tag of the target (IPPE per tag for the start,
// then Levenberg-Marquardt over all corners), stddevs from the reprojection Jacobian.
#include <apriltag/apriltag.h>
#include <apriltag/tag36h11.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <memory>
#include <opencv2/calib3d.hpp>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_join.h"
#include "services/perception/core/localization_internal.h"

namespace cell::perception::internal {
namespace {

struct TagCorners {
  int id = 0;
  std::vector<cv::Point2f> px;        // AprilTag's p[0..3]
  std::vector<cv::Point3d> p_tag;     // the same corners in the tag frame T
  std::vector<cv::Point3d> p_target;  // and in the target frame
};

// AprilTag's corners p[0..3] are its ideal tag's (-1, 1), (1, 1), (1, -1), (-1, -1), y down the
// tag image; the cell's tag frame T has z out of the face and the image's y along -y_T (the
// rendered and printed tags read unmirrored from the front), so in T they are:
std::vector<cv::Point3d> CornersInTag(double size) {
  const double h = size / 2;
  return {{-h, -h, 0}, {h, -h, 0}, {h, h, 0}, {-h, h, 0}};
}

struct Detector {
  apriltag_family_t* family = tag36h11_create();
  apriltag_detector_t* detector = apriltag_detector_create();
  Detector() {
    apriltag_detector_add_family_bits(detector, family, 2);
    detector->quad_decimate = 1.0f;  // full resolution: corner accuracy over speed
    detector->quad_sigma = 0.0f;
    detector->refine_edges = true;
    detector->nthreads = 1;
  }
  ~Detector() {
    apriltag_detector_destroy(detector);
    tag36h11_destroy(family);
  }
};

cv::Mat CameraMatrix(const Intrinsics& k) {
  return (cv::Mat_<double>(3, 3) << k.fx, 0, k.cx, 0, k.fy, k.cy, 0, 0, 1);
}

cv::Mat Distortion(const Intrinsics& k) {
  cv::Mat d = cv::Mat::zeros(1, 5, CV_64F);
  for (size_t i = 0; i < k.distortion.size() && i < 5; ++i) d.at<double>(i) = k.distortion[i];
  return d;
}

Eigen::Isometry3d ToPose(const cv::Mat& rvec, const cv::Mat& tvec) {
  cv::Mat R;
  cv::Rodrigues(rvec, R);
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) X.linear()(r, c) = R.at<double>(r, c);
    X.translation()[r] = tvec.at<double>(r);
  }
  return X;
}

void ToVectors(const Eigen::Isometry3d& X, cv::Mat* rvec, cv::Mat* tvec) {
  cv::Mat R(3, 3, CV_64F);
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) R.at<double>(r, c) = X.linear()(r, c);
  }
  cv::Rodrigues(R, *rvec);
  *tvec = (cv::Mat_<double>(3, 1) << X.translation().x(), X.translation().y(), X.translation().z());
}

// Reprojections of `points` (target frame) through the camera at X_C_target.
std::vector<cv::Point2d> Project(const std::vector<cv::Point3d>& points,
                                 const Eigen::Isometry3d& X_C_target, const cv::Mat& K,
                                 const cv::Mat& dist) {
  cv::Mat rvec, tvec;
  ToVectors(X_C_target, &rvec, &tvec);
  std::vector<cv::Point2d> out;
  cv::projectPoints(points, rvec, tvec, K, dist, out);
  return out;
}

double SquaredError(const std::vector<cv::Point3d>& points, const std::vector<cv::Point2d>& px,
                    const Eigen::Isometry3d& X_C_target, const cv::Mat& K, const cv::Mat& dist) {
  const std::vector<cv::Point2d> p = Project(points, X_C_target, K, dist);
  double sum = 0.0;
  for (size_t i = 0; i < p.size(); ++i) {
    const cv::Point2d e = p[i] - px[i];
    sum += e.dot(e);
  }
  return sum;
}

// The X-junctions of tag `id`'s cell grid (vertices where the diagonal cells share a colour and
// the neighbours differ: saddle points, where cornerSubPix is unbiased, unlike at the L-shaped
// outer corners), in T. Layout as the detector decodes it (see sim/core/render/fiducial.cc).
std::vector<cv::Point3d> Junctions(const apriltag_family_t& fam, int id, double size) {
  const int n = fam.total_width, start = (fam.total_width - fam.width_at_border) / 2;
  std::vector<uint8_t> black(static_cast<size_t>(n) * n, 0);
  for (int r = start; r < start + fam.width_at_border; ++r) {
    for (int c = start; c < start + fam.width_at_border; ++c) black[r * n + c] = 1;
  }
  for (uint32_t i = 0; i < fam.nbits; ++i) {
    if (fam.codes[id] & (uint64_t{1} << (fam.nbits - i - 1))) {
      black[(fam.bit_y[i] + start) * n + fam.bit_x[i] + start] = 0;
    }
  }
  const double cell = size / fam.width_at_border;
  std::vector<cv::Point3d> out;
  for (int r = 1; r < n; ++r) {
    for (int c = 1; c < n; ++c) {
      const uint8_t tl = black[(r - 1) * n + c - 1], tr = black[(r - 1) * n + c];
      const uint8_t bl = black[r * n + c - 1], br = black[r * n + c];
      if (tl == br && tr == bl && tl != tr) {
        out.emplace_back((c - 0.5 * n) * cell, -(r - 0.5 * n) * cell, 0.0);
      }
    }
  }
  return out;
}

// Sub-pixel X-junctions of a tag seen at X_C_tag: projected, refined by cornerSubPix in a window
// inside the four cells around each; kept when the refinement stays within a third of a cell.
void AddJunctions(const cv::Mat& grey, const std::vector<cv::Point3d>& junctions_T,
                  const Eigen::Isometry3d& X_C_tag, const Eigen::Isometry3d& X_target_tag,
                  double cell_px, const cv::Mat& K, const cv::Mat& dist,
                  std::vector<cv::Point3d>* object, std::vector<cv::Point2d>* pixels) {
  if (junctions_T.empty() || cell_px < 4.0) return;  // too small to refine safely
  const std::vector<cv::Point2d> predicted = Project(junctions_T, X_C_tag, K, dist);
  std::vector<cv::Point2f> refined(predicted.begin(), predicted.end());
  const int half = std::clamp(static_cast<int>(0.45 * cell_px), 2, 8);
  for (const cv::Point2f& p : refined) {
    if (p.x < half + 1 || p.y < half + 1 || p.x > grey.cols - half - 2 ||
        p.y > grey.rows - half - 2) {
      return;
    }
  }
  cv::cornerSubPix(grey, refined, cv::Size(half, half), cv::Size(-1, -1),
                   cv::TermCriteria(cv::TermCriteria::EPS + cv::TermCriteria::COUNT, 40, 0.001));
  for (size_t i = 0; i < refined.size(); ++i) {
    if (cv::norm(cv::Point2d(refined[i]) - predicted[i]) > cell_px / 3) continue;
    const Eigen::Vector3d q =
        X_target_tag * Eigen::Vector3d(junctions_T[i].x, junctions_T[i].y, junctions_T[i].z);
    object->emplace_back(q.x(), q.y(), q.z());
    pixels->emplace_back(refined[i].x, refined[i].y);
  }
}

}  // namespace

absl::StatusOr<TargetMeasurement> MeasureFiducials(const LocalizationRequest& request,
                                                   const std::vector<model::Fiducial>& tags,
                                                   const Eigen::Isometry3d& X_W_target,
                                                   const LocalizerConfig& config) {
  TargetMeasurement m;
  const RgbdImage& image = request.image;
  const int w = image.width, h = image.height;
  std::map<int, const model::Fiducial*> wanted;
  for (const model::Fiducial& f : tags) {
    if (f.family == "tag36h11") wanted[f.id] = &f;
  }
  try {
    cv::Mat rgb(h, w, CV_8UC3, const_cast<uint8_t*>(image.rgb.data()));
    cv::Mat grey;
    cv::cvtColor(rgb, grey, cv::COLOR_RGB2GRAY);
    image_u8_t im{w, h, static_cast<int32_t>(grey.step[0]), grey.data};
    const Detector detector;
    zarray_t* found = apriltag_detector_detect(detector.detector, &im);
    std::vector<TagCorners> seen;
    std::vector<int> others;
    for (int i = 0; i < zarray_size(found); ++i) {
      apriltag_detection_t* d = nullptr;
      zarray_get(found, i, &d);
      auto it = wanted.find(d->id);
      if (it == wanted.end() || d->hamming > config.max_hamming) {
        others.push_back(d->id);
        continue;
      }
      TagCorners t;
      t.id = d->id;
      // AprilTag's pixel coordinates put the top-left pixel's corner at (0, 0); ours (OpenCV's)
      // its centre.
      for (int k = 0; k < 4; ++k) {
        t.px.emplace_back(static_cast<float>(d->p[k][0] - 0.5),
                          static_cast<float>(d->p[k][1] - 0.5));
      }
      t.p_tag = CornersInTag(it->second->size);
      const Eigen::Isometry3d X_target_tag = X_W_target.inverse() * it->second->X_W_tag;
      for (const cv::Point3d& p : t.p_tag) {
        const Eigen::Vector3d q = X_target_tag * Eigen::Vector3d(p.x, p.y, p.z);
        t.p_target.emplace_back(q.x(), q.y(), q.z());
      }
      seen.push_back(std::move(t));
    }
    apriltag_detections_destroy(found);
    std::sort(seen.begin(), seen.end(),
              [](const TagCorners& a, const TagCorners& b) { return a.id < b.id; });
    for (size_t i = 1; i < seen.size(); ++i) {
      if (seen[i].id == seen[i - 1].id) {
        m.message = absl::StrCat("tag ", seen[i].id, " decoded twice; ambiguous");
        return m;
      }
    }
    m.tags_decoded = static_cast<int>(seen.size());
    std::vector<int> wanted_ids;
    for (const auto& [id, f] : wanted) wanted_ids.push_back(id);
    if (m.tags_decoded < std::max(1, config.min_fiducials)) {
      m.message =
          absl::StrCat(m.tags_decoded, " of the target's tags [", absl::StrJoin(wanted_ids, ", "),
                       "] decoded (need ", std::max(1, config.min_fiducials), ")",
                       others.empty() ? "" : "; other tags seen: ", absl::StrJoin(others, ", "));
      return m;
    }
    const cv::Mat K = CameraMatrix(request.intrinsics), dist = Distortion(request.intrinsics);
    // The outer corners keep the detector's values (fitted to the whole edges); the X-junctions
    // inside the tags are refined with cornerSubPix and added.
    std::vector<cv::Point3d> object;
    std::vector<cv::Point2d> pixels;
    for (TagCorners& t : seen) {
      object.insert(object.end(), t.p_target.begin(), t.p_target.end());
      for (const cv::Point2f& p : t.px) pixels.emplace_back(p.x, p.y);
      m.fiducial_ids.push_back(t.id);
    }
    const int outer = static_cast<int>(object.size());
    // Start: each tag's IPPE solutions (two for a plane), the one that best explains all corners.
    Eigen::Isometry3d best = Eigen::Isometry3d::Identity();
    double best_error = std::numeric_limits<double>::infinity();
    std::vector<std::pair<Eigen::Isometry3d, double>> tag_poses;  // X_C_tag, cell edge in px
    for (const TagCorners& t : seen) {
      std::vector<cv::Mat> rvecs, tvecs;
      std::vector<cv::Point2d> tag_px(t.px.begin(), t.px.end());
      cv::solvePnPGeneric(t.p_tag, tag_px, K, dist, rvecs, tvecs, false, cv::SOLVEPNP_IPPE);
      const Eigen::Isometry3d X_tag_target =
          (X_W_target.inverse() * wanted.at(t.id)->X_W_tag).inverse();
      Eigen::Isometry3d own = Eigen::Isometry3d::Identity();
      double own_error = std::numeric_limits<double>::infinity();
      for (size_t s = 0; s < rvecs.size(); ++s) {
        const Eigen::Isometry3d X_C_tag = ToPose(rvecs[s], tvecs[s]);
        const double e_own = SquaredError(t.p_tag, tag_px, X_C_tag, K, dist);
        if (e_own < own_error) {
          own_error = e_own;
          own = X_C_tag;
        }
        const Eigen::Isometry3d X_C_target = X_C_tag * X_tag_target;
        if (!(X_C_target.translation().z() > 0.0)) continue;
        const double e = SquaredError(object, pixels, X_C_target, K, dist);
        if (e < best_error) {
          best_error = e;
          best = X_C_target;
        }
      }
      double edge = 1e9;
      for (int i = 0; i < 4; ++i) edge = std::min(edge, cv::norm(t.px[i] - t.px[(i + 1) % 4]));
      tag_poses.emplace_back(std::isfinite(own_error) ? own : best,
                             edge / detector.family->width_at_border);
    }
    if (config.refine_corners && std::isfinite(best_error)) {
      for (size_t i = 0; i < seen.size(); ++i) {
        const model::Fiducial& f = *wanted.at(seen[i].id);
        AddJunctions(grey, Junctions(*detector.family, f.id, f.size), tag_poses[i].first,
                     X_W_target.inverse() * f.X_W_tag, tag_poses[i].second, K, dist, &object,
                     &pixels);
      }
      best_error = SquaredError(object, pixels, best, K, dist);
    }
    if (!std::isfinite(best_error)) {
      m.message = "PnP found no pose in front of the camera";
      return m;
    }
    cv::Mat rvec, tvec;
    ToVectors(best, &rvec, &tvec);
    cv::solvePnP(object, pixels, K, dist, rvec, tvec, true, cv::SOLVEPNP_ITERATIVE);
    Eigen::Isometry3d X_C_target = ToPose(rvec, tvec);
    if (!(SquaredError(object, pixels, X_C_target, K, dist) <= best_error)) X_C_target = best;
    // Then Gauss-Newton on X_B_target along the allowed twists at the base's origin
    // (X_C_target(ξ) = X_CB · exp(ξ) · X_B_target), upright: the base keeps the prior's tilt.
    const Eigen::Isometry3d X_CB = request.X_BC.inverse();
    Eigen::Isometry3d X_B_target = request.X_BC * X_C_target;
    if (config.upright_base) {
      const Eigen::Isometry3d X_W_base =
          UprightBase(X_W_target * X_B_target.inverse(), request.X_W_base_prior);
      X_B_target = X_W_base.inverse() * X_W_target;
    }
    const TwistBasis basis =
        MakeTwistBasis(config.upright_base,
                       request.X_W_base_prior.linear().transpose() * Eigen::Vector3d::UnitZ());
    const int n = static_cast<int>(object.size()), k = static_cast<int>(basis.cols());
    Eigen::MatrixXd J(2 * n, k);
    Eigen::VectorXd r(2 * n);
    double sq = 0.0;
    auto linearize = [&](const Eigen::Isometry3d& X) {
      const auto p0 = Project(object, X_CB * X, K, dist);
      sq = 0.0;
      for (int i = 0; i < n; ++i) {
        r[2 * i] = p0[i].x - pixels[i].x;
        r[2 * i + 1] = p0[i].y - pixels[i].y;
        sq += r[2 * i] * r[2 * i] + r[2 * i + 1] * r[2 * i + 1];
      }
      constexpr double kStep = 1e-6;
      for (int j = 0; j < k; ++j) {
        const Eigen::Matrix<double, 6, 1> xi = kStep * basis.col(j);
        const auto plus = Project(object, X_CB * TwistToPose(xi) * X, K, dist);
        const auto minus = Project(object, X_CB * TwistToPose(-xi) * X, K, dist);
        for (int i = 0; i < n; ++i) {
          J(2 * i, j) = (plus[i].x - minus[i].x) / (2 * kStep);
          J(2 * i + 1, j) = (plus[i].y - minus[i].y) / (2 * kStep);
        }
      }
    };
    for (int it = 0; it < 20; ++it) {
      linearize(X_B_target);
      const Eigen::VectorXd step = -(J.transpose() * J).ldlt().solve(J.transpose() * r);
      if (!step.allFinite()) break;
      const Eigen::Isometry3d next = TwistToPose(basis * step) * X_B_target;
      if (!(SquaredError(object, pixels, X_CB * next, K, dist) < sq)) break;
      X_B_target = next;
      if (step.norm() < 1e-9) break;
    }
    linearize(X_B_target);
    X_C_target = X_CB * X_B_target;
    const double rms_px = std::sqrt(sq / n);
    // Metres at the tags: pixels times depth over focal length.
    double z = 0.0;
    for (const cv::Point3d& p : object) {
      z += (X_C_target * Eigen::Vector3d(p.x, p.y, p.z)).z() / n;
    }
    const double f = std::sqrt(request.intrinsics.fx * request.intrinsics.fy);
    m.residual = rms_px * z / f;
    const double dof_sigma2 = 2 * n > k ? sq / (2 * n - k) : 0.0;
    const double sigma2 = std::max(dof_sigma2, config.corner_noise_px * config.corner_noise_px);
    StddevsInBasis(J.transpose() * J, basis, sigma2, &m.position_stddev, &m.rotation_stddev);
    m.X_B_target = X_B_target;
    m.seen = true;
    m.message = absl::StrCat("tags [", absl::StrJoin(m.fiducial_ids, ", "), "], ", outer,
                             " corners and ", n - outer, " bit-grid junctions, reprojection RMS ",
                             rms_px, " px at ", z, " m");
  } catch (const cv::Exception& e) {
    return absl::InternalError(absl::StrCat("OpenCV failed in the fiducial PnP: ", e.what()));
  }
  return m;
}

}  // namespace cell::perception::internal
