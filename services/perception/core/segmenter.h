#pragma once
// Segmentation of the foreground of an organized cloud into part instances. The default is
// geometric (region growing over the pixel grid, stopped at depth edges and normal creases,
// which oil stains and holes do not create); an optional learned segmenter runs an ONNX model
// through OpenCV's DNN module (a foreground-probability map split into instances by the same
// geometric rules).
//
// Thread safety: a Segmenter is immutable after construction and Segment may run
// concurrently, except the DNN segmenter, whose Segment serializes on an internal mutex.

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "absl/status/statusor.h"
#include "services/perception/core/scene.h"

namespace cell::perception {

struct SegmentationInput {
  const OrganizedCloud* cloud = nullptr;             ///< required
  const std::vector<uint8_t>* foreground = nullptr;  ///< per pixel; null = every valid pixel
  const RgbdImage* image = nullptr;  ///< colour, for learned segmenters; may be null
};

/// Per-pixel labels: 0 = background or unlabelled, 1..count = segments, largest first.
struct Segmentation {
  int width = 0, height = 0;
  std::vector<int32_t> labels;
  int count = 0;
};

class Segmenter {
 public:
  virtual ~Segmenter() = default;
  virtual std::string name() const = 0;
  /// INVALID_ARGUMENT when the input is inconsistent (sizes), FAILED_PRECONDITION when a
  /// learned segmenter needs colour and has none.
  virtual absl::StatusOr<Segmentation> Segment(const SegmentationInput& input) const = 0;
};

struct GeometricSegmenterParams {
  float max_depth_jump = 0.006f;   ///< m between grid neighbours (scaled by range)
  float max_normal_angle = 0.45f;  ///< rad between neighbour normals (creases split)
  int min_segment_pixels = 150;    ///< smaller segments are dropped (label 0)
  int hole_bridge_pixels = 3;      ///< gaps of invalid pixels bridged along rows and columns
};
/// Region growing on local planes: per pixel a plane fit over the valid foreground pixels of a
/// (2 hole_bridge_pixels + 3)² window (holes bridged); planar windows facing the camera are
/// core; cores on each other's planes (max_depth_jump · range) with agreeing normals
/// (max_normal_angle) form faces; faces meeting convexly or flat across an edge's gap join
/// (concave junctions, where one part lies on another, split); other pixels take their nearest
/// core's segment. Parts touching at the same height and orientation merge. ~15-50 ms for a
/// 640x480 bin frame on one loaded core.
std::unique_ptr<Segmenter> MakeGeometricSegmenter(const GeometricSegmenterParams& params = {});

struct DnnSegmenterParams {
  std::string onnx_path;  ///< model file: input 1x3xHxW float RGB in [0, 1], output 1x1xHxW
  int input_width = 0;    ///< 0 = the image's size
  int input_height = 0;
  float threshold = 0.5f;          ///< foreground probability
  GeometricSegmenterParams split;  ///< how the foreground is split into instances
};
/// NOT_FOUND naming the file when missing, INVALID_ARGUMENT when OpenCV cannot read it.
absl::StatusOr<std::unique_ptr<Segmenter>> MakeDnnSegmenter(const DnnSegmenterParams& params);

}  // namespace cell::perception
