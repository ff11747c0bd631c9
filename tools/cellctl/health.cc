#include "tools/cellctl/health.h"

#include "cell/admin/v1/admin.grpc.pb.h"
#include "grpc/health/v1/health.grpc.pb.h"
#include "services/common/grpc/client.h"

namespace cell::cellctl {

const char* HealthName(Health health) {
  switch (health) {
    case Health::kServing:
      return "SERVING";
    case Health::kNotServing:
      return "NOT_SERVING";
    case Health::kUnreachable:
      return "UNREACHABLE";
  }
  return "?";
}

ServiceReport Probe(const std::string& address, std::chrono::milliseconds timeout) {
  ServiceReport report;
  auto channel = common::MakeChannel(address);
  auto health = grpc::health::v1::Health::NewStub(channel);
  auto checked = common::Call(*health, &grpc::health::v1::Health::Stub::Check,
                              grpc::health::v1::HealthCheckRequest{}, {.timeout = timeout});
  if (!checked.ok()) {
    report.detail = std::string(checked.status().message());
    return report;
  }
  report.health = checked->status() == grpc::health::v1::HealthCheckResponse::SERVING
                      ? Health::kServing
                      : Health::kNotServing;
  auto admin = cell::admin::v1::Admin::NewStub(channel);
  auto info = common::Call(*admin, &cell::admin::v1::Admin::Stub::GetInfo,
                           cell::admin::v1::GetInfoRequest{}, {.timeout = timeout});
  if (info.ok()) {
    report.pid = info->pid();
    report.uptime_s = info->uptime_s();
    report.metrics_address = info->metrics_address();
    report.version = info->version();
  }
  return report;
}

}  // namespace cell::cellctl
