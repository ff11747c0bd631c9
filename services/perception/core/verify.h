#pragma once
// Verification of a refined pose hypothesis against the depth image (internal to the
// detector): every model point facing the camera is projected into the image and compared
// with the depth the camera measured there, after Drost's and Vidal's verification and the
// free-space test of Hinterstoisser et al. 2012 / BOP's visible-surface discrepancy:
//  - explained: a measured depth within the tolerance of the model's (3x3 neighbourhood);
//  - occluded: something measured in front of the model point (another part, the gripper);
//  - violation: the camera saw through where the model's surface would be (every valid
//    neighbour behind it): the model hides points the camera saw;
//  - unknown: a hole in the depth (dark oily cast iron) or outside the image.
//
// Frames: B base, C camera optical frame, P part. Thread safety: pure functions.

#include <vector>

#include "Eigen/Geometry"
#include "services/perception/core/cloud.h"
#include "services/perception/core/scene.h"

namespace cell::perception::internal {

/// The frame as verification sees it: measured depth along the optical axis (NaN = hole).
struct DepthView {
  const Intrinsics* intrinsics = nullptr;
  Eigen::Isometry3d X_CB = Eigen::Isometry3d::Identity();
  int width = 0, height = 0;
  std::vector<float> z;  ///< per pixel, m, NaN where invalid
};

/// Builds the view from the request's depth (0, NaN and out-of-range depths are holes).
DepthView MakeDepthView(const RgbdImage& image, const Intrinsics& K, const Eigen::Isometry3d& X_BC,
                        float depth_min, float depth_max);

struct Verification {
  int facing = 0;     ///< model points facing the camera, inside the image, not self-hidden
  int explained = 0;  ///< measured within tolerance
  int occluded = 0;   ///< measured in front
  int violated = 0;   ///< measured behind (seen through)
  int unknown = 0;    ///< holes
  /// explained / (explained + violated + occluded_in_front_of_nothing...): the fit score of the
  /// proto: fraction of the points the camera should have seen that it did see there.
  double score = 0.0;
  /// Not occluded / facing (holes count as not occluded).
  double visibility = 0.0;
  /// violated / (facing - unknown).
  double free_space_violation = 0.0;
  /// Pixels (row-major indices) where a model point was explained, for scene labels.
  std::vector<int> explained_pixels;
};

/// `tolerance` (m) is the fit tolerance; it grows with the sensor noise at range. `spacing`
/// (m) is the model's sampling distance: points hidden by the model's own surface (splatted as
/// discs of that size) are not counted.
Verification Verify(const DepthView& view, const Cloud& model_P, const Eigen::Isometry3d& X_BP,
                    float tolerance, float spacing, bool collect_pixels = false);

}  // namespace cell::perception::internal
