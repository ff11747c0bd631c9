#pragma once
// "A way to look" (issue 5): the camera image with the detected parts drawn on it. Each part's
// silhouette (its mesh's triangles projected through the camera into a mask) is outlined in a
// colour given by its rank (grey when rejected), its frame's axes are drawn from its origin
// (x red, y green, z blue, length a third of the model's diameter) and a label (rank, score,
// rejection) is written beside it. Without a colour image the parts are drawn on a grey
// rendering of the depth (near bright, far dark, holes black).
//
// Units: metres and pixels; X_BC is the camera's optical frame C (z forward, x right, y down)
// in the robot base B, X_BP a part's model frame in B. Projections apply the intrinsics'
// Brown-Conrady distortion (OpenCV's k1, k2, p1, p2, k3), like the camera that took the image.
// Thread safety: pure functions.

#include <array>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "Eigen/Core"
#include "Eigen/Geometry"
#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "services/common/model/shapes.h"
#include "services/perception/core/part_model.h"
#include "services/perception/core/scene.h"

namespace cell::perception {

/// One part to draw.
struct DrawnPart {
  const PartModel* model = nullptr;  ///< required (mesh and diameter are used)
  Eigen::Isometry3d X_BP = Eigen::Isometry3d::Identity();
  std::string label;      ///< e.g. "#1 0.86"; empty = no text
  int rank = 0;           ///< 1 = best; picks the outline colour
  bool rejected = false;  ///< drawn grey and thin, below the ranked parts
};

/// Outline colour of a part: a fixed palette by rank (rank 1 yellow), grey when rejected.
std::array<uint8_t, 3> PartColour(int rank, bool rejected);

/// Pixel coordinates (u = column, v = row, centre of the top-left pixel at (0, 0)) of a point
/// in the optical frame, with the distortion applied; nullopt when z <= 1 mm.
std::optional<Eigen::Vector2d> ProjectPoint(const Intrinsics& K, const Eigen::Vector3d& p_C);

/// Mask (K.width · K.height, row-major, 1 = covered) of the pixels whose centre falls inside a
/// projected triangle of `mesh_P` placed at X_CP (the part seen alone: no occlusion by
/// anything else). Triangles with a vertex closer than 1 mm to the camera plane are skipped.
/// Also used by cell-bench to measure how much of a part a frame shows.
std::vector<uint8_t> ProjectSilhouette(const model::TriangleMesh& mesh_P, const Intrinsics& K,
                                       const Eigen::Isometry3d& X_CP);

/// The image (RGB, 3 · width · height bytes, row-major) with `parts` drawn on it: rejected
/// parts first, then by decreasing rank so rank 1 is on top. INVALID_ARGUMENT naming the field
/// when the image's buffers do not match its size, the intrinsics' size differs from the
/// image's, fx/fy are not positive and finite, the distortion is neither empty nor 5 values,
/// a pose is not finite or a part has no model. INTERNAL when OpenCV throws.
absl::StatusOr<std::vector<uint8_t>> DrawDetections(const RgbdImage& image, const Intrinsics& K,
                                                    const Eigen::Isometry3d& X_BC,
                                                    const std::vector<DrawnPart>& parts);

/// Grey RGB rendering of a depth image: linear from the nearest valid depth (white, 230) to
/// the farthest (dark, 40); holes (NaN, 0, inf) black. INVALID_ARGUMENT on a size mismatch.
absl::StatusOr<std::vector<uint8_t>> DepthToGrey(const std::vector<float>& depth, int width,
                                                 int height);

/// Writes RGB pixels (3 · width · height bytes) as PNG through OpenCV. INVALID_ARGUMENT for a
/// size mismatch, INTERNAL naming `path` when the file cannot be written.
absl::Status WritePng(const std::vector<uint8_t>& rgb, int width, int height,
                      const std::string& path);

}  // namespace cell::perception
