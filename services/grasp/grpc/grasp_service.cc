#include "services/grasp/grpc/grasp_service.h"

#include <algorithm>
#include <optional>
#include <utility>

#include "absl/strings/str_cat.h"
#include "services/common/core/status_macros.h"
#include "services/common/grpc/client.h"
#include "services/common/grpc/status.h"
#include "spdlog/spdlog.h"

namespace cell::grasp {
namespace {

using Clock = std::chrono::system_clock;

double SecondsSince(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

}  // namespace

// --- Helpers --------------------------------------------------------------------------------

std::function<bool()> internal::StopOf(const grpc::ServerContext* context) {
  const Clock::time_point deadline = context->deadline();
  return [context, deadline] { return context->IsCancelled() || Clock::now() >= deadline; };
}

absl::Status internal::CallInterrupted(const grpc::ServerContext* context, const char* what) {
  if (Clock::now() >= context->deadline()) {
    return absl::DeadlineExceededError(
        absl::StrCat(what, ": the call's deadline passed before the result was ready"));
  }
  if (context->IsCancelled()) {
    return absl::CancelledError(absl::StrCat(what, ": the call was cancelled"));
  }
  return absl::OkStatus();
}

std::vector<uint32_t> internal::TargetLabels(const PlanGraspsIn& in) {
  std::vector<uint32_t> labels;
  for (const PartIn& p : in.parts) {
    const bool target =
        in.target_instance_ids.empty()
            ? p.pickable
            : std::find(in.target_instance_ids.begin(), in.target_instance_ids.end(),
                        p.instance_id) != in.target_instance_ids.end();
    if (target && p.cloud_label != 0) labels.push_back(p.cloud_label);
  }
  return labels;
}

// --- Service --------------------------------------------------------------------------------

GraspService::GraspService(prometheus::Registry& registry, GraspServiceOptions options)
    : options_(std::move(options)),
      motion_(motion::v1::MotionPlanner::NewStub(
          common::MakeChannel(options_.reachability.motion_address))),
      metrics_(registry) {}

void GraspService::Attach(std::unique_ptr<GraspPlanner> planner,
                          std::unique_ptr<model::CellDescription> cell,
                          std::unique_ptr<model::RobotModel> robot,
                          std::optional<Eigen::VectorXd> carry_default) {
  CELL_DEMAND(planner != nullptr && loaded_.load() == nullptr);
  owned_ = std::make_unique<Loaded>();
  owned_->planner = std::move(planner);
  owned_->cell = std::move(cell);
  owned_->robot = std::move(robot);
  owned_->carry_default = std::move(carry_default);
  loaded_.store(owned_.get());
}

absl::StatusOr<const GraspService::Loaded*> GraspService::Get() const {
  const Loaded* loaded = loaded_.load();
  if (loaded == nullptr) {
    return absl::UnavailableError(
        "the grasp planner is loading (part library, model grasps); retry when SERVING");
  }
  return loaded;
}

ConvertContext GraspService::Context(const Loaded& loaded) const {
  ConvertContext c{&loaded.planner->parts(), &loaded.planner->config().grippers, loaded.cell.get(),
                   loaded.robot.get(), loaded.carry_default ? &*loaded.carry_default : nullptr};
  c.tcp_link = options_.tcp_link;
  return c;
}

Clock::time_point GraspService::MotionDeadline(const grpc::ServerContext* context) const {
  const Clock::time_point fallback = Clock::now() + options_.motion_timeout;
  return std::min(context->deadline(), fallback);
}

grpc::Status GraspService::PlanGrasps(grpc::ServerContext* context,
                                      const v1::PlanGraspsRequest* request,
                                      v1::PlanGraspsResponse* response) {
  return common::ToGrpcStatus([&]() -> absl::Status {
    CELL_ASSIGN_OR_RETURN(const Loaded* loaded, Get());
    CELL_ASSIGN_OR_RETURN(PlanGraspsIn in, PlanGraspsFromProto(*request, Context(*loaded)));
    std::optional<MotionReachability> reachability;
    if (!request->options().skip_reachability()) {
      reachability.emplace(*motion_, options_.reachability, request->start(), request->scene(),
                           &request->scene_cloud(), internal::TargetLabels(in),
                           MotionDeadline(context));
      in.reachability = &*reachability;
    }
    in.stop = internal::StopOf(context);
    const auto t0 = std::chrono::steady_clock::now();
    core_calls_.fetch_add(1);
    absl::StatusOr<PlanGraspsOut> result = loaded->planner->PlanGrasps(in);
    const double seconds = SecondsSince(t0);
    CELL_RETURN_IF_ERROR(internal::CallInterrupted(context, "PlanGrasps"));
    if (!result.ok()) return result.status();
    metrics_.RecordPlanGrasps(*result, seconds);
    spdlog::debug("PlanGrasps: {} ({} of {} candidates returned, {} IK calls, {:.1f} ms)",
                  result->message, result->grasps.size(), result->candidates_generated,
                  reachability ? reachability->calls() : 0, 1e3 * seconds);
    for (size_t i = 0; i < result->grasps.size() && spdlog::should_log(spdlog::level::debug); ++i) {
      const Candidate& g = result->grasps[i];
      const Eigen::Vector3d p = g.X_B_T_grasp.translation();
      spdlog::debug(
          "  g{}: {} on {} at ({:.4f}, {:.4f}, {:.4f}) in base, width {:.1f} mm, open "
          "{:.1f} mm, score {:.3f}",
          i, g.name, g.instance_id, p.x(), p.y(), p.z(), 1e3 * g.grasp_width, 1e3 * g.open_width,
          g.score);
    }
    PlanGraspsOutToProto(*result, loaded->planner->config().close_speed, response);
    return absl::OkStatus();
  }());
}

grpc::Status GraspService::PlanPlacement(grpc::ServerContext* context,
                                         const v1::PlanPlacementRequest* request,
                                         v1::PlanPlacementResponse* response) {
  return common::ToGrpcStatus([&]() -> absl::Status {
    CELL_ASSIGN_OR_RETURN(const Loaded* loaded, Get());
    CELL_ASSIGN_OR_RETURN(GraspPlanner::PlacementIn in,
                          PlanPlacementFromProto(*request, Context(*loaded)));
    std::optional<MotionReachability> reachability;
    if (!request->options().skip_reachability()) {
      reachability.emplace(*motion_, options_.reachability, request->start(), request->scene(),
                           /*cloud=*/nullptr, std::vector<uint32_t>{}, MotionDeadline(context));
      in.reachability = &*reachability;
    }
    const auto t0 = std::chrono::steady_clock::now();
    core_calls_.fetch_add(1);
    absl::StatusOr<PlacementOut> result = loaded->planner->PlanPlacement(in);
    const double seconds = SecondsSince(t0);
    CELL_RETURN_IF_ERROR(internal::CallInterrupted(context, "PlanPlacement"));
    if (!result.ok()) return result.status();
    metrics_.RecordPlacement(*result, seconds);
    spdlog::debug("PlanPlacement {}: {} ({:.1f} ms)", request->part_type(),
                  result->ok ? "ok" : result->message, 1e3 * seconds);
    PlacementOutToProto(*result, response);
    response->set_planning_time_s(seconds);
    return absl::OkStatus();
  }());
}

}  // namespace cell::grasp
