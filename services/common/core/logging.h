#pragma once
// Process-wide logging through spdlog: human-readable text or one JSON object per line.
//
// Thread safety: SetupLogging() once at start-up; SetLogLevel() from any thread.

#include <string>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "absl/strings/string_view.h"
#include "spdlog/spdlog.h"

// Debian's abseil has its own string_view type: let fmt/spdlog print it (status messages).
template <>
struct fmt::formatter<absl::string_view> : fmt::formatter<fmt::string_view> {
  template <typename FormatContext>
  auto format(absl::string_view s, FormatContext& ctx) const {
    return fmt::formatter<fmt::string_view>::format(fmt::string_view(s.data(), s.size()), ctx);
  }
};

namespace cell::common {

/// "info" -> spdlog::level::info; INVALID_ARGUMENT naming the value for anything else than
/// trace, debug, info, warn, error, critical, off.
absl::StatusOr<spdlog::level::level_enum> ParseLogLevel(const std::string& level);
std::string LogLevelName(spdlog::level::level_enum level);

/// Installs the default logger writing to stderr. `format` is "text" or "json".
absl::Status SetupLogging(const std::string& service, const std::string& level,
                          const std::string& format);

}  // namespace cell::common
