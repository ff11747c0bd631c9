#include "sim/core/render/fiducial.h"

#include <apriltag/apriltag.h>
#include <apriltag/tag36h11.h>

#include <cmath>
#include <memory>

#include "absl/strings/str_cat.h"

namespace cell::sim {

absl::StatusOr<FiducialTexture> AprilTagTexture(const std::string& family, int id, double size,
                                                const Eigen::Isometry3d& X_object_T) {
  if (family != "tag36h11") {
    return absl::InvalidArgumentError(
        absl::StrCat("fiducial family '", family, "' is not supported (only tag36h11)"));
  }
  if (!(size > 0.0) || !std::isfinite(size)) {
    return absl::InvalidArgumentError(absl::StrCat("fiducial size = ", size, " is not positive"));
  }
  if (!X_object_T.matrix().allFinite()) {
    return absl::InvalidArgumentError("fiducial pose X_object_T is not finite");
  }
  const std::unique_ptr<apriltag_family_t, void (*)(apriltag_family_t*)> fam(tag36h11_create(),
                                                                             tag36h11_destroy);
  if (id < 0 || static_cast<uint32_t>(id) >= fam->ncodes) {
    return absl::InvalidArgumentError(
        absl::StrCat("fiducial id ", id, " outside [0, ", fam->ncodes, ") of tag36h11"));
  }
  // apriltag_to_image's layout: a white ring just outside the black square (for families with
  // the border outside the data), the black square of width_at_border cells, data bits at
  // (bit_x, bit_y) from the square's corner; bit i is code bit nbits - 1 - i, set = white.
  FiducialTexture t;
  t.cells = fam->total_width;
  t.black.assign(static_cast<size_t>(t.cells) * t.cells, 0);
  t.cell_size = size / fam->width_at_border;
  t.X_object_T = X_object_T;
  const int white_width = fam->width_at_border + (fam->reversed_border ? 0 : 2);
  const int white_start = (fam->total_width - white_width) / 2;
  const int border_start = (fam->total_width - fam->width_at_border) / 2;
  for (int r = 0; r < t.cells; ++r) {
    for (int c = 0; c < t.cells; ++c) {
      const bool outside_white = r < white_start || c < white_start ||
                                 r >= white_start + white_width || c >= white_start + white_width;
      const bool ring = r == white_start || c == white_start ||
                        r == white_start + white_width - 1 || c == white_start + white_width - 1;
      // Outside the white ring the plate shows its own colour: white too (a tag on a plate).
      t.black[r * t.cells + c] = outside_white || ring ? 0 : 1;
    }
  }
  const uint64_t code = fam->codes[id];
  for (uint32_t i = 0; i < fam->nbits; ++i) {
    if (code & (uint64_t{1} << (fam->nbits - i - 1))) {
      const int r = static_cast<int>(fam->bit_y[i]) + border_start;
      const int c = static_cast<int>(fam->bit_x[i]) + border_start;
      t.black[r * t.cells + c] = 0;
    }
  }
  return t;
}

}  // namespace cell::sim
