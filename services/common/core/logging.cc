#include "services/common/core/logging.h"

#include <memory>

#include "absl/strings/str_cat.h"
#include "nlohmann/json.hpp"
#include "spdlog/formatter.h"
#include "spdlog/pattern_formatter.h"
#include "spdlog/sinks/stdout_sinks.h"

namespace cell::common {
namespace {

constexpr const char* kLevels[] = {"trace", "debug", "info", "warn", "error", "critical", "off"};

// One JSON object per line: {"ts":..., "level":..., "service":..., "thread":..., "msg":...}.
class JsonFormatter final : public spdlog::formatter {
 public:
  explicit JsonFormatter(std::string service) : service_(std::move(service)) {}

  void format(const spdlog::details::log_msg& msg, spdlog::memory_buf_t& dest) override {
    const auto t = std::chrono::system_clock::to_time_t(msg.time);
    const auto us =
        std::chrono::duration_cast<std::chrono::microseconds>(msg.time.time_since_epoch()).count() %
        1000000;
    std::tm tm{};
    gmtime_r(&t, &tm);
    char ts[64];
    std::snprintf(ts, sizeof(ts), "%04d-%02d-%02dT%02d:%02d:%02d.%06lldZ", tm.tm_year + 1900,
                  tm.tm_mon + 1, tm.tm_mday, tm.tm_hour, tm.tm_min, tm.tm_sec,
                  static_cast<long long>(us));
    nlohmann::json j = {{"ts", ts},
                        {"level", LogLevelName(msg.level)},
                        {"service", service_},
                        {"thread", msg.thread_id},
                        {"msg", std::string(msg.payload.data(), msg.payload.size())}};
    const std::string line = j.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace);
    dest.append(line.data(), line.data() + line.size());
    dest.push_back('\n');
  }

  std::unique_ptr<spdlog::formatter> clone() const override {
    return std::make_unique<JsonFormatter>(service_);
  }

 private:
  std::string service_;
};

}  // namespace

absl::StatusOr<spdlog::level::level_enum> ParseLogLevel(const std::string& level) {
  for (int i = 0; i < 7; ++i) {
    if (level == kLevels[i]) return static_cast<spdlog::level::level_enum>(i);
  }
  return absl::InvalidArgumentError(absl::StrCat(
      "level '", level, "' is not one of trace, debug, info, warn, error, critical, off"));
}

std::string LogLevelName(spdlog::level::level_enum level) {
  const int i = static_cast<int>(level);
  return (i >= 0 && i < 7) ? kLevels[i] : "unknown";
}

absl::Status SetupLogging(const std::string& service, const std::string& level,
                          const std::string& format) {
  auto parsed = ParseLogLevel(level);
  if (!parsed.ok()) return parsed.status();
  auto logger =
      std::make_shared<spdlog::logger>(service, std::make_shared<spdlog::sinks::stderr_sink_mt>());
  if (format == "json") {
    logger->set_formatter(std::make_unique<JsonFormatter>(service));
  } else if (format == "text") {
    logger->set_pattern(absl::StrCat("%Y-%m-%dT%H:%M:%S.%f %^%-5l%$ [", service, "] %v"));
  } else {
    return absl::InvalidArgumentError(
        absl::StrCat("log format '", format, "' is not one of text, json"));
  }
  logger->set_level(*parsed);
  logger->flush_on(spdlog::level::info);
  spdlog::set_default_logger(logger);
  return absl::OkStatus();
}

}  // namespace cell::common
