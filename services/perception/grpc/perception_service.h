#pragma once
// gRPC adapter of the perception core: cell.perception.v1.Perception implemented by calling
// cell::perception::Detector and ModelLibrary (validate and convert the request, call the core,
// convert the result back, map the status, record metrics). Apart from the part model library
// the service is stateless; a refused request changes nothing.
//
// Part models: LoadPartModel builds (or reads from the cache) one model synchronously.
// StartPreload builds the cell's part types on a background thread after the service is
// SERVING, so that start-up stays fast; meanwhile DetectParts for a type still queued answers
// FAILED_PRECONDITION "part models still loading". With no model loaded at all DetectParts is
// FAILED_PRECONDITION; a type that is neither loaded nor queued is INVALID_ARGUMENT naming
// `part_types[i]`.
//
// Deadlines: the call's deadline and cancellation enter the core as DetectRequest::stop; when
// the deadline has passed by the time the core returns, the RPC answers DEADLINE_EXCEEDED
// (CANCELLED when the client cancelled), never a partial detection.
//
// LocateFixture / LocateStation call the core's Localizer; without a cell description
// (configuration key `cell` empty) they answer FAILED_PRECONDITION.
//
// Thread safety: thread-safe (gRPC calls it from many threads; the detector is immutable and
// the model library thread-safe).

#include <atomic>
#include <condition_variable>
#include <functional>
#include <future>
#include <memory>
#include <mutex>
#include <set>
#include <string>
#include <thread>
#include <vector>

#include "absl/base/thread_annotations.h"
#include "absl/status/statusor.h"
#include "cell/perception/v1/perception.grpc.pb.h"
#include "grpcpp/grpcpp.h"
#include "prometheus/registry.h"
#include "services/common/model/part_library.h"
#include "services/perception/core/detector.h"
#include "services/perception/core/localization.h"
#include "services/perception/core/part_model.h"
#include "services/perception/core/segmenter.h"
#include "services/perception/grpc/convert.h"
#include "services/perception/grpc/perception_metrics.h"

namespace cell::perception {

struct PerceptionServiceOptions {
  /// Estimator of LoadPartModel requests with estimator UNSPECIFIED (config default_estimator).
  EstimatorKind default_estimator = EstimatorKind::kPpf;
  ConvertLimits limits;
};

class PerceptionService final : public v1::Perception::Service {
 public:
  /// `registry`, `library`, `segmenter`, `parts` (may be null: no grasp annotations) and
  /// `localizer` (may be null: no cell description) must outlive the service.
  PerceptionService(prometheus::Registry& registry, ModelLibrary& library,
                    const Segmenter& segmenter, DetectorConfig detector,
                    PerceptionServiceOptions options, const model::PartLibrary* parts,
                    const Localizer* localizer);
  /// Stops the preloading (after the model in flight) and joins it.
  ~PerceptionService() override;

  /// Loads `specs` one after the other on a background thread (once), after `start` is ready
  /// when it is valid (tests hold the loading with it). A failed load is logged and its type
  /// stays unknown.
  void StartPreload(std::vector<PartModelSpec> specs, std::shared_future<void> start = {});
  /// Ends the preloading after the model in flight and joins it (idempotent).
  void StopPreload();
  /// Blocks until every preload ended (tests); returns the failures, "type: status" each.
  std::vector<std::string> WaitPreloaded();

  grpc::Status DetectParts(grpc::ServerContext* context, const v1::DetectPartsRequest* request,
                           v1::DetectPartsResponse* response) override;
  grpc::Status LocateFixture(grpc::ServerContext* context, const v1::LocateFixtureRequest* request,
                             v1::LocateFixtureResponse* response) override;
  grpc::Status LocateStation(grpc::ServerContext* context, const v1::LocateStationRequest* request,
                             v1::LocateStationResponse* response) override;
  grpc::Status LoadPartModel(grpc::ServerContext* context, const v1::LoadPartModelRequest* request,
                             v1::LoadPartModelResponse* response) override;
  grpc::Status ListPartModels(grpc::ServerContext* context,
                              const v1::ListPartModelsRequest* request,
                              v1::ListPartModelsResponse* response) override;

  const Detector& detector() const { return detector_; }

 private:
  /// FAILED_PRECONDITION / INVALID_ARGUMENT when a requested type is not loaded (see above).
  absl::Status CheckModels(const std::vector<std::string>& part_types) const;
  /// Adds the part library's grasp approach directions for the spec's type.
  void AddGraspApproaches(PartModelSpec* spec) const;
  absl::StatusOr<LoadedModel> Load(const PartModelSpec& spec);
  void PreloadLoop(std::vector<PartModelSpec> specs, std::shared_future<void> start);
  /// The localizer; FAILED_PRECONDITION without a cell description.
  absl::StatusOr<const Localizer*> GetLocalizer(const char* what) const;

  ModelLibrary& library_;
  Detector detector_;
  PerceptionServiceOptions options_;
  const model::PartLibrary* parts_;
  const Localizer* localizer_;
  PerceptionMetrics metrics_;

  mutable std::mutex mu_;
  std::condition_variable preload_done_;
  std::set<std::string> pending_ ABSL_GUARDED_BY(mu_);  // types queued or being built
  std::vector<std::string> preload_errors_ ABSL_GUARDED_BY(mu_);
  bool preloading_ ABSL_GUARDED_BY(mu_) = false;
  std::atomic<bool> stop_preload_{false};
  std::thread preload_;
};

namespace internal {

/// The stop predicate of a call: cancelled, or its deadline has passed.
std::function<bool()> StopOf(const grpc::ServerContext* context);
/// DEADLINE_EXCEEDED or CANCELLED naming `what` when the call is over, else OK.
absl::Status CallInterrupted(const grpc::ServerContext* context, const char* what);
/// The spec of each part type of the part library (mesh_ply, grasp approaches, `estimator`).
/// `only` empty = every type; else those, NOT_FOUND naming a type the library lacks.
absl::StatusOr<std::vector<PartModelSpec>> PreloadSpecs(const model::PartLibrary& parts,
                                                        const std::vector<std::string>& only,
                                                        EstimatorKind estimator);
/// Approach directions in P of a part type's grasps: the tcp z axis of each X_P_tcp.
std::vector<Eigen::Vector3d> GraspApproaches(const model::PartType& part);

}  // namespace internal
}  // namespace cell::perception
