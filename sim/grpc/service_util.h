#pragma once
// Internal helpers of the simulator's gRPC handlers: status mapping, the stop predicate built
// from a ServerContext, and the safety gate of every call that moves something.

#include <chrono>
#include <string>

#include "absl/status/status.h"
#include "absl/strings/str_cat.h"
#include "cell/common/v1/safety.pb.h"
#include "grpcpp/grpcpp.h"
#include "services/common/grpc/status.h"
#include "sim/core/robot_sim.h"
#include "sim/grpc/convert.h"

namespace cell::sim::internal {

/// Runs a handler body returning absl::Status and maps it to grpc::Status.
template <typename F>
grpc::Status Run(F&& f) {
  return common::ToGrpcStatus(f());
}

/// The caller gives up when the call is cancelled or its deadline has passed.
inline StopPredicate StopOf(grpc::ServerContext* context) {
  return [context] {
    return context->IsCancelled() || std::chrono::system_clock::now() >= context->deadline();
  };
}

/// Why a blocking call ended early: the client cancelled, or its deadline passed.
inline absl::Status Interrupted(grpc::ServerContext* context, const std::string& what) {
  if (std::chrono::system_clock::now() >= context->deadline()) {
    return absl::DeadlineExceededError(absl::StrCat(what, ": the call's deadline passed"));
  }
  return absl::CancelledError(absl::StrCat(what, ": the call was cancelled"));
}

/// Maps the core's "stop predicate fired" (DEADLINE_EXCEEDED) to the context's reason.
inline absl::Status MapInterrupted(const absl::Status& status, grpc::ServerContext* context,
                                   const std::string& what) {
  if (status.code() == absl::StatusCode::kDeadlineExceeded && StopOf(context)()) {
    return Interrupted(context, absl::StrCat(what, " (", status.message(), ")"));
  }
  return status;
}

/// Every call that moves something is refused during a safety stop or the watchdog retreat,
/// naming the safety status (robot.proto).
inline absl::Status CheckMayMove(const RobotSim& sim) {
  const SafetySnapshot s = sim.Safety();
  if (!s.stopped && !s.retreating) return absl::OkStatus();
  return absl::FailedPreconditionError(absl::StrCat(
      "safety status ", common::v1::SafetyStatus_Name(SafetyStatusOf(s)), " (", s.reason, ")",
      s.stopped ? ": a person must call ResetSafety before the robot moves again"
                : ": the robot retreats to the safe pose"));
}

/// The fixture's part-present sensor.
inline bool FixturePartPresent(const RobotSim& sim) {
  for (const PartTruthValue& p : sim.Truth().parts) {
    if (p.location == PartLocationKind::kFixture) return true;
  }
  return false;
}

}  // namespace cell::sim::internal
