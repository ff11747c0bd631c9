#include "services/perception/grpc/perception_service.h"

#include <algorithm>
#include <chrono>
#include <utility>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_join.h"
#include "services/common/core/status_macros.h"
#include "services/common/grpc/status.h"
#include "spdlog/spdlog.h"

namespace cell::perception {
namespace {

using Clock = std::chrono::system_clock;

std::string LoadedTypes(const ModelLibrary& library) {
  std::vector<std::string> names;
  for (const auto& m : library.List()) names.push_back(m->part_type);
  return names.empty() ? "none" : absl::StrJoin(names, ", ");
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

std::vector<Eigen::Vector3d> internal::GraspApproaches(const model::PartType& part) {
  std::vector<Eigen::Vector3d> out;
  for (const model::GraspAnnotation& g : part.grasps) {
    out.push_back(g.X_P_tcp.linear().col(2).normalized());
  }
  return out;
}

absl::StatusOr<std::vector<PartModelSpec>> internal::PreloadSpecs(
    const model::PartLibrary& parts, const std::vector<std::string>& only,
    EstimatorKind estimator) {
  std::vector<const model::PartType*> chosen;
  if (only.empty()) {
    for (const model::PartType& p : parts.parts()) chosen.push_back(&p);
  } else {
    for (const std::string& name : only) {
      const model::PartType* p = parts.Find(name);
      if (p == nullptr) {
        std::vector<std::string> known;
        for (const model::PartType& q : parts.parts()) known.push_back(q.name);
        return absl::NotFoundError(absl::StrCat("part type '", name,
                                                "' is not in the part library (it has ",
                                                absl::StrJoin(known, ", "), ")"));
      }
      chosen.push_back(p);
    }
  }
  std::vector<PartModelSpec> specs;
  for (const model::PartType* p : chosen) {
    PartModelSpec spec;
    spec.part_type = p->name;
    spec.mesh_path = p->mesh_ply;
    spec.estimator = estimator;
    spec.grasp_approaches_P = GraspApproaches(*p);
    specs.push_back(std::move(spec));
  }
  return specs;
}

// --- Service --------------------------------------------------------------------------------

PerceptionService::PerceptionService(prometheus::Registry& registry, ModelLibrary& library,
                                     const Segmenter& segmenter, DetectorConfig detector,
                                     PerceptionServiceOptions options,
                                     const model::PartLibrary* parts, const Localizer* localizer)
    : library_(library),
      detector_(library, segmenter, std::move(detector)),
      options_(options),
      parts_(parts),
      localizer_(localizer),
      metrics_(registry) {}

PerceptionService::~PerceptionService() { StopPreload(); }

void PerceptionService::StartPreload(std::vector<PartModelSpec> specs,
                                     std::shared_future<void> start) {
  std::lock_guard<std::mutex> lock(mu_);
  CELL_DEMAND(!preload_.joinable());
  for (const PartModelSpec& s : specs) pending_.insert(s.part_type);
  preloading_ = true;
  preload_ = std::thread([this, specs = std::move(specs), start = std::move(start)]() mutable {
    PreloadLoop(std::move(specs), std::move(start));
  });
}

void PerceptionService::PreloadLoop(std::vector<PartModelSpec> specs,
                                    std::shared_future<void> start) {
  if (start.valid()) start.wait();
  for (const PartModelSpec& spec : specs) {
    if (stop_preload_.load()) break;
    absl::StatusOr<LoadedModel> loaded = Load(spec);
    std::lock_guard<std::mutex> lock(mu_);
    pending_.erase(spec.part_type);
    if (!loaded.ok()) {
      spdlog::error("part model '{}' ({}): {}", spec.part_type, spec.mesh_path,
                    loaded.status().ToString());
      preload_errors_.push_back(absl::StrCat(spec.part_type, ": ", loaded.status().ToString()));
    } else {
      spdlog::info("part model '{}' loaded in {:.2f} s ({}): {} points, diameter {:.1f} mm, {}",
                   spec.part_type, loaded->build_time_s, loaded->cache_hit ? "cache hit" : "built",
                   loaded->model->points.size(), 1e3 * loaded->model->diameter,
                   EstimatorLabel(loaded->model->estimator_kind));
    }
  }
  std::lock_guard<std::mutex> lock(mu_);
  pending_.clear();
  preloading_ = false;
  preload_done_.notify_all();
}

void PerceptionService::StopPreload() {
  stop_preload_.store(true);
  if (preload_.joinable()) preload_.join();
}

std::vector<std::string> PerceptionService::WaitPreloaded() {
  std::unique_lock<std::mutex> lock(mu_);
  preload_done_.wait(lock, [this]() ABSL_EXCLUSIVE_LOCKS_REQUIRED(mu_) { return !preloading_; });
  return preload_errors_;
}

void PerceptionService::AddGraspApproaches(PartModelSpec* spec) const {
  if (parts_ == nullptr || !spec->grasp_approaches_P.empty()) return;
  if (const model::PartType* p = parts_->Find(spec->part_type); p != nullptr) {
    spec->grasp_approaches_P = internal::GraspApproaches(*p);
  }
}

absl::StatusOr<LoadedModel> PerceptionService::Load(const PartModelSpec& spec) {
  PartModelSpec with_grasps = spec;
  AddGraspApproaches(&with_grasps);
  absl::StatusOr<LoadedModel> loaded = library_.Load(with_grasps);
  if (loaded.ok()) metrics_.RecordModelLoad(*loaded);
  return loaded;
}

absl::Status PerceptionService::CheckModels(const std::vector<std::string>& part_types) const {
  std::vector<std::string> loading;
  for (size_t i = 0; i < part_types.size(); ++i) {
    if (library_.Find(part_types[i]) != nullptr) continue;
    std::lock_guard<std::mutex> lock(mu_);
    if (pending_.count(part_types[i]) > 0) {
      loading.push_back(part_types[i]);
      continue;
    }
    if (library_.List().empty()) {
      return absl::FailedPreconditionError(absl::StrCat("no part model is loaded (part_types[", i,
                                                        "] = '", part_types[i],
                                                        "'): load one with LoadPartModel"));
    }
    return absl::InvalidArgumentError(
        absl::StrCat("part_types[", i, "] = '", part_types[i],
                     "' is not a loaded part type (loaded: ", LoadedTypes(library_), ")"));
  }
  if (!loading.empty()) {
    return absl::FailedPreconditionError(absl::StrCat(
        "part models still loading (", absl::StrJoin(loading, ", "), "); retry shortly"));
  }
  return absl::OkStatus();
}

grpc::Status PerceptionService::DetectParts(grpc::ServerContext* context,
                                            const v1::DetectPartsRequest* request,
                                            v1::DetectPartsResponse* response) {
  return common::ToGrpcStatus([&]() -> absl::Status {
    CELL_ASSIGN_OR_RETURN(DetectRequest core, DetectRequestFromProto(*request, options_.limits));
    CELL_RETURN_IF_ERROR(CheckModels(core.part_types));
    core.stop = internal::StopOf(context);
    // The rejected instances are always computed; asking for them lets the metrics count them
    // by reason also when the response omits them.
    const bool include_rejected = core.include_rejected;
    core.include_rejected = true;
    absl::StatusOr<DetectResult> result = detector_.Detect(core);
    CELL_RETURN_IF_ERROR(internal::CallInterrupted(context, "DetectParts"));
    if (!result.ok()) return result.status();
    metrics_.RecordDetection(*result);
    if (!include_rejected) {
      std::erase_if(result->instances,
                    [](const Instance& i) { return i.rejection != Rejection::kNone; });
    }
    spdlog::debug("DetectParts frame {}: {} ({} instances, {:.1f} ms)", request->frame().frame_id(),
                  OutcomeLabel(result->outcome), result->instances.size(),
                  1e3 * result->timings.total);
    for (size_t i = 0; i < result->instances.size() && spdlog::should_log(spdlog::level::debug);
         ++i) {
      const Instance& in = result->instances[i];
      if (in.rank == 0) continue;  // the pickable ones, in rank order
      const Eigen::Vector3d p = in.X_BP.translation();
      spdlog::debug(
          "  rank {} {} (label {}) at ({:.4f}, {:.4f}, {:.4f}) in base, score {:.2f}, "
          "pickability {:.2f}",
          in.rank, in.part_type, in.label, p.x(), p.y(), p.z(), in.score, in.pickability);
    }
    DetectResultToProto(*result, *request, response);
    return absl::OkStatus();
  }());
}

absl::StatusOr<const Localizer*> PerceptionService::GetLocalizer(const char* what) const {
  if (localizer_ == nullptr) {
    return absl::FailedPreconditionError(absl::StrCat(
        what, ": the service has no cell description (configuration key `cell` is empty)"));
  }
  return localizer_;
}

grpc::Status PerceptionService::LocateFixture(grpc::ServerContext* context,
                                              const v1::LocateFixtureRequest* request,
                                              v1::LocateFixtureResponse* response) {
  return common::ToGrpcStatus([&]() -> absl::Status {
    CELL_ASSIGN_OR_RETURN(const LocalizationRequest core,
                          LocalizationRequestFromProto(request->input(), "input", options_.limits));
    if (request->fixture_id().empty()) {
      return absl::InvalidArgumentError("fixture_id is empty: name a fixture of the cell");
    }
    CELL_ASSIGN_OR_RETURN(const Localizer* localizer, GetLocalizer("LocateFixture"));
    absl::StatusOr<LocalizationResult> result =
        localizer->LocateFixture(core, request->fixture_id());
    CELL_RETURN_IF_ERROR(internal::CallInterrupted(context, "LocateFixture"));
    if (!result.ok()) return result.status();
    LocateFixtureResultToProto(*result, response);
    return absl::OkStatus();
  }());
}

grpc::Status PerceptionService::LocateStation(grpc::ServerContext* context,
                                              const v1::LocateStationRequest* request,
                                              v1::LocateStationResponse* response) {
  return common::ToGrpcStatus([&]() -> absl::Status {
    CELL_ASSIGN_OR_RETURN(const LocalizationRequest core,
                          LocalizationRequestFromProto(request->input(), "input", options_.limits));
    if (request->station_id().empty()) {
      return absl::InvalidArgumentError("station_id is empty: name a station of the cell");
    }
    CELL_ASSIGN_OR_RETURN(const Localizer* localizer, GetLocalizer("LocateStation"));
    absl::StatusOr<LocalizationResult> result =
        localizer->LocateStation(core, request->station_id());
    CELL_RETURN_IF_ERROR(internal::CallInterrupted(context, "LocateStation"));
    if (!result.ok()) return result.status();
    LocateStationResultToProto(*result, response);
    return absl::OkStatus();
  }());
}

grpc::Status PerceptionService::LoadPartModel(grpc::ServerContext* /*context*/,
                                              const v1::LoadPartModelRequest* request,
                                              v1::LoadPartModelResponse* response) {
  return common::ToGrpcStatus([&]() -> absl::Status {
    CELL_ASSIGN_OR_RETURN(const PartModelSpec spec,
                          PartModelSpecFromProto(*request, options_.default_estimator));
    CELL_ASSIGN_OR_RETURN(const LoadedModel loaded, Load(spec));
    PartModelInfoToProto(*loaded.model, response->mutable_model());
    response->set_cache_hit(loaded.cache_hit);
    response->set_build_time_s(loaded.build_time_s);
    spdlog::info("LoadPartModel '{}': {} in {:.2f} s", spec.part_type,
                 loaded.cache_hit ? "cache hit" : "built", loaded.build_time_s);
    return absl::OkStatus();
  }());
}

grpc::Status PerceptionService::ListPartModels(grpc::ServerContext* /*context*/,
                                               const v1::ListPartModelsRequest* /*request*/,
                                               v1::ListPartModelsResponse* response) {
  std::vector<std::shared_ptr<const PartModel>> models = library_.List();
  std::sort(models.begin(), models.end(),
            [](const auto& a, const auto& b) { return a->part_type < b->part_type; });
  for (const auto& model : models) PartModelInfoToProto(*model, response->add_models());
  return grpc::Status::OK;
}

}  // namespace cell::perception
