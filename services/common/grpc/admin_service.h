#pragma once
// cell.admin.v1.Admin, served by every service next to its own API.
//
// Thread safety: safe to call from gRPC's threads; `state` is read under its own atomics.

#include <atomic>
#include <chrono>
#include <string>

#include "cell/admin/v1/admin.grpc.pb.h"

namespace cell::common {

/// What the bootstrap knows about the running process; filled before serving.
struct ProcessInfo {
  std::string service;
  std::string grpc_address;
  std::string metrics_address;
  std::string config_yaml;
  std::chrono::steady_clock::time_point started = std::chrono::steady_clock::now();
  std::atomic<bool> serving{false};
};

class AdminService final : public cell::admin::v1::Admin::Service {
 public:
  explicit AdminService(const ProcessInfo* info) : info_(info) {}

  grpc::Status GetInfo(grpc::ServerContext* context, const cell::admin::v1::GetInfoRequest* request,
                       cell::admin::v1::GetInfoResponse* response) override;
  grpc::Status SetLogLevel(grpc::ServerContext* context,
                           const cell::admin::v1::SetLogLevelRequest* request,
                           cell::admin::v1::SetLogLevelResponse* response) override;

 private:
  const ProcessInfo* info_;
};

}  // namespace cell::common
