#include "services/motion/grpc/motion_service.h"

#include <algorithm>
#include <filesystem>
#include <utility>

#include "absl/strings/str_cat.h"
#include "services/common/core/status_macros.h"
#include "services/common/grpc/status.h"
#include "spdlog/spdlog.h"

namespace cell::motion {
namespace {

namespace mpb = ::cell::motion::v1;
using Clock = std::chrono::system_clock;

}  // namespace

// --- Deadlines ------------------------------------------------------------------------------

std::function<bool()> internal::StopOf(const grpc::ServerContext* context) {
  const Clock::time_point deadline = context->deadline();
  return [context, deadline] { return context->IsCancelled() || Clock::now() >= deadline; };
}

absl::Status internal::CallInterrupted(const grpc::ServerContext* context, const char* what) {
  if (Clock::now() >= context->deadline()) {
    return absl::DeadlineExceededError(
        absl::StrCat(what, ": the call's deadline passed before planning finished"));
  }
  if (context->IsCancelled()) {
    return absl::CancelledError(absl::StrCat(what, ": the call was cancelled"));
  }
  return absl::OkStatus();
}

absl::StatusOr<double> internal::PlanningBudget(double timeout_s, double configured_s,
                                                Clock::time_point deadline, Clock::time_point now) {
  if (deadline == Clock::time_point::max()) return timeout_s;  // no deadline
  if (now >= deadline) {
    return absl::DeadlineExceededError("the call's deadline passed before planning started");
  }
  if (timeout_s > 0) return timeout_s;
  using Seconds = std::chrono::duration<double>;
  const double remaining = Seconds(deadline - now).count();
  const double margin = std::clamp(MotionService::kDeadlineMarginFraction * remaining,
                                   Seconds(MotionService::kMinDeadlineMargin).count(),
                                   Seconds(MotionService::kMaxDeadlineMargin).count());
  // At least a millisecond: the core then reports TIMEOUT, where 0 (configured) could outlive
  // the call.
  return std::max(std::min(remaining - margin, configured_s), 1e-3);
}

absl::Status internal::ApplyDeadline(const grpc::ServerContext* context, double configured_s,
                                     PlanningOptions* options) {
  options->stop = StopOf(context);
  CELL_ASSIGN_OR_RETURN(options->timeout_s, PlanningBudget(options->timeout_s, configured_s,
                                                           context->deadline(), Clock::now()));
  return absl::OkStatus();
}

// --- Service --------------------------------------------------------------------------------

MotionService::MotionService(prometheus::Registry& registry) : metrics_(registry) {}

void MotionService::Attach(std::unique_ptr<MotionPlanner> planner) {
  CELL_DEMAND(planner != nullptr && planner_.load() == nullptr);
  const MotionPlannerConfig& config = planner->config();
  convert_context_.package_roots.clear();
  for (const std::string& path : {config.urdf_path, config.cell_path}) {
    if (!path.empty()) {
      convert_context_.package_roots.push_back(std::filesystem::path(path).parent_path().string());
    }
  }
  owned_ = std::move(planner);
  planner_.store(owned_.get());
}

absl::StatusOr<const MotionPlanner*> MotionService::Get() const {
  const MotionPlanner* planner = planner_.load();
  if (planner == nullptr) {
    return absl::UnavailableError(
        "the motion planner is loading (robot model, collision geometry); retry when SERVING");
  }
  return planner;
}

template <typename ProtoRequest, typename CoreRequest, typename Convert, typename Call>
grpc::Status MotionService::RunPlan(grpc::ServerContext* context, const char* request_label,
                                    const ProtoRequest& request, Convert convert, Call call,
                                    mpb::MotionPlan* out) {
  return common::ToGrpcStatus([&]() -> absl::Status {
    CELL_ASSIGN_OR_RETURN(const MotionPlanner* planner, Get());
    CELL_ASSIGN_OR_RETURN(CoreRequest core, convert(request, convert_context_));
    CELL_RETURN_IF_ERROR(
        internal::ApplyDeadline(context, planner->config().default_timeout_s, &core.options));
    absl::StatusOr<motion::Plan> plan = call(*planner, core);
    CELL_RETURN_IF_ERROR(internal::CallInterrupted(context, request_label));
    if (!plan.ok()) return plan.status();
    metrics_.RecordPlan(request_label, *plan);
    if (plan->outcome != Outcome::kSuccess) {
      spdlog::debug("{}: {} ({})", request_label, OutcomeLabel(plan->outcome), plan->reason);
    }
    PlanToProto(*plan, out);
    return absl::OkStatus();
  }());
}

grpc::Status MotionService::PlanToJoints(grpc::ServerContext* context,
                                         const mpb::PlanToJointsRequest* request,
                                         mpb::PlanToJointsResponse* response) {
  return RunPlan<mpb::PlanToJointsRequest, PlanToJointsRequest>(
      context, request_label::kPlanToJoints, *request, PlanToJointsFromProto,
      [](const MotionPlanner& p, const PlanToJointsRequest& r) { return p.PlanToJoints(r); },
      response->mutable_plan());
}

grpc::Status MotionService::PlanToPose(grpc::ServerContext* context,
                                       const mpb::PlanToPoseRequest* request,
                                       mpb::PlanToPoseResponse* response) {
  return RunPlan<mpb::PlanToPoseRequest, PlanToPoseRequest>(
      context, request_label::kPlanToPose, *request, PlanToPoseFromProto,
      [](const MotionPlanner& p, const PlanToPoseRequest& r) { return p.PlanToPose(r); },
      response->mutable_plan());
}

grpc::Status MotionService::PlanCartesian(grpc::ServerContext* context,
                                          const mpb::PlanCartesianRequest* request,
                                          mpb::PlanCartesianResponse* response) {
  double fraction = 0.0;
  const grpc::Status status = RunPlan<mpb::PlanCartesianRequest, PlanCartesianRequest>(
      context, request_label::kPlanCartesian, *request, PlanCartesianFromProto,
      [&fraction](const MotionPlanner& p, const PlanCartesianRequest& r) {
        return p.PlanCartesian(r, &fraction);
      },
      response->mutable_plan());
  if (status.ok()) response->set_fraction(fraction);
  return status;
}

grpc::Status MotionService::PlanPick(grpc::ServerContext* context,
                                     const mpb::PlanPickRequest* request,
                                     mpb::PlanPickResponse* response) {
  return RunPlan<mpb::PlanPickRequest, PlanPickRequest>(
      context, request_label::kPlanPick, *request, PlanPickFromProto,
      [](const MotionPlanner& p, const PlanPickRequest& r) { return p.PlanPick(r); },
      response->mutable_plan());
}

grpc::Status MotionService::PlanPlace(grpc::ServerContext* context,
                                      const mpb::PlanPlaceRequest* request,
                                      mpb::PlanPlaceResponse* response) {
  return RunPlan<mpb::PlanPlaceRequest, PlanPlaceRequest>(
      context, request_label::kPlanPlace, *request, PlanPlaceFromProto,
      [](const MotionPlanner& p, const PlanPlaceRequest& r) { return p.PlanPlace(r); },
      response->mutable_plan());
}

grpc::Status MotionService::ComputeIk(grpc::ServerContext* context,
                                      const mpb::ComputeIkRequest* request,
                                      mpb::ComputeIkResponse* response) {
  return common::ToGrpcStatus([&]() -> absl::Status {
    CELL_ASSIGN_OR_RETURN(const MotionPlanner* planner, Get());
    CELL_ASSIGN_OR_RETURN(const ComputeIkRequest core,
                          ComputeIkFromProto(*request, convert_context_));
    absl::StatusOr<ComputeIkResult> result = planner->ComputeIk(core);
    CELL_RETURN_IF_ERROR(internal::CallInterrupted(context, request_label::kComputeIk));
    if (!result.ok()) return result.status();
    metrics_.RecordIk(*result);
    ComputeIkResultToProto(*result, response);
    return absl::OkStatus();
  }());
}

grpc::Status MotionService::CheckTrajectory(grpc::ServerContext* context,
                                            const mpb::CheckTrajectoryRequest* request,
                                            mpb::CheckTrajectoryResponse* response) {
  return common::ToGrpcStatus([&]() -> absl::Status {
    CELL_ASSIGN_OR_RETURN(const MotionPlanner* planner, Get());
    CELL_ASSIGN_OR_RETURN(const CheckTrajectoryRequest core,
                          CheckTrajectoryFromProto(*request, convert_context_));
    absl::StatusOr<CheckTrajectoryResult> result = planner->CheckTrajectory(core);
    CELL_RETURN_IF_ERROR(internal::CallInterrupted(context, request_label::kCheckTrajectory));
    if (!result.ok()) return result.status();
    metrics_.RecordCheck(*result);
    CheckTrajectoryResultToProto(*result, response);
    return absl::OkStatus();
  }());
}

}  // namespace cell::motion
