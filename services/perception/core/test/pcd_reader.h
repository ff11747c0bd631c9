#pragma once
// A small PCD reader for the tests (ascii, binary and binary_compressed (LZF) data; the x, y,
// z float fields; other fields skipped). Points keep the file's order, NaN included, so an
// organized cloud stays organized (width × height).

#include <string>

#include "absl/status/statusor.h"
#include "services/perception/core/cloud.h"

namespace cell::perception::testing {

struct PcdCloud {
  Cloud cloud;
  int width = 0;
  int height = 0;
};

/// NOT_FOUND naming the path when missing; DATA_LOSS / INVALID_ARGUMENT for a malformed file.
absl::StatusOr<PcdCloud> ReadPcd(const std::string& path);

}  // namespace cell::perception::testing
