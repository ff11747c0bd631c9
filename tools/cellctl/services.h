#pragma once
// The cell's services as cellctl sees them: id, default address, API names.

#include <string>
#include <vector>

namespace cell::cellctl {

struct ServiceAddress {
  std::string id;       ///< "perception"
  std::string address;  ///< host:port of its gRPC server
};

/// The seven services in start-up order, at their default ports on 127.0.0.1.
std::vector<ServiceAddress> DefaultServices();

}  // namespace cell::cellctl
