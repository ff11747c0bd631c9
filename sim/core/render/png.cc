// PNG output of rendered frames through OpenCV's imgcodecs.
#include <cmath>
#include <limits>
#include <string>

#include "absl/strings/str_cat.h"
#include "opencv2/core.hpp"
#include "opencv2/imgcodecs.hpp"
#include "opencv2/imgproc.hpp"
#include "sim/core/render/renderer.h"

namespace cell::sim {
namespace {

absl::Status CheckSize(const RgbdImage& image, size_t channel_values, size_t actual,
                       const char* what) {
  if (image.width <= 0 || image.height <= 0) {
    return absl::InvalidArgumentError(
        absl::StrCat("image size ", image.width, "x", image.height, " is empty"));
  }
  const size_t expected = static_cast<size_t>(image.width) * image.height * channel_values;
  if (actual != expected) {
    return absl::InvalidArgumentError(absl::StrCat("image ", what, " has ", actual,
                                                   " values, expected ", expected, " for ",
                                                   image.width, "x", image.height));
  }
  return absl::OkStatus();
}

absl::Status Write(const std::string& path, const cv::Mat& bgr) {
  try {
    if (!cv::imwrite(path, bgr)) {
      return absl::InternalError(absl::StrCat("could not write PNG ", path));
    }
  } catch (const cv::Exception& e) {
    return absl::InternalError(absl::StrCat("could not write PNG ", path, ": ", e.what()));
  }
  return absl::OkStatus();
}

}  // namespace

absl::Status WriteColorPng(const RgbdImage& image, const std::string& path) {
  if (absl::Status s = CheckSize(image, 3, image.rgb.size(), "rgb"); !s.ok()) return s;
  const cv::Mat rgb(image.height, image.width, CV_8UC3, const_cast<uint8_t*>(image.rgb.data()));
  cv::Mat bgr;
  cv::cvtColor(rgb, bgr, cv::COLOR_RGB2BGR);
  return Write(path, bgr);
}

absl::Status WriteDepthPng(const RgbdImage& image, const std::string& path) {
  if (absl::Status s = CheckSize(image, 1, image.depth.size(), "depth"); !s.ok()) return s;
  // Turbo colour map over the finite depth range of the frame (near = blue ... far = red).
  float lo = std::numeric_limits<float>::infinity(), hi = -lo;
  for (float z : image.depth) {
    if (std::isfinite(z)) {
      lo = std::min(lo, z);
      hi = std::max(hi, z);
    }
  }
  const float scale = hi > lo ? 255.0f / (hi - lo) : 0.0f;
  cv::Mat grey(image.height, image.width, CV_8UC1);
  cv::Mat valid(image.height, image.width, CV_8UC1);
  for (int y = 0; y < image.height; ++y) {
    for (int x = 0; x < image.width; ++x) {
      const float z = image.depth[static_cast<size_t>(y) * image.width + x];
      const bool ok = std::isfinite(z);
      grey.at<uint8_t>(y, x) = ok ? static_cast<uint8_t>(std::lround((z - lo) * scale)) : 0;
      valid.at<uint8_t>(y, x) = ok ? 255 : 0;
    }
  }
  cv::Mat colour;
  cv::applyColorMap(grey, colour, cv::COLORMAP_TURBO);
  cv::Mat out = cv::Mat::zeros(image.height, image.width, CV_8UC3);
  colour.copyTo(out, valid);
  return Write(path, out);
}

}  // namespace cell::sim
