#pragma once
// Real service processes for the port's integration test: each binary of the build's bin/
// ($CELL_BIN_DIR, else ../bin next to the test binary) started on a free port with its
// config/<service>.yaml and --ready-file, as tests/integration/cellctl_detect_test.sh does.
// Stopped with SIGTERM (SIGKILL after 10 s) when destroyed.
//
// Thread safety: none.
#include <memory>
#include <string>
#include <vector>

#include "absl/status/statusor.h"

namespace cell::supervisor::testing {

/// The repository root ($CELL_SOURCE_DIR, else above the test binary's build folder).
std::string SourceDir();
/// The build's bin/ ($CELL_BIN_DIR, else next to the test binary's folder).
std::string BinDir();

class ServiceProcess {
 public:
  /// Starts `binary` (in BinDir()) with --config <SourceDir()>/config/<config>, gRPC and
  /// metrics on port 0, a ready file, and `args`; returns once the ready file names the port
  /// (at most `timeout_s`). The log goes to `log_dir`/<binary>.log (appended to). `grpc_port`
  /// > 0 listens there instead of on a free port (a restart keeps its address).
  static absl::StatusOr<std::unique_ptr<ServiceProcess>> Start(
      const std::string& binary, const std::string& config, const std::vector<std::string>& args,
      const std::string& log_dir, double timeout_s = 180.0, int grpc_port = 0);
  ~ServiceProcess();
  ServiceProcess(const ServiceProcess&) = delete;
  ServiceProcess& operator=(const ServiceProcess&) = delete;

  std::string address() const { return "127.0.0.1:" + std::to_string(port_); }
  int port() const { return port_; }
  /// SIGKILL, as a crash: no shutdown, no goodbye to its peers. Returns once it is gone.
  void Kill();
  const std::string& log_path() const { return log_path_; }
  /// The last `bytes` of the log (for failure messages).
  std::string LogTail(size_t bytes = 3000) const;

 private:
  ServiceProcess() = default;
  int pid_ = -1;
  int port_ = 0;
  std::string log_path_;
};

/// A loopback port nothing listens on (bound, read and closed).
int ClosedPort();

}  // namespace cell::supervisor::testing
