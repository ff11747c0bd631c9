#include "services/common/grpc/admin_service.h"

#include <unistd.h>

#include "absl/strings/str_cat.h"
#include "services/common/core/logging.h"
#include "spdlog/spdlog.h"

namespace cell::common {

grpc::Status AdminService::GetInfo(grpc::ServerContext*, const cell::admin::v1::GetInfoRequest*,
                                   cell::admin::v1::GetInfoResponse* response) {
  response->set_service(info_->service);
  response->set_version(CELL_VERSION);
  response->set_build(absl::StrCat(CELL_BUILD_TYPE, ", ", CELL_COMPILER));
  response->set_pid(getpid());
  response->set_uptime_s(
      std::chrono::duration<double>(std::chrono::steady_clock::now() - info_->started).count());
  response->set_grpc_address(info_->grpc_address);
  response->set_metrics_address(info_->metrics_address);
  response->set_config_yaml(info_->config_yaml);
  response->set_log_level(LogLevelName(spdlog::default_logger()->level()));
  response->set_health(info_->serving.load() ? "SERVING" : "NOT_SERVING");
  return grpc::Status::OK;
}

grpc::Status AdminService::SetLogLevel(grpc::ServerContext*,
                                       const cell::admin::v1::SetLogLevelRequest* request,
                                       cell::admin::v1::SetLogLevelResponse* response) {
  auto level = ParseLogLevel(request->level());
  if (!level.ok()) {
    return grpc::Status(grpc::StatusCode::INVALID_ARGUMENT,
                        absl::StrCat("field level: ", level.status().message()));
  }
  response->set_previous_level(LogLevelName(spdlog::default_logger()->level()));
  spdlog::default_logger()->set_level(*level);
  response->set_level(LogLevelName(*level));
  spdlog::info("log level set to {} (was {})", response->level(), response->previous_level());
  return grpc::Status::OK;
}

}  // namespace cell::common
