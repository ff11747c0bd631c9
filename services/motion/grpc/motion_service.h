#pragma once
// gRPC adapter of the motion planner: cell.motion.v1.MotionPlanner implemented by calling
// cell::motion::MotionPlanner (validate and convert the request, call the core, convert the
// result back, map the status, record metrics). The service is stateless: a refused request
// changes nothing.
//
// Deadlines: the call's deadline and cancellation enter the core as PlanningOptions::stop.
// PlanningOptions.timeout_s = 0 gives the core a budget ending shortly before the call's
// deadline (kDeadlineMargin), or the configured default_timeout_s for a call without one.
// When the call's deadline passed (or the client cancelled) by the time the core returns, the
// RPC answers DEADLINE_EXCEEDED (CANCELLED), never a plan; running out of the request's own
// budget is the OK outcome TIMEOUT.
//
// Thread safety: thread-safe (gRPC calls it from many threads; the core is immutable).

#include <atomic>
#include <chrono>
#include <memory>

#include "absl/status/statusor.h"
#include "cell/motion/v1/motion.grpc.pb.h"
#include "grpcpp/grpcpp.h"
#include "prometheus/registry.h"
#include "services/motion/core/motion_planner.h"
#include "services/motion/grpc/convert.h"
#include "services/motion/grpc/motion_metrics.h"

namespace cell::motion {

class MotionService final : public v1::MotionPlanner::Service {
 public:
  /// Budget kept between the end of planning and the call's deadline for timeout_s = 0: this
  /// fraction of the remaining time, clamped to [kMinDeadlineMargin, kMaxDeadlineMargin].
  static constexpr double kDeadlineMarginFraction = 0.1;
  static constexpr std::chrono::milliseconds kMinDeadlineMargin{20};
  static constexpr std::chrono::milliseconds kMaxDeadlineMargin{500};

  /// Registers the motion metrics on `registry` (which must outlive the service). Every RPC
  /// answers UNAVAILABLE until Attach().
  explicit MotionService(prometheus::Registry& registry);

  /// Takes the loaded planner (once).
  void Attach(std::unique_ptr<MotionPlanner> planner);

  grpc::Status PlanToJoints(grpc::ServerContext* context, const v1::PlanToJointsRequest* request,
                            v1::PlanToJointsResponse* response) override;
  grpc::Status PlanToPose(grpc::ServerContext* context, const v1::PlanToPoseRequest* request,
                          v1::PlanToPoseResponse* response) override;
  grpc::Status PlanCartesian(grpc::ServerContext* context, const v1::PlanCartesianRequest* request,
                             v1::PlanCartesianResponse* response) override;
  grpc::Status PlanPick(grpc::ServerContext* context, const v1::PlanPickRequest* request,
                        v1::PlanPickResponse* response) override;
  grpc::Status PlanPlace(grpc::ServerContext* context, const v1::PlanPlaceRequest* request,
                         v1::PlanPlaceResponse* response) override;
  grpc::Status ComputeIk(grpc::ServerContext* context, const v1::ComputeIkRequest* request,
                         v1::ComputeIkResponse* response) override;
  grpc::Status CheckTrajectory(grpc::ServerContext* context,
                               const v1::CheckTrajectoryRequest* request,
                               v1::CheckTrajectoryResponse* response) override;

 private:
  /// The planner; UNAVAILABLE while the service loads.
  absl::StatusOr<const MotionPlanner*> Get() const;
  /// Converts, plans and fills `out` for the five planning RPCs.
  template <typename ProtoRequest, typename CoreRequest, typename Convert, typename Call>
  grpc::Status RunPlan(grpc::ServerContext* context, const char* request_label,
                       const ProtoRequest& request, Convert convert, Call call,
                       v1::MotionPlan* out);

  std::unique_ptr<MotionPlanner> owned_;
  ConvertContext convert_context_;  // written before planner_ is published
  std::atomic<const MotionPlanner*> planner_{nullptr};
  MotionMetrics metrics_;
};

namespace internal {

/// The stop predicate of a call: cancelled, or its deadline has passed.
std::function<bool()> StopOf(const grpc::ServerContext* context);
/// DEADLINE_EXCEEDED or CANCELLED naming `what` when the call is over, else OK.
absl::Status CallInterrupted(const grpc::ServerContext* context, const char* what);
/// The core's timeout_s for a request's timeout_s: its own value when > 0; for 0 the configured
/// budget `configured_s`, cut short shortly before the call's deadline (`deadline` =
/// time_point::max() for a call without one). DEADLINE_EXCEEDED when the deadline has passed
/// at `now`.
absl::StatusOr<double> PlanningBudget(double timeout_s, double configured_s,
                                      std::chrono::system_clock::time_point deadline,
                                      std::chrono::system_clock::time_point now);
/// Sets options->stop and options->timeout_s (PlanningBudget) for the call.
absl::Status ApplyDeadline(const grpc::ServerContext* context, double configured_s,
                           PlanningOptions* options);

}  // namespace internal
}  // namespace cell::motion
