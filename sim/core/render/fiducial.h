#pragma once
// Printed AprilTag fiducials for the renderer: the cell grid of a tag (its white outer border,
// black square and data bits) from the AprilTag 3 library's family tables, in the layout its
// detector decodes (the family's bit_x / bit_y positions, most significant code bit first, as
// apriltag_to_image draws them).
//
// Thread safety: pure function.

#include <string>

#include "Eigen/Geometry"
#include "absl/status/statusor.h"
#include "sim/core/render/renderer.h"

namespace cell::sim {

/// The texture of AprilTag `id` of `family` (only "tag36h11" is supported) whose black square
/// has edge `size` (m), centred at frame T = X_object_T of the object (z out of the face; see
/// FiducialTexture). tag36h11: 10 x 10 cells (1 white border cell, an 8-cell black square with
/// the 6 x 6 data bits inside), cell edge size / 8. INVALID_ARGUMENT naming the family, id
/// (outside [0, ncodes)) or size (not positive and finite).
absl::StatusOr<FiducialTexture> AprilTagTexture(const std::string& family, int id, double size,
                                                const Eigen::Isometry3d& X_object_T);

}  // namespace cell::sim
