#include "services/supervisor/grpc/supervisor_metrics.h"

#include <string>

#include "absl/strings/ascii.h"

namespace cell::supervisor {
namespace {

// Cycle times: the targets are 12-20 s (targets.md); a cycle with recoveries takes minutes.
const prometheus::Histogram::BucketBoundaries kCycleBuckets = {5,  8,  10, 12, 14, 16,  18,  20, 25,
                                                               30, 35, 45, 60, 90, 120, 180, 300};
const prometheus::Histogram::BucketBoundaries kComputeBuckets = {
    0.01, 0.02, 0.05, 0.1, 0.2, 0.3, 0.5, 0.75, 1, 1.5, 2, 3, 5, 10};
const prometheus::Histogram::BucketBoundaries kRecoveryBuckets = {0.1, 0.5, 1,  2,   5,   10,
                                                                  15,  30,  60, 120, 300, 900};

std::string Lower(const char* s) { return absl::AsciiStrToLower(s); }

const char* CycleLabel(CycleKind k) {
  switch (k) {
    case CycleKind::kSucceeded:
      return "succeeded";
    case CycleKind::kFailed:
      return "failed";
    case CycleKind::kInterrupted:
      return "interrupted";
    case CycleKind::kUnspecified:
      break;
  }
  return "unspecified";
}

const char* SeverityLabel(AlarmSeverity s) {
  switch (s) {
    case AlarmSeverity::kInfo:
      return "info";
    case AlarmSeverity::kWarning:
      return "warning";
    case AlarmSeverity::kError:
      return "error";
    case AlarmSeverity::kCritical:
      return "critical";
    case AlarmSeverity::kUnspecified:
      break;
  }
  return "unspecified";
}

}  // namespace

SupervisorMetrics::SupervisorMetrics(prometheus::Registry& registry)
    : cycle_duration_(prometheus::BuildHistogram()
                          .Name("cell_cycle_duration_seconds")
                          .Help("Load cycle time, pick start to cycle start pressed, robot time, "
                                "succeeded cycles")
                          .Register(registry)),
      cycle_compute_(prometheus::BuildHistogram()
                         .Name("cell_cycle_compute_seconds")
                         .Help("Wall time of the planning calls of a cycle, by stage (cycle step; "
                               "stage=\"total\" for the whole cycle)")
                         .Register(registry)),
      cycles_(prometheus::BuildCounter()
                  .Name("cell_cycles_total")
                  .Help("Cycles ended, by result")
                  .Register(registry)),
      picks_(prometheus::BuildCounter()
                 .Name("cell_picks_total")
                 .Help("Pick attempts, by result and reason")
                 .Register(registry)),
      packml_state_(prometheus::BuildGauge()
                        .Name("cell_packml_state")
                        .Help("PackML state (PackTags StateCurrent: 2 STOPPED, 4 IDLE, 6 EXECUTE, "
                              "9 ABORTED, 11 HELD, 5 SUSPENDED, 17 COMPLETE, ...)")
                        .Register(registry)
                        .Add({})),
      recoveries_(prometheus::BuildCounter()
                      .Name("cell_recoveries_total")
                      .Help("Recoveries started, by tier and cause")
                      .Register(registry)),
      recovery_duration_(prometheus::BuildHistogram()
                             .Name("cell_recovery_duration_seconds")
                             .Help("Wall time from a recovery's start to its end, by tier")
                             .Register(registry)),
      parts_(prometheus::BuildGauge()
                 .Name("cell_parts")
                 .Help("Parts the supervisor believes at each location (bin: its estimate)")
                 .Register(registry)),
      alarms_(prometheus::BuildGauge()
                  .Name("cell_alarms_active")
                  .Help("Active alarms, by severity")
                  .Register(registry)) {
  for (const char* r : {"succeeded", "failed", "interrupted"}) cycles_.Add({{"result", r}});
}

void SupervisorMetrics::Observe(const Event& event) {
  if (const auto* c = std::get_if<CycleResult>(&event.body)) {
    cycles_.Add({{"result", CycleLabel(c->result)}}).Increment();
    if (c->result == CycleKind::kSucceeded) {
      cycle_duration_.Add({{"part_type", c->part_type}}, kCycleBuckets).Observe(c->duration_s);
    }
    cycle_compute_.Add({{"stage", "total"}}, kComputeBuckets).Observe(c->compute_s);
    for (const auto& [step, s] : c->compute_by_step) {
      cycle_compute_.Add({{"stage", Lower(StepName(step))}}, kComputeBuckets).Observe(s);
    }
  } else if (const auto* p = std::get_if<PickResult>(&event.body)) {
    const bool ok = p->result == PickKind::kSucceeded;
    picks_
        .Add({{"result", ok ? "succeeded" : "failed"},
              {"reason", ok ? "none" : Lower(PickKindName(p->result))}})
        .Increment();
  } else if (const auto* r = std::get_if<RecoveryEvent>(&event.body)) {
    if (r->phase == RecoveryPhase::kStarted) {
      recoveries_.Add({{"tier", RecoveryTierName(r->tier)}, {"cause", r->cause}}).Increment();
    } else {
      recovery_duration_.Add({{"tier", RecoveryTierName(r->tier)}}, kRecoveryBuckets)
          .Observe(r->duration_s);
    }
  } else if (const auto* s = std::get_if<StateChanged>(&event.body)) {
    packml_state_.Set(static_cast<double>(s->state));
  }
}

void SupervisorMetrics::Update(const StatusSnapshot& status) {
  packml_state_.Set(static_cast<double>(status.state));
  for (const auto& [location, count] : status.part_counts) {
    parts_.Add({{"location", LocationName(location)}}).Set(count);
  }
  std::map<AlarmSeverity, int> active;
  for (AlarmSeverity s : {AlarmSeverity::kInfo, AlarmSeverity::kWarning, AlarmSeverity::kError,
                          AlarmSeverity::kCritical}) {
    active[s] = 0;
  }
  for (const Alarm& a : status.alarms) {
    if (a.active) ++active[a.severity];
  }
  for (const auto& [severity, n] : active) {
    alarms_.Add({{"severity", SeverityLabel(severity)}}).Set(n);
  }
}

}  // namespace cell::supervisor
