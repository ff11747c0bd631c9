#pragma once
// From an RGB-D frame to an organized cloud in the robot base frame B: depth (metres, NaN for
// holes) back-projected through the calibrated intrinsics (Brown-Conrady distortion undone) and
// moved by X_BC; normals from the pixel grid; the bin as region of interest, its pose refined by
// fitting its walls and rim (the robot stops centimetres off its station), and its walls and
// floor removed as background.
//
// Frames: C is the camera's optical frame (z forward, x right, y down), B the robot base.
// Thread safety: pure functions.

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "Eigen/Core"
#include "Eigen/Geometry"
#include "absl/status/statusor.h"

namespace cell::perception {

/// Pinhole intrinsics with Brown-Conrady distortion (OpenCV's k1, k2, p1, p2, k3; empty = none).
struct Intrinsics {
  int width = 0, height = 0;
  double fx = 0, fy = 0, cx = 0, cy = 0;  ///< px
  std::vector<double> distortion;         ///< empty or 5 coefficients
};

/// Pixel coordinates (u = column, v = row) of a point in the camera's optical frame, with the
/// intrinsics' Brown-Conrady distortion applied; nullopt for a point not finite or nearer than
/// `min_z` (m) in front of the camera.
std::optional<Eigen::Vector2d> ProjectToPixel(const Intrinsics& K, const Eigen::Vector3d& p_C,
                                              double min_z = 1e-6);

/// A registered RGB-D image: depth in metres along the optical z (NaN or 0 = hole).
struct RgbdImage {
  int width = 0, height = 0;
  std::vector<float> depth;  ///< width · height
  std::vector<uint8_t> rgb;  ///< empty or 3 · width · height (R, G, B)
};

/// Per-pixel points and normals in B; invalid pixels have valid = 0 (point and normal NaN).
struct OrganizedCloud {
  int width = 0, height = 0;
  std::vector<Eigen::Vector3f> points;   ///< p_B per pixel
  std::vector<Eigen::Vector3f> normals;  ///< unit, toward the camera; NaN where unknown
  std::vector<uint8_t> valid;            ///< 1 where the depth was valid
  Eigen::Vector3f camera_B = Eigen::Vector3f::Zero();  ///< optical centre in B
  int valid_count = 0;
  /// Mean focal length (px) of the camera, for pixel footprints (range / focal_px metres per
  /// pixel); 0 = unknown (consumers estimate it from the rays of neighbouring points).
  float focal_px = 0.0f;
};

/// Back-projects `image.depth`; depths outside [depth_min, depth_max] are holes. Points are
/// p_B = X_BC · (x_n z, y_n z, z) with (x_n, y_n) the undistorted normalized coordinates of the
/// pixel (iterative undistortion on a grid of nodes every 8 px, bilinear between; nothing is
/// cached between calls). Normals from the 4-neighbourhood within `normal_window` pixels
/// (central differences, one-sided or smaller windows where a neighbour is missing), not across
/// depth jumps larger than `max_depth_jump` (m at 1 m range and `normal_window` pixels, scaled
/// with range (min 0.25 m) and pixel distance). INVALID_ARGUMENT naming `intrinsics` (size,
/// focal lengths, distortion count), `depth` (size), `rgb`, the depth range, `normal_window`
/// or `max_depth_jump` when inconsistent.
absl::StatusOr<OrganizedCloud> DepthToCloud(const RgbdImage& image, const Intrinsics& intrinsics,
                                            const Eigen::Isometry3d& X_BC, float depth_min,
                                            float depth_max, int normal_window = 2,
                                            float max_depth_jump = 0.01f);

/// The bin: frame at the centre of its inner floor, z up; inner size along x, y and the wall
/// height along z.
struct BinRegion {
  Eigen::Isometry3d X_B_bin = Eigen::Isometry3d::Identity();
  Eigen::Vector3d inner_size = Eigen::Vector3d::Zero();
  double wall_thickness = 0.01;
};

struct BinFit {
  Eigen::Isometry3d X_B_bin = Eigen::Isometry3d::Identity();
  bool refined = false;  ///< false: the prior was kept (too little of the bin in view)
  double rmse = 0.0;     ///< m, point-to-plane over the inliers
  int inliers = 0;
  std::string message;  ///< what was seen and moved, or why the prior was kept
  /// Translation along the bin's x (y) measured from an x (y) wall or rim; false: held at the
  /// prior's (no such wall in view). Both false when `refined` is false.
  bool x_refined = false, y_refined = false;
  /// The floor was seen (even when `refined` is false): `floor_offset` is the measured floor
  /// height above the prior's (m, along the bin's z), for callers that want z alone.
  bool floor_seen = false;
  double floor_offset = 0.0;
};

/// Refines the bin pose (planar: x, y, yaw, and z from the floor) by fitting its floor, inner
/// walls and rim to the cloud, starting at `prior` (good to a few centimetres and degrees; the
/// prior's tilt is kept). Start: the yaw that makes the wall points straightest (search over
/// +-5 deg), translations from the modes of the surfaces' offsets. Then robust point-to-plane
/// Gauss-Newton: a point counts for a surface only when its normal agrees (37 deg) and it lies
/// within the surface's extent; Tukey weights with a scale shrinking from 20 to 3 mm (parts on
/// the floor, a dented wall segment). Needs a wall (or rim) with enough length for the yaw, and
/// the floor or a rim; otherwise `refined` is false, the prior is returned unchanged and
/// `message` says what was missing. A fit whose rmse exceeds the depth noise (0.1 mm + 1.1
/// sigma at the mean range) is refused the same way (walls matched to the wrong surface). With
/// walls of one direction only (the wrist camera over the bin sees its two long walls, not the
/// short ones) the other translation is held at the prior
/// (`x_refined` / `y_refined`). Uses every second pixel; a few milliseconds.
BinFit RefineBin(const OrganizedCloud& cloud, const BinRegion& prior);

/// 1 for valid pixels strictly inside the bin's inner volume: more than `floor_margin` above
/// its floor, more than `wall_margin` inside its walls, below the rim + `above_rim`; flying
/// pixels (depth mixed across a depth edge: a point with both a nearer and a farther point by
/// more than max(8 mm, 1.6 % of range) within 3 pixels) are not foreground, nor are points within
/// 3 cm of a wall whose normal faces away from it like the wall's own (a dented or leaning
/// wall segment; a part's face parallel to the wall that close is lost with it).
std::vector<uint8_t> BinForeground(const OrganizedCloud& cloud, const BinRegion& bin,
                                   float floor_margin = 0.004f, float wall_margin = 0.004f,
                                   float above_rim = 0.25f);
/// 1 for valid pixels inside the oriented box X_B_box (centred) of full extents `size`, flying
/// pixels excepted.
std::vector<uint8_t> BoxForeground(const OrganizedCloud& cloud, const Eigen::Isometry3d& X_B_box,
                                   const Eigen::Vector3d& size);

}  // namespace cell::perception
