#include "services/grasp/grpc/grasp_metrics.h"

#include "services/grasp/grpc/convert.h"

namespace cell::grasp {
namespace {

// A cached bin scene with reachability skipped in a millisecond to a cluttered bin with
// several IK batches through the motion service (targets.md: p50 <= 20 ms).
const prometheus::Histogram::BucketBoundaries kPlanBuckets = {
    0.001, 0.002, 0.005, 0.01, 0.015, 0.02, 0.03, 0.05, 0.075, 0.1, 0.2, 0.5, 1, 2, 5};

}  // namespace

GraspMetrics::GraspMetrics(prometheus::Registry& registry)
    : plan_seconds_(
          prometheus::BuildHistogram()
              .Name("cell_grasp_plan_seconds")
              .Help("Wall time of a PlanGrasps or PlanPlacement call the core answered, s")
              .Register(registry)),
      candidates_(prometheus::BuildCounter()
                      .Name("cell_grasp_candidates_total")
                      .Help("Grasp candidates generated, by source")
                      .Register(registry)),
      rejected_(prometheus::BuildCounter()
                    .Name("cell_grasp_rejected_total")
                    .Help("Grasp candidates rejected, by the first check they failed")
                    .Register(registry)),
      returned_(prometheus::BuildCounter()
                    .Name("cell_grasp_returned_total")
                    .Help("Grasps returned")
                    .Register(registry)
                    .Add({})),
      no_grasp_(prometheus::BuildCounter()
                    .Name("cell_grasp_no_grasp_total")
                    .Help("PlanGrasps calls answered NO_GRASP (the supervisor shakes the bin)")
                    .Register(registry)
                    .Add({})),
      placements_(prometheus::BuildCounter()
                      .Name("cell_grasp_placements_total")
                      .Help("PlanPlacement results by outcome")
                      .Register(registry)) {}

void GraspMetrics::RecordPlanGrasps(const PlanGraspsOut& result, double seconds) {
  plan_seconds_.Add({{"rpc", "PlanGrasps"}}, kPlanBuckets).Observe(seconds);
  for (const auto& [source, count] : result.candidates_by_source) {
    candidates_.Add({{"source", SourceLabel(source)}}).Increment(count);
  }
  for (const auto& [reason, count] : result.rejection_counts) {
    if (count > 0) rejected_.Add({{"reason", RejectionLabel(reason)}}).Increment(count);
  }
  returned_.Increment(static_cast<double>(result.grasps.size()));
  if (!result.ok) no_grasp_.Increment();
}

void GraspMetrics::RecordPlacement(const PlacementOut& result, double seconds) {
  plan_seconds_.Add({{"rpc", "PlanPlacement"}}, kPlanBuckets).Observe(seconds);
  placements_.Add({{"outcome", result.ok ? "ok" : "no_placement"}}).Increment();
}

}  // namespace cell::grasp
