#pragma once
// Prometheus metrics for every service: an exposer on the metrics port and a server interceptor
// that records grpc_server_handled_total{method,code} and grpc_server_handling_seconds{method}.
//
// Thread safety: the registry and the interceptor factory are thread-safe.

#include <memory>
#include <string>

#include "absl/status/statusor.h"
#include "grpcpp/support/server_interceptor.h"
#include "prometheus/counter.h"
#include "prometheus/exposer.h"
#include "prometheus/family.h"
#include "prometheus/histogram.h"
#include "prometheus/registry.h"

namespace cell::common {

class ServerMetrics {
 public:
  explicit ServerMetrics(std::shared_ptr<prometheus::Registry> registry);

  /// Records one finished RPC. `method` is the full name "/pkg.Service/Method".
  void Record(const std::string& method, const std::string& code, double seconds);

  /// Interceptor factory to hand to grpc::ServerBuilder. Owned by the builder.
  std::unique_ptr<grpc::experimental::ServerInterceptorFactoryInterface> MakeInterceptorFactory();

  prometheus::Registry& registry() { return *registry_; }

 private:
  std::shared_ptr<prometheus::Registry> registry_;
  prometheus::Family<prometheus::Counter>& handled_;
  prometheus::Family<prometheus::Histogram>& handling_;
};

/// Starts an HTTP exposer serving `registry` at http://address/metrics. Port 0 picks a free
/// port; the bound address is returned through `bound_address`. UNAVAILABLE when it cannot bind.
absl::StatusOr<std::unique_ptr<prometheus::Exposer>> StartExposer(
    const std::string& address, std::shared_ptr<prometheus::Registry> registry,
    std::string* bound_address);

/// Stops an exposer promptly. civetweb's listener only notices the stop flag when its poll()
/// returns (up to 2 s), so this pokes the bound port until the exposer is gone.
void StopExposer(std::unique_ptr<prometheus::Exposer> exposer, const std::string& bound_address);

/// grpc::StatusCode -> "OK", "INVALID_ARGUMENT", ...
const char* StatusCodeName(int code);

}  // namespace cell::common
