// The learned segmenter: an ONNX foreground-probability network run through OpenCV's DNN
// module on the CPU, its thresholded map split into instances by the geometric segmenter.
#include <filesystem>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include "absl/base/thread_annotations.h"
#include "absl/strings/str_cat.h"
#include "opencv2/core.hpp"
#include "opencv2/dnn.hpp"
#include "opencv2/imgproc.hpp"
#include "services/perception/core/segmenter.h"

namespace cell::perception {
namespace {

class DnnSegmenter final : public Segmenter {
 public:
  DnnSegmenter(const DnnSegmenterParams& params, cv::dnn::Net net)
      : params_(params), net_(std::move(net)), split_(MakeGeometricSegmenter(params.split)) {}

  std::string name() const override { return "dnn"; }

  absl::StatusOr<Segmentation> Segment(const SegmentationInput& input) const override {
    if (input.cloud == nullptr) return absl::InvalidArgumentError("cloud: required");
    const OrganizedCloud& cloud = *input.cloud;
    const int w = cloud.width, h = cloud.height;
    const size_t pixels = static_cast<size_t>(w) * h;
    if (input.image == nullptr || input.image->rgb.empty()) {
      return absl::FailedPreconditionError(
          absl::StrCat("image.rgb: the DNN segmenter '", params_.onnx_path, "' needs colour"));
    }
    const RgbdImage& image = *input.image;
    if (image.width != w || image.height != h || image.rgb.size() != 3 * pixels) {
      return absl::InvalidArgumentError(absl::StrCat(
          "image.rgb: ", image.width, "x", image.height, " with ", image.rgb.size(),
          " bytes does not match the cloud's ", w, "x", h, " (", 3 * pixels, " bytes)"));
    }
    if (cloud.valid.size() != pixels) {
      return absl::InvalidArgumentError(
          absl::StrCat("cloud.valid: ", cloud.valid.size(), " entries for ", w, "x", h, " pixels"));
    }
    if (input.foreground != nullptr && input.foreground->size() != pixels) {
      return absl::InvalidArgumentError(absl::StrCat("foreground: ", input.foreground->size(),
                                                     " entries for ", w, "x", h, " pixels"));
    }

    cv::Mat probability;
    {
      const cv::Mat rgb(h, w, CV_8UC3, const_cast<uint8_t*>(image.rgb.data()));
      const cv::Size size = params_.input_width > 0 && params_.input_height > 0
                                ? cv::Size(params_.input_width, params_.input_height)
                                : cv::Size(w, h);
      std::lock_guard<std::mutex> lock(mu_);  // cv::dnn::Net::forward is not thread-safe
      try {
        // The data is already R, G, B: no channel swap; NCHW float in [0, 1].
        const cv::Mat blob = cv::dnn::blobFromImage(rgb, 1.0 / 255.0, size, cv::Scalar(),
                                                    /*swapRB=*/false, /*crop=*/false, CV_32F);
        net_.setInput(blob);
        const cv::Mat out = net_.forward();
        if (out.dims != 4 || out.size[0] != 1 || out.size[1] != 1) {
          return absl::FailedPreconditionError(absl::StrCat("onnx_path: '", params_.onnx_path,
                                                            "' gives an output of ", out.dims,
                                                            " dimensions, expected 1x1xHxW"));
        }
        probability =
            cv::Mat(out.size[2], out.size[3], CV_32F, const_cast<float*>(out.ptr<float>())).clone();
        if (probability.cols != w || probability.rows != h) {
          cv::resize(probability, probability, cv::Size(w, h), 0, 0, cv::INTER_LINEAR);
        }
      } catch (const cv::Exception& e) {
        return absl::InvalidArgumentError(absl::StrCat(
            "onnx_path: '", params_.onnx_path, "' failed on a ", w, "x", h, " image: ", e.what()));
      }
    }

    std::vector<uint8_t> foreground(pixels, 0);
    for (int v = 0; v < h; ++v) {
      const float* row = probability.ptr<float>(v);
      for (int u = 0; u < w; ++u) {
        const size_t i = static_cast<size_t>(v) * w + u;
        foreground[i] = row[u] > params_.threshold && cloud.valid[i] != 0 &&
                        (input.foreground == nullptr || (*input.foreground)[i] != 0);
      }
    }
    SegmentationInput split_input = input;
    split_input.foreground = &foreground;
    return split_->Segment(split_input);
  }

 private:
  const DnnSegmenterParams params_;
  mutable std::mutex mu_;
  mutable cv::dnn::Net net_ ABSL_GUARDED_BY(mu_);
  const std::unique_ptr<Segmenter> split_;
};

}  // namespace

absl::StatusOr<std::unique_ptr<Segmenter>> MakeDnnSegmenter(const DnnSegmenterParams& params) {
  std::error_code ec;
  if (!std::filesystem::is_regular_file(params.onnx_path, ec)) {
    return absl::NotFoundError(absl::StrCat("onnx_path: '", params.onnx_path, "' not found"));
  }
  if (params.input_width < 0 || params.input_height < 0 ||
      (params.input_width > 0) != (params.input_height > 0)) {
    return absl::InvalidArgumentError(
        absl::StrCat("input_width / input_height: ", params.input_width, " x ", params.input_height,
                     " (both 0 for the image's size, or both > 0)"));
  }
  if (!(params.threshold >= 0.0f && params.threshold < 1.0f)) {
    return absl::InvalidArgumentError(
        absl::StrCat("threshold: ", params.threshold, " outside [0, 1)"));
  }
  cv::dnn::Net net;
  try {
    net = cv::dnn::readNetFromONNX(params.onnx_path);
  } catch (const cv::Exception& e) {
    return absl::InvalidArgumentError(
        absl::StrCat("onnx_path: OpenCV cannot read '", params.onnx_path, "': ", e.what()));
  }
  if (net.empty()) {
    return absl::InvalidArgumentError(
        absl::StrCat("onnx_path: OpenCV read no network from '", params.onnx_path, "'"));
  }
  net.setPreferableBackend(cv::dnn::DNN_BACKEND_OPENCV);
  net.setPreferableTarget(cv::dnn::DNN_TARGET_CPU);
  return std::unique_ptr<Segmenter>(std::make_unique<DnnSegmenter>(params, std::move(net)));
}

}  // namespace cell::perception
