#pragma once
// Service-specific Prometheus metrics of cell-grasp, registered on the registry the common
// bootstrap exposes at /metrics (next to grpc_server_handled_total and
// grpc_server_handling_seconds):
//   cell_grasp_plan_seconds{rpc}              histogram, wall time of a planning call the core
//                                             answered: PlanGrasps, PlanPlacement
//   cell_grasp_candidates_total{source}       counter, candidates generated: annotation,
//                                             model_sampled, model_free
//   cell_grasp_rejected_total{reason}         counter, candidates rejected by reason
//                                             (collision_bin_wall, slip_torque, unreachable, ...)
//   cell_grasp_returned_total                 counter, grasps returned
//   cell_grasp_no_grasp_total                 counter, PlanGrasps answered NO_GRASP
//   cell_grasp_placements_total{outcome}      counter, PlanPlacement results: ok, no_placement
// Requests refused with an error status are not counted here (grpc_server_handled_total has
// their code).
//
// Thread safety: thread-safe (prometheus-cpp families and metrics are).

#include "prometheus/counter.h"
#include "prometheus/family.h"
#include "prometheus/histogram.h"
#include "prometheus/registry.h"
#include "services/grasp/core/placement.h"
#include "services/grasp/core/planner.h"

namespace cell::grasp {

class GraspMetrics {
 public:
  /// Registers the families on `registry`, which must outlive this object.
  explicit GraspMetrics(prometheus::Registry& registry);

  /// A PlanGrasps result of the core and the call's wall time, s.
  void RecordPlanGrasps(const PlanGraspsOut& result, double seconds);
  /// A PlanPlacement result of the core and the call's wall time, s.
  void RecordPlacement(const PlacementOut& result, double seconds);

 private:
  prometheus::Family<prometheus::Histogram>& plan_seconds_;
  prometheus::Family<prometheus::Counter>& candidates_;
  prometheus::Family<prometheus::Counter>& rejected_;
  prometheus::Counter& returned_;
  prometheus::Counter& no_grasp_;
  prometheus::Family<prometheus::Counter>& placements_;
};

}  // namespace cell::grasp
