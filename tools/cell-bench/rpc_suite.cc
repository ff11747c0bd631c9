// Suite `rpc`: cost of the common bootstrap on a unary call. An in-process CellServer (health,
// reflection, Admin, metrics interceptor: exactly what every service runs) on loopback TCP,
// called through the common client helper; reports round-trip latency percentiles.
#include <chrono>

#include "services/common/core/logging.h"
#include "services/common/grpc/client.h"
#include "services/common/grpc/server.h"
#include "tools/cell-bench/suite.h"

namespace cell::bench {
namespace {

struct RpcOptions {
  long calls = 2000;
  long warmup = 100;
};

int RunRpc(const RpcOptions& o, const CommonOptions&, Report& report) {
  if (o.calls < 1 || o.warmup < 0) {
    std::fprintf(stderr, "cell-bench rpc: --calls %ld must be >= 1, --warmup %ld >= 0\n", o.calls,
                 o.warmup);
    return 2;
  }
  (void)common::SetupLogging("cell-bench", "warn", "text");
  common::ServerMetrics metrics(std::make_shared<prometheus::Registry>());
  common::ProcessInfo info;
  info.service = "cell-bench";
  auto server = common::CellServer::Start("127.0.0.1:0", {}, &metrics, &info);
  if (!server.ok()) {
    std::fprintf(stderr, "cell-bench rpc: %s\n", std::string(server.status().message()).c_str());
    return 1;
  }
  (*server)->SetServing(true);
  auto stub = cell::admin::v1::Admin::NewStub(common::MakeChannel((*server)->address()));
  std::vector<double> us;
  us.reserve(o.calls);
  long failures = 0;
  for (long i = 0; i < o.warmup + o.calls; ++i) {
    const auto t0 = std::chrono::steady_clock::now();
    auto reply = common::Call(*stub, &cell::admin::v1::Admin::Stub::GetInfo, {});
    const auto t1 = std::chrono::steady_clock::now();
    if (!reply.ok()) ++failures;
    if (i >= o.warmup) {
      us.push_back(std::chrono::duration<double, std::micro>(t1 - t0).count());
      Progress("rpc", i - o.warmup + 1, o.calls);
    }
  }
  report.Set("calls", o.calls);
  report.Set("failures", failures);
  report.Set("rpc_us_p50", Percentile(us, 0.50));
  report.Set("rpc_us_p95", Percentile(us, 0.95));
  report.Set("rpc_us_p99", Percentile(us, 0.99));
  return failures == 0 ? 0 : 1;
}

}  // namespace

SuiteRun AddRpcSuite(CLI::App& suite) {
  auto o = std::make_shared<RpcOptions>();
  suite.add_option("--calls", o->calls, "measured calls")->capture_default_str();
  suite.add_option("--warmup", o->warmup, "calls before measuring")->capture_default_str();
  return [o](const CommonOptions& c, Report& r) { return RunRpc(*o, c, r); };
}

}  // namespace cell::bench
