#include "services/supervisor/grpc/supervisor_service.h"

#include <set>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "services/common/grpc/status.h"
#include "services/supervisor/grpc/convert.h"
#include "spdlog/spdlog.h"

namespace cell::supervisor {
namespace {

using common::ToGrpcStatus;

// One log line per event (steps at debug): the supervisor's record of what it did and why.
void LogEvent(const Event& e) {
  struct V {
    void operator()(const StateChanged& s) const {
      spdlog::info("state {} -> {}{}{}{}", StateName(s.previous), StateName(s.state),
                   s.command != Command::kUndefined
                       ? absl::StrCat(" (", CommandName(s.command), " by ", s.user, ")")
                       : "",
                   s.stop_reason.message.empty() ? "" : ": ", s.stop_reason.message);
    }
    void operator()(const ModeChanged& m) const {
      spdlog::info("mode {} -> {} by {}", ModeName(m.previous), ModeName(m.mode), m.user);
    }
    void operator()(const StepChanged& s) const {
      spdlog::debug("cycle {} step {} (previous {:.2f} s)", s.cycle_id, StepName(s.step),
                    s.previous_step_duration_s);
    }
    void operator()(const PickResult& p) const {
      spdlog::info("cycle {} pick {} {}: {}", p.cycle_id, p.attempt, PickKindName(p.result),
                   p.reason);
    }
    void operator()(const CycleResult& c) const {
      spdlog::info("cycle {} {} in {:.1f} s (compute {:.2f} s, {} picks, {} recoveries){}{}",
                   c.cycle_id,
                   c.result == CycleKind::kSucceeded ? "SUCCEEDED"
                   : c.result == CycleKind::kFailed  ? "FAILED"
                                                     : "INTERRUPTED",
                   c.duration_s, c.compute_s, c.pick_attempts, c.recoveries,
                   c.reason.empty() ? "" : ": ", c.reason);
    }
    void operator()(const AlarmEvent& a) const {
      const char* what = a.transition == AlarmTransition::kRaised         ? "raised"
                         : a.transition == AlarmTransition::kAcknowledged ? "acknowledged"
                                                                          : "cleared";
      if (a.transition == AlarmTransition::kRaised) {
        spdlog::warn("alarm {} {} (code {}, {}): {}", a.alarm.alarm_id, what, a.alarm.code,
                     a.alarm.source, a.alarm.message);
      } else {
        spdlog::info("alarm {} {}", a.alarm.alarm_id, what);
      }
    }
    void operator()(const RecoveryEvent& r) const {
      spdlog::info("recovery {} {} {}: {} -> {}{}", r.recovery_id, RecoveryTierName(r.tier),
                   r.phase == RecoveryPhase::kStarted     ? "started"
                   : r.phase == RecoveryPhase::kSucceeded ? "succeeded"
                                                          : "failed",
                   r.cause, r.action,
                   r.duration_s > 0 ? absl::StrFormat(" after %.1f s", r.duration_s) : "");
    }
    void operator()(const StatusMarker&) const {}
  };
  std::visit(V{}, e.body);
}

grpc::Status NotBuilt(const char* what) {
  return grpc::Status(grpc::StatusCode::UNIMPLEMENTED,
                      absl::StrCat(what, " is not built yet (issue 7, items 7-8)"));
}

}  // namespace

SupervisorService::SupervisorService(Supervisor& core, prometheus::Registry& registry)
    : core_(core), metrics_(registry) {
  metrics_thread_ = std::thread([this] { MetricsLoop(); });
}

SupervisorService::~SupervisorService() { Shutdown(); }

void SupervisorService::Shutdown() {
  shutdown_ = true;
  if (metrics_thread_.joinable()) metrics_thread_.join();
}

void SupervisorService::MetricsLoop() {
  uint64_t seen = 0;
  while (!shutdown_) {
    const std::vector<Event> events = core_.events().Read(seen, 1024, absl::Milliseconds(500),
                                                          [this] { return shutdown_.load(); });
    for (const Event& e : events) {
      LogEvent(e);
      metrics_.Observe(e);
      seen = e.sequence;
    }
    metrics_.Update(core_.Status());
  }
}

grpc::Status SupervisorService::SendCommand(grpc::ServerContext*,
                                            const v1::SendCommandRequest* request,
                                            v1::SendCommandResponse* response) {
  const absl::StatusOr<Command> c = CommandFromProto(request->command(), "command");
  if (!c.ok()) return ToGrpcStatus(c.status());
  const auto r = core_.SendCommand(*c, request->user(), request->reason());
  if (!r.ok()) return ToGrpcStatus(r.status());
  response->set_previous_state(static_cast<v1::PackmlState>(r->first));
  response->set_state(static_cast<v1::PackmlState>(r->second));
  return grpc::Status::OK;
}

grpc::Status SupervisorService::SetMode(grpc::ServerContext*, const v1::SetModeRequest* request,
                                        v1::SetModeResponse* response) {
  const absl::StatusOr<Mode> m = ModeFromProto(request->mode(), "mode");
  if (!m.ok()) return ToGrpcStatus(m.status());
  const auto r = core_.SetMode(*m, request->user());
  if (!r.ok()) return ToGrpcStatus(r.status());
  response->set_previous_mode(static_cast<v1::PackmlMode>(r->first));
  response->set_mode(static_cast<v1::PackmlMode>(r->second));
  return grpc::Status::OK;
}

grpc::Status SupervisorService::GetStatus(grpc::ServerContext*, const v1::GetStatusRequest*,
                                          v1::GetStatusResponse* response) {
  *response->mutable_status() = ToProto(core_.Status());
  return grpc::Status::OK;
}

grpc::Status SupervisorService::WatchEvents(grpc::ServerContext* context,
                                            const v1::WatchEventsRequest* request,
                                            grpc::ServerWriter<v1::Event>* writer) {
  std::set<EventKind> kinds;
  for (int i = 0; i < request->kinds_size(); ++i) {
    const absl::StatusOr<EventKind> k =
        EventKindFromProto(request->kinds(i), absl::StrCat("kinds[", i, "]").c_str());
    if (!k.ok()) return ToGrpcStatus(k.status());
    kinds.insert(*k);
  }
  if (kinds.empty()) {
    for (int k = 1; k <= 8; ++k) {
      if (k != static_cast<int>(EventKind::kStepChanged)) kinds.insert(static_cast<EventKind>(k));
    }
  }
  auto snapshot = [this](uint64_t sequence, bool gap) {
    const StatusSnapshot s = core_.Status();
    Event e;
    e.sequence = sequence;
    e.stamp = s.stamp;
    e.gap = gap;
    e.body = StatusMarker{};
    return ToProto(e, &s);
  };
  uint64_t after = request->after_sequence();
  if (after == 0) after = core_.events().last_sequence();
  if (request->send_status_first() && !writer->Write(snapshot(after, false))) {
    return grpc::Status::OK;
  }
  auto stop = [this, context] { return shutdown_.load() || context->IsCancelled(); };
  while (!stop()) {
    const std::vector<Event> events = core_.events().Read(after, 256, absl::Seconds(1), stop);
    for (const Event& e : events) {
      after = e.sequence;
      if (e.gap) {
        // Events were dropped for this reader: a fresh snapshot tells it where the cell is.
        if (!writer->Write(snapshot(e.sequence, true))) return grpc::Status::OK;
      }
      if (kinds.count(KindOf(e.body)) == 0) continue;
      if (!writer->Write(ToProto(e, nullptr))) return grpc::Status::OK;
    }
  }
  return context->IsCancelled() ? grpc::Status(grpc::StatusCode::CANCELLED, "client cancelled")
                                : grpc::Status::OK;
}

grpc::Status SupervisorService::AcknowledgeAlarm(grpc::ServerContext*,
                                                 const v1::AcknowledgeAlarmRequest* request,
                                                 v1::AcknowledgeAlarmResponse* response) {
  const absl::StatusOr<Alarm> a =
      core_.AcknowledgeAlarm(request->alarm_id(), request->user(), request->comment());
  if (!a.ok()) return ToGrpcStatus(a.status());
  *response->mutable_alarm() = ToProto(*a);
  return grpc::Status::OK;
}

grpc::Status SupervisorService::RunCycles(grpc::ServerContext*, const v1::RunCyclesRequest* request,
                                          v1::RunCyclesResponse* response) {
  const auto r =
      core_.RunCycles(request->cycles(), request->stop_when_bin_empty(), request->user());
  if (!r.ok()) return ToGrpcStatus(r.status());
  response->set_run_id(r->first);
  response->set_state(static_cast<v1::PackmlState>(r->second));
  return grpc::Status::OK;
}

grpc::Status SupervisorService::GetTaskPlanSchema(grpc::ServerContext*,
                                                  const v1::GetTaskPlanSchemaRequest*,
                                                  v1::GetTaskPlanSchemaResponse*) {
  return NotBuilt("GetTaskPlanSchema (task plans)");
}
grpc::Status SupervisorService::ValidateTaskPlan(grpc::ServerContext*,
                                                 const v1::ValidateTaskPlanRequest*,
                                                 v1::ValidateTaskPlanResponse*) {
  return NotBuilt("ValidateTaskPlan (task plans)");
}
grpc::Status SupervisorService::ExecuteTaskPlan(grpc::ServerContext*,
                                                const v1::ExecuteTaskPlanRequest*,
                                                grpc::ServerWriter<v1::TaskPlanProgress>*) {
  return NotBuilt("ExecuteTaskPlan (task plans)");
}
grpc::Status SupervisorService::PlanTask(grpc::ServerContext*, const v1::PlanTaskRequest*,
                                         v1::PlanTaskResponse*) {
  return NotBuilt("PlanTask (task plans from a chat endpoint)");
}
grpc::Status SupervisorService::ListRecordings(grpc::ServerContext*,
                                               const v1::ListRecordingsRequest*,
                                               v1::ListRecordingsResponse*) {
  return NotBuilt("ListRecordings (the flight recorder)");
}
grpc::Status SupervisorService::Replay(grpc::ServerContext*, const v1::ReplayRequest*,
                                       v1::ReplayResponse*) {
  return NotBuilt("Replay (the flight recorder)");
}

}  // namespace cell::supervisor
