#pragma once
// gRPC adapter of the grasp planner core: cell.grasp.v1.GraspPlanner implemented by calling
// cell::grasp::GraspPlanner (validate and convert the request, bind the reachability check to
// the motion service, call the core, convert the result back, map the status, record metrics).
// The service is stateless: a refused request reaches neither the core nor the motion service.
//
// Loading: every RPC answers UNAVAILABLE until Attach() hands over the loaded planner (the
// bootstrap reports SERVING only after that).
//
// Reachability: unless the request's options.skip_reachability, a MotionReachability bound to
// the request (start state, planning scene plus the scene cloud as occupancy) asks the motion
// service at motion_address; UNAVAILABLE naming it when it does not answer.
//
// Deadlines: the call's deadline and cancellation enter the core as the stop predicate and
// bound every ComputeIk call (a call without a deadline: motion_timeout for all its ComputeIk
// calls together, from the call's start). When the
// deadline passed (or the client cancelled) by the time the core returns, the RPC answers
// DEADLINE_EXCEEDED (CANCELLED), never a partial result.
//
// Thread safety: thread-safe (gRPC calls it from many threads; the core is immutable).

#include <atomic>
#include <chrono>
#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <optional>
#include <string>

#include "absl/status/statusor.h"
#include "cell/grasp/v1/grasp.grpc.pb.h"
#include "cell/motion/v1/motion.grpc.pb.h"
#include "grpcpp/grpcpp.h"
#include "prometheus/registry.h"
#include "services/common/model/cell_description.h"
#include "services/grasp/core/planner.h"
#include "services/grasp/grpc/convert.h"
#include "services/grasp/grpc/grasp_metrics.h"
#include "services/grasp/grpc/motion_reachability.h"

namespace cell::grasp {

struct GraspServiceOptions {
  /// The motion service's address and the IK options of the reachability check.
  MotionReachabilityOptions reachability;
  /// Budget of each ComputeIk of a call without a deadline.
  std::chrono::milliseconds motion_timeout{5000};
  /// The gripper's TCP frame in the robot model (forward kinematics of the carry posture).
  std::string tcp_link = "tcp";
};

class GraspService final : public v1::GraspPlanner::Service {
 public:
  /// Registers the grasp metrics on `registry` (which must outlive the service) and opens the
  /// channel to reachability.motion_address (connected lazily). Every RPC answers UNAVAILABLE
  /// until Attach().
  GraspService(prometheus::Registry& registry, GraspServiceOptions options);

  /// Takes the loaded planner and the cell description it was built with (once), and
  /// optionally the robot with its configured carry posture (actuated order): the slip check
  /// then follows the hand to the carry posture (CarryOrientation).
  void Attach(std::unique_ptr<GraspPlanner> planner, std::unique_ptr<model::CellDescription> cell,
              std::unique_ptr<model::RobotModel> robot = nullptr,
              std::optional<Eigen::VectorXd> carry_default = std::nullopt);

  grpc::Status PlanGrasps(grpc::ServerContext* context, const v1::PlanGraspsRequest* request,
                          v1::PlanGraspsResponse* response) override;
  grpc::Status PlanPlacement(grpc::ServerContext* context, const v1::PlanPlacementRequest* request,
                             v1::PlanPlacementResponse* response) override;

  /// Requests that reached the core (tests: a refused request never does).
  uint64_t core_calls() const { return core_calls_.load(); }

 private:
  struct Loaded {
    std::unique_ptr<GraspPlanner> planner;
    std::unique_ptr<model::CellDescription> cell;
    std::unique_ptr<model::RobotModel> robot;
    std::optional<Eigen::VectorXd> carry_default;
  };
  /// The loaded planner; UNAVAILABLE while the service loads.
  absl::StatusOr<const Loaded*> Get() const;
  ConvertContext Context(const Loaded& loaded) const;
  /// The ComputeIk deadline of a call.
  std::chrono::system_clock::time_point MotionDeadline(const grpc::ServerContext* context) const;

  GraspServiceOptions options_;
  std::unique_ptr<motion::v1::MotionPlanner::Stub> motion_;
  std::unique_ptr<Loaded> owned_;
  std::atomic<const Loaded*> loaded_{nullptr};
  std::atomic<uint64_t> core_calls_{0};
  GraspMetrics metrics_;
};

namespace internal {

/// The stop predicate of a call: cancelled, or its deadline has passed.
std::function<bool()> StopOf(const grpc::ServerContext* context);
/// DEADLINE_EXCEEDED or CANCELLED naming `what` when the call is over, else OK.
absl::Status CallInterrupted(const grpc::ServerContext* context, const char* what);
/// The cloud labels of the parts a request grasps (its targets, else every pickable part).
std::vector<uint32_t> TargetLabels(const PlanGraspsIn& in);

}  // namespace internal
}  // namespace cell::grasp
