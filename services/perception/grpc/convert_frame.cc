// Conversions of convert.h for poses, intrinsics and RGB-D images.
#include <bit>
#include <cmath>
#include <cstring>
#include <limits>

#include "absl/strings/str_cat.h"
#include "services/common/core/status_macros.h"
#include "services/perception/grpc/convert.h"
#include "services/perception/grpc/convert_util.h"

namespace cell::perception {
namespace {

namespace cpb = ::cell::common::v1;
using internal::CheckFinite;
using internal::CheckPositive;
using internal::Sub;

static_assert(std::endian::native == std::endian::little,
              "packed image and cloud bytes are little-endian; this adapter reads them in place");

int BytesPerPixel(cpb::ImageEncoding encoding) {
  switch (encoding) {
    case cpb::IMAGE_ENCODING_RGB8:
      return 3;
    case cpb::IMAGE_ENCODING_MONO8:
      return 1;
    case cpb::IMAGE_ENCODING_DEPTH_F32_M:
      return 4;
    case cpb::IMAGE_ENCODING_DEPTH_U16_MM:
      return 2;
    default:
      return 0;
  }
}

std::string EncodingName(int encoding) {
  if (cpb::ImageEncoding_IsValid(encoding)) {
    return cpb::ImageEncoding_Name(static_cast<cpb::ImageEncoding>(encoding));
  }
  return absl::StrCat(encoding, " (not an ImageEncoding)");
}

/// Checks row_step and the data size of an image of a known encoding; returns the row step.
absl::StatusOr<uint64_t> RowStep(const cpb::Image& image, absl::string_view field) {
  const uint64_t packed = uint64_t{image.width()} * BytesPerPixel(image.encoding());
  const uint64_t row_step = image.row_step() == 0 ? packed : image.row_step();
  if (row_step < packed) {
    return absl::InvalidArgumentError(
        absl::StrCat(Sub(field, "row_step"), " = ", image.row_step(), " is below width ",
                     image.width(), " x ", BytesPerPixel(image.encoding()),
                     " bytes per pixel = ", packed, " (0 means tightly packed)"));
  }
  const uint64_t expected = row_step * image.height();
  if (image.data().empty()) {
    return absl::InvalidArgumentError(absl::StrCat(Sub(field, "data"), " is empty, expected ",
                                                   expected, " bytes (height x row_step)"));
  }
  if (image.data().size() != expected) {
    return absl::InvalidArgumentError(absl::StrCat(Sub(field, "data"), " has ", image.data().size(),
                                                   " bytes, expected height ", image.height(),
                                                   " x row_step ", row_step, " = ", expected));
  }
  return row_step;
}

}  // namespace

// --- Geometry -------------------------------------------------------------------------------

absl::StatusOr<Eigen::Isometry3d> PoseFromProto(const cpb::Pose& pose, absl::string_view field) {
  const cpb::Vector3& t = pose.translation();
  const cpb::Quaternion& r = pose.rotation();
  for (auto [name, v] : {std::pair{"translation.x", t.x()}, std::pair{"translation.y", t.y()},
                         std::pair{"translation.z", t.z()}, std::pair{"rotation.w", r.w()},
                         std::pair{"rotation.x", r.x()}, std::pair{"rotation.y", r.y()},
                         std::pair{"rotation.z", r.z()}}) {
    CELL_RETURN_IF_ERROR(CheckFinite(Sub(field, name), v));
  }
  Eigen::Quaterniond q(r.w(), r.x(), r.y(), r.z());
  const double norm = q.norm();
  if (!(std::abs(norm - 1.0) <= kUnitQuaternionTolerance)) {
    return absl::InvalidArgumentError(
        absl::StrCat(Sub(field, "rotation"), " = (w ", r.w(), ", x ", r.x(), ", y ", r.y(), ", z ",
                     r.z(), ") has norm ", norm, norm == 0 ? " (unset)" : "",
                     ", expected a unit quaternion (within ", kUnitQuaternionTolerance, ")"));
  }
  q.normalize();
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.linear() = q.toRotationMatrix();
  X.translation() = Eigen::Vector3d(t.x(), t.y(), t.z());
  return X;
}

absl::StatusOr<Eigen::Isometry3d> RequiredPoseFromProto(bool has, const cpb::Pose& pose,
                                                        absl::string_view field) {
  if (!has) {
    return absl::InvalidArgumentError(
        absl::StrCat(field, " is unset (a required pose; unset never means identity)"));
  }
  return PoseFromProto(pose, field);
}

void PoseToProto(const Eigen::Isometry3d& X_AB, cpb::Pose* out) {
  cpb::Vector3* t = out->mutable_translation();
  t->set_x(X_AB.translation().x());
  t->set_y(X_AB.translation().y());
  t->set_z(X_AB.translation().z());
  const Eigen::Quaterniond q(X_AB.rotation());
  cpb::Quaternion* r = out->mutable_rotation();
  r->set_w(q.w());
  r->set_x(q.x());
  r->set_y(q.y());
  r->set_z(q.z());
}

// --- Camera ---------------------------------------------------------------------------------

absl::StatusOr<Intrinsics> IntrinsicsFromProto(const cpb::CameraIntrinsics& intrinsics,
                                               absl::string_view field, int width, int height,
                                               absl::string_view image_field) {
  for (auto [name, value, image] : {std::tuple{"width", intrinsics.width(), width},
                                    std::tuple{"height", intrinsics.height(), height}}) {
    if (static_cast<int64_t>(value) != image) {
      return absl::InvalidArgumentError(absl::StrCat(
          Sub(field, name), " = ", value, " differs from ", Sub(image_field, name), " = ", image));
    }
  }
  CELL_RETURN_IF_ERROR(CheckPositive(Sub(field, "fx"), intrinsics.fx()));
  CELL_RETURN_IF_ERROR(CheckPositive(Sub(field, "fy"), intrinsics.fy()));
  CELL_RETURN_IF_ERROR(CheckFinite(Sub(field, "cx"), intrinsics.cx()));
  CELL_RETURN_IF_ERROR(CheckFinite(Sub(field, "cy"), intrinsics.cy()));
  const int model = intrinsics.distortion_model();
  int expected = -1;
  switch (model) {
    case cpb::DISTORTION_MODEL_NONE:
      expected = 0;
      break;
    case cpb::DISTORTION_MODEL_BROWN_CONRADY:
      expected = 5;
      break;
    case cpb::DISTORTION_MODEL_RATIONAL_POLYNOMIAL:
      expected = 8;
      break;
    case cpb::DISTORTION_MODEL_KANNALA_BRANDT:
      expected = 4;
      break;
    case cpb::DISTORTION_MODEL_UNSPECIFIED:
      return absl::InvalidArgumentError(
          absl::StrCat(Sub(field, "distortion_model"),
                       " is unset (required: NONE or BROWN_CONRADY, with its coefficients)"));
    default:
      return absl::InvalidArgumentError(
          absl::StrCat(Sub(field, "distortion_model"), " = ", model, " is not a DistortionModel"));
  }
  const std::string model_name =
      cpb::DistortionModel_Name(static_cast<cpb::DistortionModel>(model));
  if (intrinsics.distortion_coeffs_size() != expected) {
    return absl::InvalidArgumentError(
        absl::StrCat(Sub(field, "distortion_coeffs"), " has ", intrinsics.distortion_coeffs_size(),
                     " coefficients, ", model_name, " takes ", expected));
  }
  for (int i = 0; i < intrinsics.distortion_coeffs_size(); ++i) {
    CELL_RETURN_IF_ERROR(CheckFinite(internal::At(Sub(field, "distortion_coeffs"), i),
                                     intrinsics.distortion_coeffs(i)));
  }
  if (expected != 0 && expected != 5) {
    return absl::InvalidArgumentError(
        absl::StrCat(Sub(field, "distortion_model"), " = ", model_name,
                     " is not supported: perception undistorts DISTORTION_MODEL_NONE and "
                     "DISTORTION_MODEL_BROWN_CONRADY only"));
  }
  Intrinsics out;
  out.width = width;
  out.height = height;
  out.fx = intrinsics.fx();
  out.fy = intrinsics.fy();
  out.cx = intrinsics.cx();
  out.cy = intrinsics.cy();
  out.distortion.assign(intrinsics.distortion_coeffs().begin(),
                        intrinsics.distortion_coeffs().end());
  return out;
}

absl::Status DepthRangeFromProto(const cpb::RgbdFrame& frame, absl::string_view field,
                                 float* depth_min, float* depth_max) {
  const double lo = frame.depth_min();
  const double hi = frame.depth_max();
  CELL_RETURN_IF_ERROR(internal::CheckNonNegative(Sub(field, "depth_min"), lo));
  CELL_RETURN_IF_ERROR(internal::CheckNonNegative(Sub(field, "depth_max"), hi));
  if (lo == 0 && hi == 0) return absl::OkStatus();  // the sensor's defaults
  if (!(hi > lo)) {
    return absl::InvalidArgumentError(absl::StrCat(
        Sub(field, "depth_max"), " = ", hi, " must be > ", Sub(field, "depth_min"), " = ", lo));
  }
  *depth_min = static_cast<float>(lo);
  *depth_max = static_cast<float>(hi);
  return absl::OkStatus();
}

absl::StatusOr<RgbdImage> RgbdImageFromProto(const cpb::RgbdFrame& frame, absl::string_view field,
                                             int64_t max_frame_pixels) {
  const std::string f_depth = Sub(field, "depth");
  const std::string f_color = Sub(field, "color");
  const cpb::Image& depth = frame.depth();
  if (depth.width() == 0 || depth.height() == 0) {
    return absl::InvalidArgumentError(absl::StrCat(f_depth, " is ", depth.width(), " x ",
                                                   depth.height(),
                                                   " pixels: width and height must be > 0 "
                                                   "(depth is required)"));
  }
  const int64_t pixels = int64_t{depth.width()} * depth.height();
  if (pixels > max_frame_pixels) {
    return absl::InvalidArgumentError(
        absl::StrCat(f_depth, " is ", depth.width(), " x ", depth.height(), " = ", pixels,
                     " pixels, above the limit of ", max_frame_pixels, " (max_frame_pixels)"));
  }
  const int encoding = depth.encoding();
  if (encoding != cpb::IMAGE_ENCODING_DEPTH_F32_M && encoding != cpb::IMAGE_ENCODING_DEPTH_U16_MM) {
    return absl::InvalidArgumentError(absl::StrCat(
        Sub(f_depth, "encoding"), " = ", EncodingName(encoding),
        " is not a depth encoding (IMAGE_ENCODING_DEPTH_F32_M or IMAGE_ENCODING_DEPTH_U16_MM)"));
  }
  const bool u16 = encoding == cpb::IMAGE_ENCODING_DEPTH_U16_MM;
  if (u16) {
    CELL_RETURN_IF_ERROR(CheckPositive(Sub(f_depth, "depth_scale"), depth.depth_scale()));
  } else if (depth.depth_scale() != 0) {
    return internal::Invalid(Sub(f_depth, "depth_scale"), depth.depth_scale(),
                             "must be 0 for IMAGE_ENCODING_DEPTH_F32_M (metres already)");
  }
  CELL_ASSIGN_OR_RETURN(const uint64_t depth_step, RowStep(depth, f_depth));

  RgbdImage image;
  image.width = static_cast<int>(depth.width());
  image.height = static_cast<int>(depth.height());
  image.depth.resize(static_cast<size_t>(pixels));
  const char* bytes = depth.data().data();
  const float nan = std::numeric_limits<float>::quiet_NaN();
  int64_t valid = 0;
  for (int v = 0; v < image.height; ++v) {
    const char* row = bytes + v * depth_step;
    float* out = image.depth.data() + static_cast<size_t>(v) * image.width;
    for (int u = 0; u < image.width; ++u) {
      float z;
      if (u16) {
        uint16_t raw;
        std::memcpy(&raw, row + 2 * u, 2);
        z = raw == 0 ? nan : static_cast<float>(raw * depth.depth_scale());
      } else {
        std::memcpy(&z, row + 4 * u, 4);
        if (!std::isfinite(z) || z <= 0) z = nan;
      }
      out[u] = z;
      valid += std::isnan(z) ? 0 : 1;
    }
  }
  if (valid == 0) {
    return absl::InvalidArgumentError(absl::StrCat(
        Sub(f_depth, "data"), " has no valid depth: all ", pixels, " pixels are holes (NaN or 0)"));
  }

  const cpb::Image& color = frame.color();
  if (color.width() == 0) {
    if (color.height() != 0 || !color.data().empty()) {
      return absl::InvalidArgumentError(absl::StrCat(
          Sub(f_color, "width"), " = 0 (no colour) but ", Sub(f_color, "height"), " = ",
          color.height(), " and ", Sub(f_color, "data"), " has ", color.data().size(), " bytes"));
    }
    return image;
  }
  for (auto [name, value, other] : {std::tuple{"width", color.width(), depth.width()},
                                    std::tuple{"height", color.height(), depth.height()}}) {
    if (value != other) {
      return absl::InvalidArgumentError(absl::StrCat(Sub(f_color, name), " = ", value,
                                                     " differs from ", Sub(f_depth, name), " = ",
                                                     other, " (depth is registered to colour)"));
    }
  }
  if (color.encoding() != cpb::IMAGE_ENCODING_RGB8) {
    return absl::InvalidArgumentError(absl::StrCat(Sub(f_color, "encoding"), " = ",
                                                   EncodingName(color.encoding()),
                                                   ", expected IMAGE_ENCODING_RGB8"));
  }
  if (color.depth_scale() != 0) {
    return internal::Invalid(Sub(f_color, "depth_scale"), color.depth_scale(),
                             "must be 0 for a colour image");
  }
  CELL_ASSIGN_OR_RETURN(const uint64_t color_step, RowStep(color, f_color));
  image.rgb.resize(3 * static_cast<size_t>(pixels));
  const size_t row_bytes = 3 * static_cast<size_t>(image.width);
  for (int v = 0; v < image.height; ++v) {
    std::memcpy(image.rgb.data() + v * row_bytes, color.data().data() + v * color_step, row_bytes);
  }
  return image;
}

}  // namespace cell::perception
