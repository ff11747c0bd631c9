// cell-perception: RGB-D frames to part instances with 6D poses and pickability, found from the
// parts' CAD models; fixture and station localization; the part model library. Health is
// SERVING as soon as the part library, the cell description and the segmenter are loaded; the
// cell's part models are then built (or read from the model cache) in the background, and
// DetectParts for a type still loading answers FAILED_PRECONDITION "part models still loading".
#include <cstdlib>
#include <filesystem>
#include <memory>
#include <optional>
#include <string>
#include <system_error>
#include <utility>
#include <vector>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_split.h"
#include "absl/strings/strip.h"
#include "cell/perception/v1/perception.grpc.pb.h"
#include "services/common/core/status_macros.h"
#include "services/common/grpc/server.h"
#include "services/common/model/cell_description.h"
#include "services/common/model/part_library.h"
#include "services/perception/core/detector.h"
#include "services/perception/core/localization.h"
#include "services/perception/core/part_model.h"
#include "services/perception/core/segmenter.h"
#include "services/perception/grpc/perception_service.h"
#include "spdlog/spdlog.h"

namespace cell::perception {
namespace {

constexpr double kMaxVoxel = 0.05;  // m, largest sampling the detector keys accept

std::string DefaultCacheDir() {
  const char* xdg = std::getenv("XDG_CACHE_HOME");
  if (xdg != nullptr && *xdg != '\0') return absl::StrCat(xdg, "/cell-perception");
  return "/tmp/cell-perception-cache";
}

void AddOptions(common::ConfigSchema& schema) {
  const DetectorConfig d;
  const ModelLibraryOptions m{};
  schema
      .Path("parts_dir", "",
            "part library folder (sim/assets/parts): its part types are loaded at start-up; "
            "empty = none (LoadPartModel only)",
            /*allow_empty=*/true)
      .String("preload_parts", "",
              "comma-separated part types of parts_dir to load at start-up; empty = all")
      .Path("cell", "",
            "cell description (sim/assets/cell/cell.yaml) for LocateFixture and LocateStation; "
            "empty = none (they answer FAILED_PRECONDITION)",
            /*allow_empty=*/true)
      .String("model_cache_dir", "",
              "on-disk cache of built part models, created when missing; empty = "
              "$XDG_CACHE_HOME/cell-perception, else /tmp/cell-perception-cache")
      .Bool("model_cache", true, "use the on-disk model cache (false: build every model)")
      .Double("model_sampling_rel", m.sampling_rel, 0.005, 0.2,
              "model sampling distance over the model diameter")
      .Int("model_angle_bins", m.angle_bins, 6, 90, "PPF feature angle quantization (bins)")
      .Enum("default_estimator", "ppf", {"ppf", "fpfh_ransac"},
            "pose estimator of part types loaded without one (PPF is patented by MVTec; "
            "fpfh_ransac is free of it)")
      .Int("max_frame_pixels", kDefaultMaxFramePixels, 1, int64_t{8192} * 8192,
           "largest frame (width x height) DetectParts accepts")
      .Enum("segmenter", "geometric", {"geometric", "dnn"},
            "instance segmenter: geometric (depth edges, normals, region growing) or dnn (an "
            "ONNX foreground model through OpenCV DNN, split geometrically)")
      .Path("dnn_model_path", "", "ONNX model of the dnn segmenter (required with segmenter dnn)",
            /*allow_empty=*/true)
      .Double("dnn_threshold", 0.5, 0.0, 1.0, "foreground probability of the dnn segmenter")
      .Int("max_instances", d.max_instances, 1, kMaxInstances,
           "instances returned by requests with max_instances 0")
      .Double("min_score", d.min_score, 0.0, 1.0,
              "fit score below which an instance is rejected (LOW_SCORE), for min_score 0")
      .Double("min_visibility", d.min_visibility, 0.0, 1.0,
              "visible fraction below which an instance is rejected (OCCLUDED)")
      .Double("max_covered", d.max_covered, 0.0, 1.0,
              "fraction hidden by parts above it beyond which an instance is COVERED")
      .Double("max_free_space_violation", d.max_free_space_violation, 0.0, 1.0,
              "free-space violation beyond which an instance is rejected")
      .Double("max_position_stddev", d.max_position_stddev, 0.0, 0.1,
              "position uncertainty beyond which an instance is UNCERTAIN_POSE, m")
      .Double("max_rotation_stddev", d.max_rotation_stddev, 0.0, 1.0,
              "rotation uncertainty beyond which an instance is UNCERTAIN_POSE, rad")
      .Double("max_out_of_view", d.max_out_of_view, 0.0, 1.0,
              "fraction of a part's model beyond the image border (less view_margin_px) above "
              "which it is OUT_OF_VIEW (its neighbours there are unseen)")
      .Double("view_margin_px", d.view_margin_px, 0.0, 200.0,
              "band along the image border counted as out of view, px")
      .Double("voxel", d.voxel, 0.0, kMaxVoxel,
              "scene sampling for pose voting, m; 0 = the part models' sampling")
      .Double("refine_voxel", d.refine_voxel, 0.0005, kMaxVoxel,
              "scene sampling for ICP refinement, m")
      .Double("scene_cloud_voxel", d.scene_cloud_voxel, 0.0005, kMaxSceneVoxel,
              "voxel of the returned scene cloud for requests with scene_voxel_size 0, m")
      .Double("fit_tolerance", d.fit_tolerance, 0.0001, 0.05,
              "distance within which a model point is explained by the scene, m")
      .Int("hypotheses_per_segment", d.hypotheses_per_segment, 1, 100,
           "pose hypotheses per segment and part type")
      .Int("max_refined", d.max_refined, 1, 1000,
           "candidate places (after a coarse check) refined by ICP per frame")
      .Int("min_segment_points", d.min_segment_points, 1, 100000,
           "smallest segment searched, in voting-voxel points")
      .Int("max_segments", d.max_segments, 1, 1000, "largest segments searched per frame")
      .Int("threads", d.threads, 1, 64, "worker threads of one detection")
      .Double("weight_on_top", d.weight_on_top, 0.0, 1.0, "pickability weight: on top of the pile")
      .Double("weight_visibility", d.weight_visibility, 0.0, 1.0, "pickability weight: visibility")
      .Double("weight_score", d.weight_score, 0.0, 1.0, "pickability weight: fit score")
      .Double("weight_grasp_side", d.weight_grasp_side, 0.0, 1.0,
              "pickability weight: an annotated grasp side faces the camera");
}

EstimatorKind EstimatorOf(const std::string& name) {
  return name == "fpfh_ransac" ? EstimatorKind::kFpfhRansac : EstimatorKind::kPpf;
}

DetectorConfig DetectorConfigFrom(const common::Config& c) {
  DetectorConfig d;
  d.max_instances = static_cast<int>(c.GetInt("max_instances"));
  d.min_score = c.GetDouble("min_score");
  d.min_visibility = c.GetDouble("min_visibility");
  d.max_covered = c.GetDouble("max_covered");
  d.max_free_space_violation = c.GetDouble("max_free_space_violation");
  d.max_position_stddev = c.GetDouble("max_position_stddev");
  d.max_rotation_stddev = c.GetDouble("max_rotation_stddev");
  d.max_out_of_view = c.GetDouble("max_out_of_view");
  d.view_margin_px = c.GetDouble("view_margin_px");
  d.voxel = static_cast<float>(c.GetDouble("voxel"));
  d.refine_voxel = static_cast<float>(c.GetDouble("refine_voxel"));
  d.scene_cloud_voxel = static_cast<float>(c.GetDouble("scene_cloud_voxel"));
  d.fit_tolerance = static_cast<float>(c.GetDouble("fit_tolerance"));
  d.hypotheses_per_segment = static_cast<int>(c.GetInt("hypotheses_per_segment"));
  d.max_refined = static_cast<int>(c.GetInt("max_refined"));
  d.min_segment_points = static_cast<int>(c.GetInt("min_segment_points"));
  d.max_segments = static_cast<int>(c.GetInt("max_segments"));
  d.threads = static_cast<int>(c.GetInt("threads"));
  d.weight_on_top = c.GetDouble("weight_on_top");
  d.weight_visibility = c.GetDouble("weight_visibility");
  d.weight_score = c.GetDouble("weight_score");
  d.weight_grasp_side = c.GetDouble("weight_grasp_side");
  return d;
}

/// Configuration problems found while wiring: INVALID_ARGUMENT naming the key (exit code 2).
absl::Status KeyError(const std::string& key, const absl::Status& status) {
  return absl::InvalidArgumentError(absl::StrCat(key, ": ", status.message()));
}

class PerceptionServiceImpl final : public common::ServiceImpl {
 public:
  static absl::StatusOr<std::unique_ptr<common::ServiceImpl>> Create(
      const common::Config& config, std::shared_ptr<prometheus::Registry> registry) {
    auto impl = std::unique_ptr<PerceptionServiceImpl>(new PerceptionServiceImpl);
    impl->registry_ = std::move(registry);

    ModelLibraryOptions library;
    if (config.GetBool("model_cache")) {
      library.cache_dir = config.GetString("model_cache_dir");
      if (library.cache_dir.empty()) library.cache_dir = DefaultCacheDir();
      std::error_code ec;
      std::filesystem::create_directories(library.cache_dir, ec);
      if (ec || !std::filesystem::is_directory(library.cache_dir)) {
        return absl::InvalidArgumentError(
            absl::StrCat("model_cache_dir: cannot create '", library.cache_dir,
                         "': ", ec ? ec.message() : "not a directory"));
      }
    }
    library.sampling_rel = config.GetDouble("model_sampling_rel");
    library.angle_bins = static_cast<int>(config.GetInt("model_angle_bins"));
    impl->library_ = std::make_unique<ModelLibrary>(library);

    if (config.GetString("segmenter") == "dnn") {
      DnnSegmenterParams params;
      params.onnx_path = config.GetString("dnn_model_path");
      if (params.onnx_path.empty()) {
        return absl::InvalidArgumentError(
            "dnn_model_path: required with segmenter: dnn (an ONNX model file)");
      }
      params.threshold = static_cast<float>(config.GetDouble("dnn_threshold"));
      absl::StatusOr<std::unique_ptr<Segmenter>> dnn = MakeDnnSegmenter(params);
      if (!dnn.ok()) return KeyError("dnn_model_path", dnn.status());
      impl->segmenter_ = std::move(*dnn);
    } else {
      impl->segmenter_ = MakeGeometricSegmenter();
    }

    std::vector<PartModelSpec> preload;
    const EstimatorKind estimator = EstimatorOf(config.GetString("default_estimator"));
    if (const std::string& dir = config.GetString("parts_dir"); !dir.empty()) {
      absl::StatusOr<model::PartLibrary> parts = model::PartLibrary::Load(dir);
      if (!parts.ok()) return KeyError("parts_dir", parts.status());
      impl->parts_ = std::make_unique<model::PartLibrary>(std::move(*parts));
      std::vector<std::string> only;
      for (absl::string_view name :
           absl::StrSplit(config.GetString("preload_parts"), ',', absl::SkipWhitespace())) {
        only.emplace_back(absl::StripAsciiWhitespace(name));
      }
      absl::StatusOr<std::vector<PartModelSpec>> specs =
          internal::PreloadSpecs(*impl->parts_, only, estimator);
      if (!specs.ok()) return KeyError("preload_parts", specs.status());
      preload = std::move(*specs);
    } else if (!config.GetString("preload_parts").empty()) {
      return absl::InvalidArgumentError("preload_parts: needs parts_dir");
    }

    if (const std::string& path = config.GetString("cell"); !path.empty()) {
      absl::StatusOr<model::CellDescription> cell = model::LoadCellDescription(path);
      if (!cell.ok()) return KeyError("cell", cell.status());
      impl->cell_ = std::make_unique<model::CellDescription>(std::move(*cell));
      impl->localizer_ = std::make_unique<Localizer>(*impl->cell_);
    }

    PerceptionServiceOptions options;
    options.default_estimator = estimator;
    options.limits.max_frame_pixels = config.GetInt("max_frame_pixels");
    impl->service_ = std::make_unique<PerceptionService>(
        *impl->registry_, *impl->library_, *impl->segmenter_, DetectorConfigFrom(config), options,
        impl->parts_.get(), impl->localizer_.get());
    impl->preload_ = std::move(preload);
    spdlog::info("segmenter {}, model cache {}, {} part type(s) to load, cell {}",
                 impl->segmenter_->name(), library.cache_dir.empty() ? "off" : library.cache_dir,
                 impl->preload_.size(), impl->cell_ != nullptr ? impl->cell_->name : "none");
    return std::unique_ptr<common::ServiceImpl>(std::move(impl));
  }

