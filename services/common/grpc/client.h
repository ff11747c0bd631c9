#pragma once
// Client side of the cell's gRPC calls: channels with the 64 MiB message limit, and calls that
// always carry a deadline (architecture.md §6).
//
// Thread safety: channels and stubs are thread-safe; a ClientContext is per call.

#include <chrono>
#include <memory>
#include <string>

#include "absl/status/statusor.h"
#include "grpcpp/grpcpp.h"
#include "services/common/grpc/status.h"

namespace cell::common {

inline constexpr int kMaxMessageBytes = 64 * 1024 * 1024;

/// Insecure channel to host:port with the cell's message limits.
std::shared_ptr<grpc::Channel> MakeChannel(const std::string& address);

struct CallOptions {
  std::chrono::milliseconds timeout{5000};  ///< deadline relative to now; must be > 0
  bool wait_for_ready = false;              ///< queue the call while the peer is not up
};

/// Sets the deadline (and wait-for-ready) on a fresh context.
void PrepareContext(grpc::ClientContext& context, const CallOptions& options);

/// Unary call with a deadline: `Call(stub, &Stub::GetInfo, request, options)`.
template <typename Stub, typename Request, typename Response>
absl::StatusOr<Response> Call(Stub& stub,
                              grpc::Status (Stub::*method)(grpc::ClientContext*, const Request&,
                                                           Response*),
                              const Request& request, const CallOptions& options = {}) {
  grpc::ClientContext context;
  PrepareContext(context, options);
  Response response;
  const grpc::Status status = (stub.*method)(&context, request, &response);
  if (!status.ok()) return FromGrpcStatus(status);
  return response;
}

}  // namespace cell::common
