#include "services/common/grpc/server.h"

#include <pthread.h>
#include <signal.h>
#include <unistd.h>

#include <cstdio>
#include <fstream>
#include <iostream>

#include "absl/strings/str_cat.h"
#include "grpc/health/v1/health.pb.h"
#include "grpcpp/ext/proto_server_reflection_plugin.h"
#include "grpcpp/health_check_service_interface.h"
#include "nlohmann/json.hpp"
#include "services/common/core/command_line.h"
#include "services/common/core/logging.h"
#include "services/common/core/status_macros.h"
#include "services/common/grpc/admin_service.h"
#include "services/common/grpc/client.h"
#include "services/common/grpc/metrics.h"
#include "spdlog/spdlog.h"

extern char** environ;

namespace cell::common {
namespace {

int PortOf(const std::string& address) {
  return std::atoi(address.substr(address.rfind(':') + 1).c_str());
}

absl::Status WriteReadyFile(const std::string& path, const ProcessInfo& info) {
  const nlohmann::json j = {
      {"service", info.service},
      {"pid", static_cast<int64_t>(getpid())},
      {"grpc_address", info.grpc_address},
      {"grpc_port", PortOf(info.grpc_address)},
      {"metrics_address", info.metrics_address},
      {"metrics_port", info.metrics_address.empty() ? 0 : PortOf(info.metrics_address)}};
  const std::string tmp = absl::StrCat(path, ".tmp.", getpid());
  {
    std::ofstream out(tmp);
    out << j.dump() << "\n";
    if (!out) return absl::UnavailableError(absl::StrCat("cannot write ready file ", tmp));
  }
  if (std::rename(tmp.c_str(), path.c_str()) != 0) {
    return absl::UnavailableError(absl::StrCat("cannot rename ready file to ", path));
  }
  return absl::OkStatus();
}

}  // namespace

absl::StatusOr<std::unique_ptr<CellServer>> CellServer::Start(
    const std::string& address, std::vector<RegisteredService> services, ServerMetrics* metrics,
    ProcessInfo* info) {
  static const bool plugins = [] {
    grpc::EnableDefaultHealthCheckService(true);
    grpc::reflection::InitProtoReflectionServerBuilderPlugin();
    // Keep the health messages' descriptors linked, so reflection can describe Health.
    return grpc::health::v1::HealthCheckRequest::descriptor() != nullptr;
  }();
  CELL_DEMAND(plugins);
  std::unique_ptr<CellServer> cell(new CellServer());
  cell->info_ = info;
  cell->admin_ = std::make_unique<AdminService>(info);
  grpc::ServerBuilder builder;
  int bound_port = 0;
  builder.AddListeningPort(address, grpc::InsecureServerCredentials(), &bound_port);
  builder.SetMaxReceiveMessageSize(kMaxMessageBytes);
  builder.SetMaxSendMessageSize(kMaxMessageBytes);
  builder.RegisterService(cell->admin_.get());
  cell->names_.push_back(cell::admin::v1::Admin::service_full_name());
  for (const RegisteredService& s : services) {
    builder.RegisterService(s.service);
    cell->names_.push_back(s.full_name);
  }
  std::vector<std::unique_ptr<grpc::experimental::ServerInterceptorFactoryInterface>> factories;
  factories.push_back(metrics->MakeInterceptorFactory());
  builder.experimental().SetInterceptorCreators(std::move(factories));
  cell->server_ = builder.BuildAndStart();
  if (cell->server_ == nullptr || bound_port == 0) {
    return absl::UnavailableError(
        absl::StrCat("cannot listen on ", address, " (address in use or not local?)"));
  }
  cell->address_ = absl::StrCat(address.substr(0, address.rfind(':')), ":", bound_port);
  info->grpc_address = cell->address_;
  cell->SetServing(false);
  return cell;
}

CellServer::~CellServer() {
  if (server_ != nullptr) {
    server_->Shutdown(std::chrono::system_clock::now());
    server_->Wait();
  }
}

void CellServer::SetServing(bool serving) {
  info_->serving = serving;
  grpc::HealthCheckServiceInterface* health = server_->GetHealthCheckService();
  if (health == nullptr) return;
  health->SetServingStatus(serving);
  for (const auto& name : names_) health->SetServingStatus(name, serving);
}

void CellServer::Shutdown(std::chrono::system_clock::time_point deadline) {
  SetServing(false);
  server_->Shutdown(deadline);
  server_->Wait();
}

ConfigSchema CommonSchema(const ServiceDefinition& d) {
  ConfigSchema schema;
  schema
      .Address("grpc_address", absl::StrCat("127.0.0.1:", d.default_grpc_port),
               "gRPC listen address host:port (port 0 picks a free port)")
      .Address("metrics_address", absl::StrCat("127.0.0.1:", d.default_metrics_port),
               "Prometheus /metrics listen address host:port; empty disables metrics",
               /*allow_empty=*/true)
      .Enum("log_level", "info", {"trace", "debug", "info", "warn", "error", "critical", "off"},
            "log level")
      .Enum("log_format", "text", {"text", "json"}, "log format")
      .String("ready_file", "", "file written with the bound ports once the service is SERVING")
      .Double("shutdown_deadline_s", 5.0, 0.0, 300.0,
              "on SIGTERM, time given to calls in flight before they are cancelled, in seconds");
  if (d.add_options) d.add_options(schema);
  return schema;
}

int RunService(int argc, char** argv, const ServiceDefinition& definition) {
  // Block the shutdown signals before any thread exists, so every thread inherits the mask
  // and the main thread receives them in sigwait() below.
  sigset_t stop_signals;
  sigemptyset(&stop_signals);
  sigaddset(&stop_signals, SIGTERM);
  sigaddset(&stop_signals, SIGINT);
  pthread_sigmask(SIG_BLOCK, &stop_signals, nullptr);

  const std::string program = absl::StrCat("cell-", definition.id);
  const ConfigSchema schema = CommonSchema(definition);
  const ServiceCommandLine cli =
      ParseServiceCommandLine(argc, argv, program, definition.description, schema, environ);
  if (cli.exit_code >= 0) return cli.exit_code;

  absl::StatusOr<Config> config = LoadConfig(schema, cli.sources);
  if (!config.ok()) {
    std::cerr << program << ": " << config.status().message() << "\n";
    return 2;
  }
  if (absl::Status s = SetupLogging(definition.id, config->GetString("log_level"),
                                    config->GetString("log_format"));
      !s.ok()) {
    std::cerr << program << ": " << s.message() << "\n";
    return 2;
  }

  auto registry = std::make_shared<prometheus::Registry>();
  absl::StatusOr<std::unique_ptr<ServiceImpl>> impl = definition.create(*config, registry);
  if (!impl.ok()) {
    std::cerr << program << ": " << impl.status().message() << "\n";
    return impl.status().code() == absl::StatusCode::kInvalidArgument ? 2 : 1;
  }

  ProcessInfo info;
  info.service = definition.id;
  info.config_yaml = config->ToYaml();

  ServerMetrics metrics(registry);
  std::unique_ptr<prometheus::Exposer> exposer;
  if (!config->GetString("metrics_address").empty()) {
    auto started =
        StartExposer(config->GetString("metrics_address"), registry, &info.metrics_address);
    if (!started.ok()) {
      spdlog::critical("{}", started.status().message());
      return 1;
    }
    exposer = std::move(*started);
  }

  absl::StatusOr<std::unique_ptr<CellServer>> server =
      CellServer::Start(config->GetString("grpc_address"), (*impl)->Services(), &metrics, &info);
  if (!server.ok()) {
    spdlog::critical("{}", server.status().message());
    return 1;
  }
  spdlog::info("listening on {} (metrics {}), loading", info.grpc_address,
               info.metrics_address.empty() ? "off" : info.metrics_address);

  if (absl::Status s = (*impl)->Load(); !s.ok()) {
    spdlog::critical("loading failed: {}", s.message());
    return 1;
  }
  (*server)->SetServing(true);
  if (const std::string& ready = config->GetString("ready_file"); !ready.empty()) {
    if (absl::Status s = WriteReadyFile(ready, info); !s.ok()) {
      spdlog::critical("{}", s.message());
      return 1;
    }
  }
  spdlog::info("SERVING");

  int signal_number = 0;
  sigwait(&stop_signals, &signal_number);
  spdlog::info("signal {}: NOT_SERVING, shutting down", signal_number);
  const auto deadline =
      std::chrono::system_clock::now() +
      std::chrono::duration_cast<std::chrono::system_clock::duration>(
          std::chrono::duration<double>(config->GetDouble("shutdown_deadline_s")));
  (*server)->Shutdown(deadline);
  (*impl)->Shutdown();
  StopExposer(std::move(exposer), info.metrics_address);
  spdlog::info("stopped");
  spdlog::default_logger()->flush();
  return 0;
}

}  // namespace cell::common
