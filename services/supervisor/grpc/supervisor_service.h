#pragma once
// gRPC adapter of the supervisor core: cell.supervisor.v1.Supervisor over
// cell::supervisor::Supervisor (validate, convert, call the core, convert back, map the
// status), and the metrics thread that feeds the supervisor's Prometheus metrics from its event
// log and status. Task plans, PlanTask, the flight recorder and Replay are not built yet and
// answer UNIMPLEMENTED naming what is missing.
//
// WatchEvents streams until the client cancels or the server shuts down.
//
// Thread safety: thread-safe (the core is).

#include <atomic>
#include <memory>
#include <thread>

#include "cell/supervisor/v1/supervisor.grpc.pb.h"
#include "prometheus/registry.h"
#include "services/supervisor/core/supervisor.h"
#include "services/supervisor/grpc/supervisor_metrics.h"

namespace cell::supervisor {

class SupervisorService final : public v1::Supervisor::Service {
 public:
  /// `core` must outlive the service. Registers the metrics on `registry` (which must outlive
  /// the service too) and starts the metrics thread.
  SupervisorService(Supervisor& core, prometheus::Registry& registry);
  ~SupervisorService() override;
  /// Ends open WatchEvents streams and the metrics thread (before the server shuts down).
  void Shutdown();

  grpc::Status SendCommand(grpc::ServerContext* context, const v1::SendCommandRequest* request,
                           v1::SendCommandResponse* response) override;
  grpc::Status SetMode(grpc::ServerContext* context, const v1::SetModeRequest* request,
                       v1::SetModeResponse* response) override;
  grpc::Status GetStatus(grpc::ServerContext* context, const v1::GetStatusRequest* request,
                         v1::GetStatusResponse* response) override;
  grpc::Status WatchEvents(grpc::ServerContext* context, const v1::WatchEventsRequest* request,
                           grpc::ServerWriter<v1::Event>* writer) override;
  grpc::Status AcknowledgeAlarm(grpc::ServerContext* context,
                                const v1::AcknowledgeAlarmRequest* request,
                                v1::AcknowledgeAlarmResponse* response) override;
  grpc::Status RunCycles(grpc::ServerContext* context, const v1::RunCyclesRequest* request,
                         v1::RunCyclesResponse* response) override;

  grpc::Status GetTaskPlanSchema(grpc::ServerContext* context,
                                 const v1::GetTaskPlanSchemaRequest* request,
                                 v1::GetTaskPlanSchemaResponse* response) override;
  grpc::Status ValidateTaskPlan(grpc::ServerContext* context,
                                const v1::ValidateTaskPlanRequest* request,
                                v1::ValidateTaskPlanResponse* response) override;
  grpc::Status ExecuteTaskPlan(grpc::ServerContext* context,
                               const v1::ExecuteTaskPlanRequest* request,
                               grpc::ServerWriter<v1::TaskPlanProgress>* writer) override;
  grpc::Status PlanTask(grpc::ServerContext* context, const v1::PlanTaskRequest* request,
                        v1::PlanTaskResponse* response) override;
  grpc::Status ListRecordings(grpc::ServerContext* context,
                              const v1::ListRecordingsRequest* request,
                              v1::ListRecordingsResponse* response) override;
  grpc::Status Replay(grpc::ServerContext* context, const v1::ReplayRequest* request,
                      v1::ReplayResponse* response) override;

 private:
  void MetricsLoop();

  Supervisor& core_;
  SupervisorMetrics metrics_;
  std::atomic<bool> shutdown_{false};
  std::thread metrics_thread_;
};

}  // namespace cell::supervisor
