#pragma once
// Health and identity of one service, through grpc.health.v1 and cell.admin.v1.

#include <chrono>
#include <string>

namespace cell::cellctl {

enum class Health { kServing, kNotServing, kUnreachable };

struct ServiceReport {
  Health health = Health::kUnreachable;
  std::string detail;  ///< error text when unreachable
  long pid = 0;
  double uptime_s = 0;
  std::string metrics_address;
  std::string version;
};

const char* HealthName(Health health);

/// Asks `address` for its health and, when it answers, for its Admin.GetInfo. Never blocks
/// longer than `timeout` per call.
ServiceReport Probe(const std::string& address, std::chrono::milliseconds timeout);

}  // namespace cell::cellctl
