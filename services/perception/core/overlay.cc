// Detections drawn on the camera image: silhouettes projected from the part meshes, outlined
// with OpenCV's contours, axes and labels; PNG output through OpenCV's imgcodecs.
#include "services/perception/core/overlay.h"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <limits>
#include <numeric>

#include "absl/strings/str_cat.h"
#include "opencv2/core.hpp"
#include "opencv2/imgcodecs.hpp"
#include "opencv2/imgproc.hpp"

namespace cell::perception {
namespace {

constexpr double kMinZ = 1e-3;  // m: nearer points do not project

bool Finite(const Eigen::Isometry3d& X) { return X.matrix().allFinite(); }

absl::Status CheckIntrinsics(const Intrinsics& K, int width, int height) {
  if (K.width != width || K.height != height) {
    return absl::InvalidArgumentError(absl::StrCat("intrinsics size ", K.width, "x", K.height,
                                                   " differs from the image's ", width, "x",
                                                   height));
  }
  if (!(std::isfinite(K.fx) && K.fx > 0 && std::isfinite(K.fy) && K.fy > 0)) {
    return absl::InvalidArgumentError(
        absl::StrCat("intrinsics fx, fy must be positive and finite, got ", K.fx, ", ", K.fy));
  }
  if (!std::isfinite(K.cx) || !std::isfinite(K.cy)) {
    return absl::InvalidArgumentError(
        absl::StrCat("intrinsics cx, cy must be finite, got ", K.cx, ", ", K.cy));
  }
  if (!K.distortion.empty() && K.distortion.size() != 5) {
    return absl::InvalidArgumentError(absl::StrCat(
        "intrinsics distortion has ", K.distortion.size(), " coefficients, expected 0 or 5"));
  }
  for (double d : K.distortion) {
    if (!std::isfinite(d)) return absl::InvalidArgumentError("intrinsics distortion not finite");
  }
  return absl::OkStatus();
}

cv::Point ToPixel(const Eigen::Vector2d& uv) {
  constexpr double kLimit = 1e6;  // keeps cv::line's integer arithmetic in range
  return cv::Point(static_cast<int>(std::lround(std::clamp(uv.x(), -kLimit, kLimit))),
                   static_cast<int>(std::lround(std::clamp(uv.y(), -kLimit, kLimit))));
}

cv::Scalar Colour(const std::array<uint8_t, 3>& c) { return cv::Scalar(c[0], c[1], c[2]); }

// Draws one part: outline, axes, label. `img` is RGB.
void DrawPart(cv::Mat& img, const Intrinsics& K, const Eigen::Isometry3d& X_CB,
              const DrawnPart& part) {
  const Eigen::Isometry3d X_CP = X_CB * part.X_BP;
  std::vector<uint8_t> mask = ProjectSilhouette(part.model->mesh, K, X_CP);
  cv::Mat m(K.height, K.width, CV_8UC1, mask.data());
  std::vector<std::vector<cv::Point>> contours;
  cv::findContours(m, contours, cv::RETR_EXTERNAL, cv::CHAIN_APPROX_NONE);
  const cv::Scalar colour = Colour(PartColour(part.rank, part.rejected));
  cv::drawContours(img, contours, -1, colour, part.rejected ? 1 : 2, cv::LINE_8);

  double length = part.model->diameter / 3.0;
  if (!(length > 0)) {
    Eigen::Vector3f lo = Eigen::Vector3f::Constant(std::numeric_limits<float>::max());
    Eigen::Vector3f hi = -lo;
    for (const Eigen::Vector3f& v : part.model->mesh.vertices) {
      lo = lo.cwiseMin(v);
      hi = hi.cwiseMax(v);
    }
    length = part.model->mesh.vertices.empty() ? 0.0 : (hi - lo).norm() / 3.0;
  }
  const std::optional<Eigen::Vector2d> origin = ProjectPoint(K, X_CP.translation());
  if (origin && length > 0) {
    // z first, x last: the x axis stays visible where the axes overlap.
    const std::array<std::array<uint8_t, 3>, 3> axis_colours = {
        {{255, 0, 0}, {0, 210, 0}, {0, 80, 255}}};
    for (int axis = 2; axis >= 0; --axis) {
      const Eigen::Vector3d end_C = X_CP * (length * Eigen::Vector3d::Unit(axis));
      const std::optional<Eigen::Vector2d> end = ProjectPoint(K, end_C);
      if (!end) continue;
      cv::line(img, ToPixel(*origin), ToPixel(*end), Colour(axis_colours[axis]),
               part.rejected ? 1 : 2, cv::LINE_8);
    }
  }
  if (!part.label.empty()) {
    cv::Point at;
    if (origin) {
      at = ToPixel(*origin) + cv::Point(6, -6);
    } else if (!contours.empty()) {
      at = cv::boundingRect(contours.front()).tl();
    } else {
      return;
    }
    constexpr double kScale = 0.45;
    cv::putText(img, part.label, at, cv::FONT_HERSHEY_SIMPLEX, kScale, cv::Scalar(0, 0, 0), 3,
                cv::LINE_AA);
    cv::putText(img, part.label, at, cv::FONT_HERSHEY_SIMPLEX, kScale, colour, 1, cv::LINE_AA);
  }
}

}  // namespace

std::array<uint8_t, 3> PartColour(int rank, bool rejected) {
  if (rejected) return {150, 150, 150};
  static constexpr std::array<std::array<uint8_t, 3>, 6> kPalette = {{{255, 215, 0},
                                                                      {0, 220, 255},
                                                                      {255, 0, 255},
                                                                      {255, 140, 0},
                                                                      {160, 255, 160},
                                                                      {255, 120, 190}}};
  if (rank <= 0) return {220, 220, 220};
  return kPalette[static_cast<size_t>(rank - 1) % kPalette.size()];
}

std::optional<Eigen::Vector2d> ProjectPoint(const Intrinsics& K, const Eigen::Vector3d& p_C) {
  return ProjectToPixel(K, p_C, kMinZ);
}

std::vector<uint8_t> ProjectSilhouette(const model::TriangleMesh& mesh_P, const Intrinsics& K,
                                       const Eigen::Isometry3d& X_CP) {
  const int w = std::max(K.width, 0), h = std::max(K.height, 0);
  std::vector<uint8_t> mask(static_cast<size_t>(w) * static_cast<size_t>(h), 0);
  if (w == 0 || h == 0) return mask;
  std::vector<Eigen::Vector2d> uv(mesh_P.vertices.size());
  std::vector<uint8_t> ok(mesh_P.vertices.size(), 0);
  for (size_t i = 0; i < mesh_P.vertices.size(); ++i) {
    const std::optional<Eigen::Vector2d> p =
        ProjectPoint(K, X_CP * mesh_P.vertices[i].cast<double>());
    if (p) {
      uv[i] = *p;
      ok[i] = 1;
    }
  }
  const int n = static_cast<int>(mesh_P.vertices.size());
  for (const Eigen::Vector3i& t : mesh_P.triangles) {
    if (t.minCoeff() < 0 || t.maxCoeff() >= n || !ok[t[0]] || !ok[t[1]] || !ok[t[2]]) continue;
    const Eigen::Vector2d &a = uv[t[0]], &b = uv[t[1]], &c = uv[t[2]];
    const double area = (b - a).x() * (c - a).y() - (b - a).y() * (c - a).x();
    if (std::abs(area) < 1e-12) continue;
    const double s = area > 0 ? 1.0 : -1.0;
    const int u0 = std::max(0, static_cast<int>(std::ceil(std::min({a.x(), b.x(), c.x()}))));
    const int u1 = std::min(w - 1, static_cast<int>(std::floor(std::max({a.x(), b.x(), c.x()}))));
    const int v0 = std::max(0, static_cast<int>(std::ceil(std::min({a.y(), b.y(), c.y()}))));
    const int v1 = std::min(h - 1, static_cast<int>(std::floor(std::max({a.y(), b.y(), c.y()}))));
    for (int v = v0; v <= v1; ++v) {
      for (int u = u0; u <= u1; ++u) {
        const Eigen::Vector2d p(u, v);
        auto edge = [&](const Eigen::Vector2d& p0, const Eigen::Vector2d& p1) {
          return s * ((p1 - p0).x() * (p - p0).y() - (p1 - p0).y() * (p - p0).x());
        };
        if (edge(a, b) >= 0 && edge(b, c) >= 0 && edge(c, a) >= 0) {
          mask[static_cast<size_t>(v) * static_cast<size_t>(w) + static_cast<size_t>(u)] = 1;
        }
      }
    }
  }
  return mask;
}

absl::StatusOr<std::vector<uint8_t>> DepthToGrey(const std::vector<float>& depth, int width,
                                                 int height) {
  if (width <= 0 || height <= 0 ||
      depth.size() != static_cast<size_t>(width) * static_cast<size_t>(height)) {
    return absl::InvalidArgumentError(
        absl::StrCat("depth has ", depth.size(), " values for a ", width, "x", height, " image"));
  }
  float lo = std::numeric_limits<float>::max(), hi = 0.0f;
  for (float d : depth) {
    if (std::isfinite(d) && d > 0) {
      lo = std::min(lo, d);
      hi = std::max(hi, d);
    }
  }
  std::vector<uint8_t> rgb(depth.size() * 3, 0);
  const float span = hi > lo ? hi - lo : 1.0f;
  for (size_t i = 0; i < depth.size(); ++i) {
    const float d = depth[i];
    if (!(std::isfinite(d) && d > 0)) continue;
    const float g = 230.0f - 190.0f * (d - lo) / span;
    std::fill_n(rgb.begin() + static_cast<std::ptrdiff_t>(3 * i), 3,
                static_cast<uint8_t>(std::lround(g)));
  }
  return rgb;
}

absl::StatusOr<std::vector<uint8_t>> DrawDetections(const RgbdImage& image, const Intrinsics& K,
                                                    const Eigen::Isometry3d& X_BC,
                                                    const std::vector<DrawnPart>& parts) {
  const int w = image.width, h = image.height;
  const size_t pixels = static_cast<size_t>(std::max(w, 0)) * static_cast<size_t>(std::max(h, 0));
  if (w <= 0 || h <= 0) {
    return absl::InvalidArgumentError(absl::StrCat("image size ", w, "x", h, " is empty"));
  }
  if (image.depth.size() != pixels) {
    return absl::InvalidArgumentError(
        absl::StrCat("image.depth has ", image.depth.size(), " values, expected ", w, "x", h));
  }
  if (!image.rgb.empty() && image.rgb.size() != 3 * pixels) {
    return absl::InvalidArgumentError(
        absl::StrCat("image.rgb has ", image.rgb.size(), " bytes, expected 3x", w, "x", h));
  }
  if (absl::Status s = CheckIntrinsics(K, w, h); !s.ok()) return s;
  if (!Finite(X_BC)) return absl::InvalidArgumentError("X_BC is not finite");
  for (size_t i = 0; i < parts.size(); ++i) {
    if (parts[i].model == nullptr) {
      return absl::InvalidArgumentError(absl::StrCat("parts[", i, "].model is null"));
    }
    if (!Finite(parts[i].X_BP)) {
      return absl::InvalidArgumentError(absl::StrCat("parts[", i, "].X_BP is not finite"));
    }
  }
  std::vector<uint8_t> out;
  if (image.rgb.empty()) {
    absl::StatusOr<std::vector<uint8_t>> grey = DepthToGrey(image.depth, w, h);
    if (!grey.ok()) return grey.status();
    out = *std::move(grey);
  } else {
    out = image.rgb;
  }
  // Rejected first, then unranked, then by decreasing rank: rank 1 ends on top.
  std::vector<size_t> order(parts.size());
  std::iota(order.begin(), order.end(), 0);
  auto key = [&](size_t i) {
    const DrawnPart& p = parts[i];
    if (p.rejected) return std::numeric_limits<int>::min();
    if (p.rank <= 0) return std::numeric_limits<int>::min() + 1;
    return -p.rank;
  };
  std::stable_sort(order.begin(), order.end(), [&](size_t a, size_t b) { return key(a) < key(b); });
  const Eigen::Isometry3d X_CB = X_BC.inverse();
  try {
    cv::Mat img(h, w, CV_8UC3, out.data());
    for (size_t i : order) DrawPart(img, K, X_CB, parts[i]);
  } catch (const cv::Exception& e) {
    return absl::InternalError(absl::StrCat("drawing the detections: ", e.what()));
  }
  return out;
}

absl::Status WritePng(const std::vector<uint8_t>& rgb, int width, int height,
                      const std::string& path) {
  if (width <= 0 || height <= 0 ||
      rgb.size() != 3 * static_cast<size_t>(width) * static_cast<size_t>(height)) {
    return absl::InvalidArgumentError(
        absl::StrCat("rgb has ", rgb.size(), " bytes for a ", width, "x", height, " image"));
  }
  try {
    const cv::Mat img(height, width, CV_8UC3, const_cast<uint8_t*>(rgb.data()));
    cv::Mat bgr;
    cv::cvtColor(img, bgr, cv::COLOR_RGB2BGR);
    // Encoded in memory, so the file is a PNG whatever its name ends with.
    std::vector<uint8_t> png;
    if (!cv::imencode(".png", bgr, png)) {
      return absl::InternalError(absl::StrCat("cannot encode PNG for ", path));
    }
    std::ofstream file(path, std::ios::binary | std::ios::trunc);
    file.write(reinterpret_cast<const char*>(png.data()), static_cast<std::streamsize>(png.size()));
    file.close();
    if (!file) return absl::InternalError(absl::StrCat("cannot write PNG ", path));
  } catch (const cv::Exception& e) {
    return absl::InternalError(absl::StrCat("cannot write PNG ", path, ": ", e.what()));
  }
  return absl::OkStatus();
}

}  // namespace cell::perception
