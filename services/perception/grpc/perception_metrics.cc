#include "services/perception/grpc/perception_metrics.h"

#include "services/perception/grpc/convert.h"

namespace cell::perception {
namespace {

// Stage times: a sub-millisecond preprocessing step to a multi-second cold frame (target p50
// <= 100 ms for the whole call, targets.md).
const prometheus::Histogram::BucketBoundaries kStageBuckets = {
    0.0005, 0.001, 0.002, 0.005, 0.01, 0.02, 0.03, 0.05, 0.075, 0.1, 0.15, 0.2, 0.3, 0.5, 1, 2, 5};
// Pickable instances per detection (a bin holds up to 60 parts).
const prometheus::Histogram::BucketBoundaries kCountBuckets = {0, 1, 2, 3, 5, 8, 12, 20, 30, 60};
// Model builds: a cache hit in milliseconds to a cold PPF build of a large mesh.
const prometheus::Histogram::BucketBoundaries kBuildBuckets = {0.01, 0.05, 0.1, 0.25, 0.5, 1,
                                                               2,    5,    10,  30,   60};

}  // namespace

PerceptionMetrics::PerceptionMetrics(prometheus::Registry& registry)
    : stage_seconds_(prometheus::BuildHistogram()
                         .Name("cell_perception_stage_seconds")
                         .Help("Wall time of each DetectParts stage, s")
                         .Register(registry)),
      detections_(prometheus::BuildCounter()
                      .Name("cell_perception_detections_total")
                      .Help("DetectParts results by outcome")
                      .Register(registry)),
      instances_found_(prometheus::BuildHistogram()
                           .Name("cell_perception_instances_found")
                           .Help("Pickable instances per detection")
                           .Register(registry)),
      instances_(prometheus::BuildCounter()
                     .Name("cell_perception_instances_total")
                     .Help("Pickable instances found, by part type")
                     .Register(registry)),
      rejected_(prometheus::BuildCounter()
                    .Name("cell_perception_rejected_instances_total")
                    .Help("Instances found but rejected, by reason")
                    .Register(registry)),
      model_loads_(prometheus::BuildCounter()
                       .Name("cell_perception_model_loads_total")
                       .Help("Part models loaded, by whether the on-disk cache held them")
                       .Register(registry)),
      model_build_seconds_(prometheus::BuildHistogram()
                               .Name("cell_perception_model_build_seconds")
                               .Help("Wall time to load and build a part model, s")
                               .Register(registry)) {}

void PerceptionMetrics::RecordDetection(const DetectResult& result) {
  const StageSeconds& t = result.timings;
  for (auto [stage, seconds] :
       {std::pair{"preprocess", t.preprocess}, std::pair{"segmentation", t.segmentation},
        std::pair{"pose", t.pose}, std::pair{"refine", t.refine}, std::pair{"verify", t.verify},
        std::pair{"total", t.total}}) {
    stage_seconds_.Add({{"stage", stage}}, kStageBuckets).Observe(seconds);
  }
  detections_.Add({{"outcome", OutcomeLabel(result.outcome)}}).Increment();
  int pickable = 0;
  for (const Instance& instance : result.instances) {
    if (instance.rejection == Rejection::kNone) {
      ++pickable;
      instances_.Add({{"part_type", instance.part_type}}).Increment();
    } else {
      rejected_.Add({{"reason", RejectionLabel(instance.rejection)}}).Increment();
    }
  }
  instances_found_.Add({}, kCountBuckets).Observe(pickable);
}

void PerceptionMetrics::RecordModelLoad(const LoadedModel& loaded) {
  model_loads_.Add({{"cache", loaded.cache_hit ? "hit" : "miss"}}).Increment();
  model_build_seconds_.Add({}, kBuildBuckets).Observe(loaded.build_time_s);
}

}  // namespace cell::perception
