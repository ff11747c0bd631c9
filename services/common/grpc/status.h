#pragma once
// absl::Status <-> grpc::Status. The code sets are the same (style.md §5).

#include "absl/status/status.h"
#include "grpcpp/support/status.h"

namespace cell::common {

grpc::Status ToGrpcStatus(const absl::Status& status);
absl::Status FromGrpcStatus(const grpc::Status& status);

}  // namespace cell::common
