#pragma once
// Service-specific Prometheus metrics of cell-motion, registered on the registry the common
// bootstrap exposes at /metrics (next to grpc_server_handled_total and
// grpc_server_handling_seconds):
//   cell_motion_planning_seconds{request}               histogram, wall time of the core call
//   cell_motion_outcomes_total{request,outcome}         counter, one per result (per IK target)
//   cell_motion_trajectory_duration_seconds{request}    histogram, robot time of SUCCESS plans
//   cell_motion_duration_over_lower_bound{request}      histogram, duration / time-optimal bound
// `request` is plan_to_joints, plan_to_pose, plan_cartesian, plan_pick, plan_place, compute_ik
// or check_trajectory; `outcome` is a PlanOutcome name in lower case without its prefix
// ("success", "no_path", ...), or "valid" / "invalid" for check_trajectory. Requests refused
// with an error status are not counted here (grpc_server_handled_total has their code).
//
// Thread safety: thread-safe (prometheus-cpp families and metrics are).

#include <string>

#include "prometheus/counter.h"
#include "prometheus/family.h"
#include "prometheus/histogram.h"
#include "prometheus/registry.h"
#include "services/motion/core/motion_planner.h"

namespace cell::motion {

/// Values of the `request` label.
namespace request_label {
inline constexpr char kPlanToJoints[] = "plan_to_joints";
inline constexpr char kPlanToPose[] = "plan_to_pose";
inline constexpr char kPlanCartesian[] = "plan_cartesian";
inline constexpr char kPlanPick[] = "plan_pick";
inline constexpr char kPlanPlace[] = "plan_place";
inline constexpr char kComputeIk[] = "compute_ik";
inline constexpr char kCheckTrajectory[] = "check_trajectory";
}  // namespace request_label

class MotionMetrics {
 public:
  /// Registers the four families on `registry`, which must outlive this object.
  explicit MotionMetrics(prometheus::Registry& registry);

  /// A plan returned by the core (any outcome): time, outcome, and for SUCCESS the trajectory
  /// duration and its ratio to the lower bound (when the bound is > 0).
  void RecordPlan(const std::string& request, const Plan& plan);
  void RecordIk(const ComputeIkResult& result);
  void RecordCheck(const CheckTrajectoryResult& result);

 private:
  void RecordOutcome(const std::string& request, const std::string& outcome);

  prometheus::Family<prometheus::Histogram>& planning_seconds_;
  prometheus::Family<prometheus::Counter>& outcomes_;
  prometheus::Family<prometheus::Histogram>& trajectory_duration_;
  prometheus::Family<prometheus::Histogram>& over_lower_bound_;
};

}  // namespace cell::motion
