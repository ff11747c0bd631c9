#pragma once
// For a service whose core is not built yet: registers the generated base services of its APIs,
// whose every RPC answers UNIMPLEMENTED (never canned data), so that the API is already visible
// through reflection and health, and integrators see an honest "not built yet".

#include <memory>
#include <tuple>
#include <vector>

#include "services/common/grpc/server.h"

namespace cell::common {

template <typename... Apis>
class NotBuiltYet final : public ServiceImpl {
 public:
  std::vector<RegisteredService> Services() override {
    return std::apply(
        [](auto&... s) {
          return std::vector<RegisteredService>{
              RegisteredService{&s, std::remove_reference_t<decltype(s)>::service_full_name()}...};
        },
        services_);
  }

 private:
  template <typename Api>
  struct Base : Api::Service {
    static const char* service_full_name() { return Api::service_full_name(); }
  };
  std::tuple<Base<Apis>...> services_;
};

/// `.create = CreateNotBuiltYet<cell::perception::v1::Perception>()`
template <typename... Apis>
auto CreateNotBuiltYet() {
  return [](const Config&,
            std::shared_ptr<prometheus::Registry>) -> absl::StatusOr<std::unique_ptr<ServiceImpl>> {
    return std::make_unique<NotBuiltYet<Apis...>>();
  };
}

}  // namespace cell::common
