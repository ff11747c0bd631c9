#pragma once
// Service-specific Prometheus metrics of cell-perception, registered on the registry the common
// bootstrap exposes at /metrics (next to grpc_server_handled_total and
// grpc_server_handling_seconds):
//   cell_perception_stage_seconds{stage}            histogram, wall time of each DetectParts
//                                                   stage: preprocess, segmentation, pose,
//                                                   refine, verify, total
//   cell_perception_detections_total{outcome}       counter, one per detection: ok,
//                                                   no_part_found, none_pickable
//   cell_perception_instances_found                 histogram, pickable instances per detection
//   cell_perception_instances_total{part_type}      counter, pickable instances found
//   cell_perception_rejected_instances_total{reason} counter, rejected instances by reason
//                                                   (low_score, occluded, covered, ...)
//   cell_perception_model_loads_total{cache}        counter, part models loaded: hit or miss
//   cell_perception_model_build_seconds             histogram, wall time of a model load
// Requests refused with an error status are not counted here (grpc_server_handled_total has
// their code).
//
// Thread safety: thread-safe (prometheus-cpp families and metrics are).

#include "prometheus/counter.h"
#include "prometheus/family.h"
#include "prometheus/histogram.h"
#include "prometheus/registry.h"
#include "services/perception/core/detector.h"
#include "services/perception/core/part_model.h"

namespace cell::perception {

class PerceptionMetrics {
 public:
  /// Registers the families on `registry`, which must outlive this object.
  explicit PerceptionMetrics(prometheus::Registry& registry);

  /// A detection the core returned: its stage times, outcome, pickable instances per type
  /// and rejected instances by reason (all of them, also when the response omits them).
  void RecordDetection(const DetectResult& result);
  void RecordModelLoad(const LoadedModel& loaded);

 private:
  prometheus::Family<prometheus::Histogram>& stage_seconds_;
  prometheus::Family<prometheus::Counter>& detections_;
  prometheus::Family<prometheus::Histogram>& instances_found_;
  prometheus::Family<prometheus::Counter>& instances_;
  prometheus::Family<prometheus::Counter>& rejected_;
  prometheus::Family<prometheus::Counter>& model_loads_;
  prometheus::Family<prometheus::Histogram>& model_build_seconds_;
};

}  // namespace cell::perception