  std::vector<common::RegisteredService> Services() override {
    return {common::Registered<v1::Perception>(service_.get())};
  }

  /// Starts building the part models in the background: SERVING comes right after.
  absl::Status Load() override {
    service_->StartPreload(std::move(preload_));
    return absl::OkStatus();
  }

  void Shutdown() override { service_->StopPreload(); }

 private:
  PerceptionServiceImpl() = default;

  // Declaration order is destruction order in reverse: the service goes first.
  std::shared_ptr<prometheus::Registry> registry_;
  std::unique_ptr<ModelLibrary> library_;
  std::unique_ptr<Segmenter> segmenter_;
  std::unique_ptr<model::PartLibrary> parts_;
  std::unique_ptr<model::CellDescription> cell_;
  std::unique_ptr<Localizer> localizer_;
  std::unique_ptr<PerceptionService> service_;
  std::vector<PartModelSpec> preload_;
};

}  // namespace
}  // namespace cell::perception

int main(int argc, char** argv) {
  return cell::common::RunService(
      argc, argv,
      {.id = "perception",
       .description = "cell-perception: finds parts in the bin from their CAD model (6D pose)",
       .default_grpc_port = 50052,
       .default_metrics_port = 9102,
       .add_options = cell::perception::AddOptions,
       .create = cell::perception::PerceptionServiceImpl::Create});
}
