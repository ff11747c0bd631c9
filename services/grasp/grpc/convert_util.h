#pragma once
// Internal helpers of the grasp adapter's conversions: field paths and range checks that
// produce INVALID_ARGUMENT messages naming the field and the value.

#include <cmath>
#include <string>

#include "absl/status/status.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/string_view.h"

namespace cell::grasp::internal {

/// "gripper" + "model" -> "gripper.model"; "" + "bin" -> "bin".
inline std::string Sub(absl::string_view parent, absl::string_view child) {
  return parent.empty() ? std::string(child) : absl::StrCat(parent, ".", child);
}

/// "parts" + 2 -> "parts[2]".
inline std::string At(absl::string_view field, int index) {
  return absl::StrCat(field, "[", index, "]");
}

inline absl::Status Invalid(absl::string_view field, double value, absl::string_view why) {
  return absl::InvalidArgumentError(absl::StrCat(field, " = ", value, " ", why));
}

inline absl::Status CheckFinite(absl::string_view field, double value) {
  if (std::isfinite(value)) return absl::OkStatus();
  return Invalid(field, value, "is not finite");
}

/// Finite and >= 0.
inline absl::Status CheckNonNegative(absl::string_view field, double value) {
  if (std::isfinite(value) && value >= 0) return absl::OkStatus();
  return Invalid(field, value, "must be finite and >= 0");
}

/// Finite and > 0.
inline absl::Status CheckPositive(absl::string_view field, double value) {
  if (std::isfinite(value) && value > 0) return absl::OkStatus();
  return Invalid(field, value, "must be finite and > 0");
}

/// Finite and in [lo, hi].
inline absl::Status CheckInRange(absl::string_view field, double value, double lo, double hi) {
  if (std::isfinite(value) && value >= lo && value <= hi) return absl::OkStatus();
  return Invalid(field, value, absl::StrCat("must lie in [", lo, ", ", hi, "]"));
}

}  // namespace cell::grasp::internal
