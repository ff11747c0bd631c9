#include "services/motion/grpc/motion_metrics.h"

#include "services/motion/grpc/convert.h"

namespace cell::motion {
namespace {

// Planning times span sub-millisecond joint moves to multi-second picks.
const prometheus::Histogram::BucketBoundaries kSecondsBuckets = {
    0.0005, 0.001, 0.002, 0.005, 0.01, 0.02, 0.05, 0.1, 0.2, 0.5, 1, 2, 5, 10, 30};
// Robot time of a plan: a short Cartesian lift to a long transfer.
const prometheus::Histogram::BucketBoundaries kDurationBuckets = {0.1, 0.25, 0.5, 1,  1.5, 2,  3,
                                                                  4,   6,    8,   12, 20,  30, 60};
// Duration over the time-optimal lower bound (targets.md: p50 <= 1.3).
const prometheus::Histogram::BucketBoundaries kRatioBuckets = {1.0, 1.05, 1.1, 1.2, 1.3, 1.4,
                                                               1.5, 1.75, 2.0, 3.0, 5.0, 10.0};

}  // namespace

MotionMetrics::MotionMetrics(prometheus::Registry& registry)
    : planning_seconds_(prometheus::BuildHistogram()
                            .Name("cell_motion_planning_seconds")
                            .Help("Wall time of a motion request in the planner core, s")
                            .Register(registry)),
      outcomes_(prometheus::BuildCounter()
                    .Name("cell_motion_outcomes_total")
                    .Help("Results of motion requests by request type and outcome")
                    .Register(registry)),
      trajectory_duration_(prometheus::BuildHistogram()
                               .Name("cell_motion_trajectory_duration_seconds")
                               .Help("Robot time of successful plans, s")
                               .Register(registry)),
      over_lower_bound_(prometheus::BuildHistogram()
                            .Name("cell_motion_duration_over_lower_bound")
                            .Help("Duration of successful plans over their time-optimal lower "
                                  "bound under the joint limits")
                            .Register(registry)) {}

void MotionMetrics::RecordOutcome(const std::string& request, const std::string& outcome) {
  outcomes_.Add({{"request", request}, {"outcome", outcome}}).Increment();
}

void MotionMetrics::RecordPlan(const std::string& request, const Plan& plan) {
  planning_seconds_.Add({{"request", request}}, kSecondsBuckets).Observe(plan.planning_time_s);
  RecordOutcome(request, OutcomeLabel(plan.outcome));
  if (plan.outcome != Outcome::kSuccess) return;
  trajectory_duration_.Add({{"request", request}}, kDurationBuckets).Observe(plan.duration_s);
  if (plan.lower_bound_s > 0) {
    over_lower_bound_.Add({{"request", request}}, kRatioBuckets)
        .Observe(plan.duration_s / plan.lower_bound_s);
  }
}

void MotionMetrics::RecordIk(const ComputeIkResult& result) {
  planning_seconds_.Add({{"request", request_label::kComputeIk}}, kSecondsBuckets)
      .Observe(result.compute_time_s);
  for (const IkResultOut& r : result.results) {
    RecordOutcome(request_label::kComputeIk, OutcomeLabel(r.outcome));
  }
}

void MotionMetrics::RecordCheck(const CheckTrajectoryResult& result) {
  planning_seconds_.Add({{"request", request_label::kCheckTrajectory}}, kSecondsBuckets)
      .Observe(result.check_time_s);
  RecordOutcome(request_label::kCheckTrajectory, result.valid ? "valid" : "invalid");
}

}  // namespace cell::motion
