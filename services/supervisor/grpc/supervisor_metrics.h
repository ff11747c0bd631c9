#pragma once
// The supervisor's Prometheus metrics, fed from its events and status:
//   cell_cycle_duration_seconds{part_type}     histogram, robot time, succeeded cycles
//   cell_cycle_compute_seconds{stage}          histogram, wall, per cycle and stage (the cycle
//                                              step that called the planning services), and
//                                              stage="total"
//   cell_cycles_total{result}                  succeeded, failed, interrupted
//   cell_picks_total{result,reason}            result succeeded|failed, reason the PickResult
//                                              kind in lower case ("none" for a success)
//   cell_packml_state                          PackTags StateCurrent number
//   cell_recoveries_total{tier,cause}          started recoveries
//   cell_recovery_duration_seconds{tier}       histogram, wall, ended recoveries
//   cell_parts{location}                       believed parts per location (bin: estimate)
//   cell_alarms_active{severity}               active alarms
//
// Thread safety: Observe() and Update() from one thread (the service's metrics thread).

#include "prometheus/counter.h"
#include "prometheus/gauge.h"
#include "prometheus/histogram.h"
#include "prometheus/registry.h"
#include "services/supervisor/core/supervisor.h"

namespace cell::supervisor {

class SupervisorMetrics {
 public:
  explicit SupervisorMetrics(prometheus::Registry& registry);
  /// One event from the supervisor's log.
  void Observe(const Event& event);
  /// Gauges from a status snapshot.
  void Update(const StatusSnapshot& status);

 private:
  prometheus::Family<prometheus::Histogram>& cycle_duration_;
  prometheus::Family<prometheus::Histogram>& cycle_compute_;
  prometheus::Family<prometheus::Counter>& cycles_;
  prometheus::Family<prometheus::Counter>& picks_;
  prometheus::Gauge& packml_state_;
  prometheus::Family<prometheus::Counter>& recoveries_;
  prometheus::Family<prometheus::Histogram>& recovery_duration_;
  prometheus::Family<prometheus::Gauge>& parts_;
  prometheus::Family<prometheus::Gauge>& alarms_;
};

}  // namespace cell::supervisor
