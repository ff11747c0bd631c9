#pragma once
// The one bootstrap every service of the cell runs (architecture.md §6):
//  - configuration from the declared schema: defaults < YAML (--config) < CELL_* env < flags;
//    an unknown key or a bad value prints a message naming the key and exits with code 2;
//  - spdlog logging (text or JSON);
//  - a gRPC server with the 64 MiB message limit, grpc.health.v1 (NOT_SERVING until the core
//    has loaded, then SERVING), server reflection, cell.admin.v1.Admin, and a metrics
//    interceptor; a Prometheus exposer on the metrics port;
//  - a ready file (--ready-file) with the bound ports once SERVING (port 0 works);
//  - SIGTERM/SIGINT: NOT_SERVING, graceful shutdown within shutdown_deadline_s, exit code 0.
//
// Usage, in a service's main.cc:
//   int main(int argc, char** argv) { return cell::common::RunService(argc, argv, Definition()); }

#include <chrono>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "grpcpp/grpcpp.h"
#include "prometheus/registry.h"
#include "services/common/core/config.h"
#include "services/common/grpc/admin_service.h"
#include "services/common/grpc/metrics.h"

namespace cell::common {

/// A gRPC service with its full name ("cell.perception.v1.Perception") for per-service health.
struct RegisteredService {
  grpc::Service* service;
  std::string full_name;
};

/// `Registered<cell::perception::v1::Perception>(&impl)`.
template <typename Api>
RegisteredService Registered(grpc::Service* service) {
  return {service, Api::service_full_name()};
}

/// What a service hands to the bootstrap: its gRPC services and the loading of its core.
class ServiceImpl {
 public:
  virtual ~ServiceImpl() = default;
  /// gRPC services to register (owned by the ServiceImpl, alive until it is destroyed).
  virtual std::vector<RegisteredService> Services() = 0;
  /// Loads models etc. Runs after the server listens, while health is NOT_SERVING.
  virtual absl::Status Load() { return absl::OkStatus(); }
  /// Called after the server stopped accepting calls, before destruction.
  virtual void Shutdown() {}
};

struct ServiceDefinition {
  std::string id;           ///< "perception"; also the logger name and metrics job
  std::string description;  ///< one line for --help
  int default_grpc_port = 0;
  int default_metrics_port = 0;
  /// Adds the service's own configuration keys to the schema (the common ones are there).
  std::function<void(ConfigSchema&)> add_options;
  /// Builds the service from its configuration. INVALID_ARGUMENT → exit code 2.
  std::function<absl::StatusOr<std::unique_ptr<ServiceImpl>>(const Config&,
                                                             std::shared_ptr<prometheus::Registry>)>
      create;
};

/// The gRPC server every service runs, without the process around it (tests and benchmarks
/// build it directly): health (NOT_SERVING until SetServing(true)), reflection, Admin, metrics
/// interceptor, 64 MiB message limit.
class CellServer {
 public:
  /// Listens on `address` (port 0 picks one). UNAVAILABLE when it cannot listen.
  /// `metrics` and `info` must outlive the server.
  static absl::StatusOr<std::unique_ptr<CellServer>> Start(const std::string& address,
                                                           std::vector<RegisteredService> services,
                                                           ServerMetrics* metrics,
                                                           ProcessInfo* info);
  ~CellServer();

  /// Health of "" and of every registered service.
  void SetServing(bool serving);
  /// host:port actually bound.
  const std::string& address() const { return address_; }
  grpc::Server& server() { return *server_; }
  /// Stops accepting calls; calls in flight get until `deadline`.
  void Shutdown(std::chrono::system_clock::time_point deadline);

 private:
  CellServer() = default;
  std::unique_ptr<AdminService> admin_;
  std::unique_ptr<grpc::Server> server_;
  std::vector<std::string> names_;
  ProcessInfo* info_ = nullptr;
  std::string address_;
};

/// The common keys every service has (grpc_address, metrics_address, log_level, log_format,
/// ready_file, shutdown_deadline_s).
ConfigSchema CommonSchema(const ServiceDefinition& definition);

/// Runs the service until SIGTERM/SIGINT. Returns the process exit code: 0 after a clean
/// shutdown, 2 for a configuration error, 1 for a failure to start or load.
int RunService(int argc, char** argv, const ServiceDefinition& definition);

}  // namespace cell::common
