// ModelLibrary: validation, mesh loading, model building (sampling, diameter, symmetries,
// estimator) and the content-keyed disk cache.
#include "services/perception/core/part_model.h"

#include <unistd.h>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <filesystem>

#include "absl/strings/ascii.h"
#include "absl/strings/str_cat.h"
#include "services/common/core/status_macros.h"
#include "services/perception/core/model_internal.h"

namespace cell::perception {
namespace {

constexpr float kThinningNormalAngle = 30.0f * static_cast<float>(M_PI) / 180.0f;
constexpr uint32_t kSamplingSeed = 20180901;  // fixed: the samples are part of the cache
constexpr int kProbePoints = 4000;

bool ValidPartType(const std::string& s) {
  if (s.empty() || s.size() > 64) return false;
  return std::all_of(s.begin(), s.end(), [](char c) {
    return (c >= 'a' && c <= 'z') || (c >= '0' && c <= '9') || c == '_';
  });
}

const char* Extension(MeshFormat f) {
  switch (f) {
    case MeshFormat::kStl:
      return ".stl";
    case MeshFormat::kPly:
      return ".ply";
    case MeshFormat::kObj:
      return ".obj";
    case MeshFormat::kFromPath:
      break;
  }
  return "";
}

absl::StatusOr<MeshFormat> FormatOfPath(const std::string& path) {
  const std::string ext = absl::AsciiStrToLower(std::filesystem::path(path).extension().string());
  for (MeshFormat f : {MeshFormat::kStl, MeshFormat::kPly, MeshFormat::kObj}) {
    if (ext == Extension(f)) return f;
  }
  return absl::InvalidArgumentError(absl::StrCat("format: mesh_path '", path, "' has extension '",
                                                 ext, "'; expected .stl, .ply or .obj"));
}

/// A temporary file holding mesh_data, removed on destruction (assimp reads files only).
class TempMeshFile {
 public:
  ~TempMeshFile() {
    if (!path_.empty()) std::filesystem::remove(path_, ec_);
  }
  absl::Status Write(std::string_view bytes, MeshFormat format) {
    std::string templ = (std::filesystem::temp_directory_path(ec_) / "cell-mesh-XXXXXX").string() +
                        Extension(format);
    const int fd =
        ::mkstemps(templ.data(), static_cast<int>(std::string(Extension(format)).size()));
    if (fd < 0) return absl::InternalError(absl::StrCat("mesh_data: cannot create '", templ, "'"));
    path_ = templ;
    const bool ok = ::write(fd, bytes.data(), bytes.size()) == static_cast<ssize_t>(bytes.size());
    ::close(fd);
    if (!ok) return absl::InternalError(absl::StrCat("mesh_data: cannot write '", templ, "'"));
    return absl::OkStatus();
  }
  const std::string& path() const { return path_; }

 private:
  std::string path_;
  std::error_code ec_;
};

absl::Status ValidateSpec(const PartModelSpec& spec, const ModelLibraryOptions& options) {
  if (!ValidPartType(spec.part_type)) {
    return absl::InvalidArgumentError(
        absl::StrCat("part_type: '", spec.part_type, "' must match [a-z0-9_]{1,64}"));
  }
  const bool has_path = !spec.mesh_path.empty(), has_data = !spec.mesh_data.empty();
  if (has_path == has_data) {
    return absl::InvalidArgumentError(
        absl::StrCat("mesh_path / mesh_data: exactly one must be set (part_type '", spec.part_type,
                     "', ", has_path ? "both" : "neither", " given)"));
  }
  std::error_code ec;
  if (has_path && !std::filesystem::is_regular_file(spec.mesh_path, ec)) {
    return absl::NotFoundError(absl::StrCat("mesh_path: '", spec.mesh_path, "' not found"));
  }
  if (!std::isfinite(spec.scale) || spec.scale <= 0) {
    return absl::InvalidArgumentError(
        absl::StrCat("scale: ", spec.scale, " must be finite and > 0"));
  }
  if (has_data && spec.format == MeshFormat::kFromPath) {
    return absl::InvalidArgumentError(
        "format: mesh_data needs an explicit format (STL, PLY or OBJ), not kFromPath");
  }
  if (has_path) {
    CELL_ASSIGN_OR_RETURN(const MeshFormat from_path, FormatOfPath(spec.mesh_path));
    if (spec.format != MeshFormat::kFromPath && spec.format != from_path) {
      return absl::InvalidArgumentError(absl::StrCat("format: '", Extension(spec.format),
                                                     "' does not match mesh_path '", spec.mesh_path,
                                                     "'"));
    }
  }
  if (!(options.sampling_rel > 0 && options.sampling_rel < 1) || options.angle_bins < 2) {
    return absl::InvalidArgumentError(absl::StrCat("sampling_rel ", options.sampling_rel,
                                                   " / angle_bins ", options.angle_bins,
                                                   ": need 0 < sampling_rel < 1, angle_bins >= 2"));
  }
  return absl::OkStatus();
}

/// The cached part of a model, built from the mesh.
absl::StatusOr<internal::CachedModel> BuildModel(const model::TriangleMesh& mesh,
                                                 const PartModelSpec& spec,
                                                 const ModelLibraryOptions& options,
                                                 std::unique_ptr<PoseEstimator>* estimator_out) {
  internal::CachedModel m;
  const internal::MeshStats stats = internal::ComputeMeshStats(mesh);
  m.diameter = internal::MeshDiameter(mesh);
  if (!(m.diameter > 0) || !(stats.area > 0)) {
    return absl::InvalidArgumentError(absl::StrCat("mesh: part_type '", spec.part_type,
                                                   "' is degenerate (diameter ", m.diameter,
                                                   " m, area ", stats.area, " m^2)"));
  }
  m.centroid_P = stats.centroid;
  const double d = options.sampling_rel * m.diameter;
  // ~40 dense samples per d² of surface, so every voxel has enough to cluster normals.
  const int dense_count =
      static_cast<int>(std::clamp(40.0 * stats.area / (d * d), 20000.0, 400000.0));
  const bool inside_out = stats.signed_volume < 0;  // normals must point out of the part
  const Cloud dense = internal::SampleSurface(mesh, dense_count, kSamplingSeed, inside_out);
  m.points = internal::ThinNormalAware(dense, static_cast<float>(d), kThinningNormalAngle);

  Cloud probe;
  const size_t stride = std::max<size_t>(1, dense.size() / kProbePoints);
  for (size_t i = 0; i < dense.size(); i += stride) probe.points.push_back(dense.points[i]);
  m.symmetries = internal::FindSymmetries(mesh, probe, m.centroid_P, d);

  EstimatorParams params;
  params.kind = spec.estimator;
  params.sampling_rel = options.sampling_rel;
  params.angle_bins = options.angle_bins;
  absl::StatusOr<std::unique_ptr<PoseEstimator>> estimator =
      BuildPoseEstimator(m.points, m.diameter, params);
  if (!estimator.ok()) {
    return absl::Status(estimator.status().code(),
                        absl::StrCat("estimator of part_type '", spec.part_type,
                                     "': ", estimator.status().message()));
  }
  m.estimator_blob = (*estimator)->Serialize();
  *estimator_out = *std::move(estimator);
  return m;
}

}  // namespace

ModelLibrary::ModelLibrary(ModelLibraryOptions options) : options_(std::move(options)) {}

absl::StatusOr<LoadedModel> ModelLibrary::Load(const PartModelSpec& spec) {
  const auto start = std::chrono::steady_clock::now();
  CELL_RETURN_IF_ERROR(ValidateSpec(spec, options_));

  // The mesh bytes are the cache key; the mesh is parsed on every load (also on a cache hit:
  // it is drawn and used for visibility, and parsing is cheap next to building).
  std::string bytes;
  MeshFormat format = spec.format;
  TempMeshFile temp;
  std::string mesh_file = spec.mesh_path;
  if (!spec.mesh_path.empty()) {
    CELL_ASSIGN_OR_RETURN(format, FormatOfPath(spec.mesh_path));
    absl::StatusOr<std::string> read = internal::ReadWholeFile(spec.mesh_path);
    if (!read.ok()) {
      return absl::InvalidArgumentError(absl::StrCat("mesh: ", read.status().message()));
    }
    bytes = *std::move(read);
  } else {
    bytes = spec.mesh_data;
    CELL_RETURN_IF_ERROR(temp.Write(bytes, format));
    mesh_file = temp.path();
  }
  if (bytes.empty()) {
    return absl::InvalidArgumentError(absl::StrCat("mesh: '", mesh_file, "' is empty"));
  }
  absl::StatusOr<model::TriangleMesh> loaded = model::LoadMesh(mesh_file);
  if (!loaded.ok()) {
    return absl::InvalidArgumentError(absl::StrCat(
        "mesh: ", spec.mesh_path.empty() ? "mesh_data: " : "", loaded.status().message()));
  }
  auto part = std::make_shared<PartModel>();
  part->part_type = spec.part_type;
  part->estimator_kind = spec.estimator;
  part->grasp_approaches_P = spec.grasp_approaches_P;
  part->mesh = *std::move(loaded);
  for (Eigen::Vector3f& v : part->mesh.vertices) v *= static_cast<float>(spec.scale);
  for (const Eigen::Vector3f& v : part->mesh.vertices) {
    if (!v.allFinite()) {
      return absl::InvalidArgumentError(
          absl::StrCat("mesh: '", mesh_file, "' has non-finite vertices"));
    }
  }
  part->digest = internal::ModelDigest(bytes, format, spec.scale, spec.estimator,
                                       options_.sampling_rel, options_.angle_bins);

  LoadedModel result;
  std::optional<internal::CachedModel> cached;
  if (!options_.cache_dir.empty()) {
    result.cache_path = (std::filesystem::path(options_.cache_dir) /
                         absl::StrCat(spec.part_type, "-", part->digest, ".model"))
                            .string();
    std::error_code ec;
    if (!spec.rebuild && std::filesystem::is_regular_file(result.cache_path, ec)) {
      // A file that does not parse, belongs to other content or holds a foreign estimator is
      // rebuilt and overwritten.
      absl::StatusOr<std::string> file = internal::ReadWholeFile(result.cache_path);
      absl::StatusOr<internal::CachedModel> parsed =
          file.ok() ? internal::ParseCachedModel(*file) : file.status();
      if (parsed.ok() && parsed->digest == part->digest) {
        absl::StatusOr<std::unique_ptr<PoseEstimator>> estimator =
            LoadPoseEstimator(parsed->estimator_blob);
        if (estimator.ok() && (*estimator)->kind() == spec.estimator) {
          part->estimator = *std::move(estimator);
          cached = *std::move(parsed);
          result.cache_hit = true;
        }
      }
    }
  }
  if (!cached) {
    CELL_ASSIGN_OR_RETURN(cached, BuildModel(part->mesh, spec, options_, &part->estimator));
    cached->digest = part->digest;
    if (!result.cache_path.empty()) {
      std::error_code ec;
      std::filesystem::create_directories(options_.cache_dir, ec);
      const absl::Status written =
          internal::WriteFileAtomically(result.cache_path, internal::SerializeCachedModel(*cached));
      if (!written.ok()) {
        result.cache_warning = absl::StrCat("model cache not written: ", written.message());
      }
    }
  }
  part->points = std::move(cached->points);
  part->diameter = cached->diameter;
  part->centroid_P = cached->centroid_P;
  part->symmetries = std::move(cached->symmetries);

  result.model = part;
  {
    std::lock_guard<std::mutex> lock(mu_);
    models_[spec.part_type] = std::move(part);
  }
  result.build_time_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return result;
}

std::shared_ptr<const PartModel> ModelLibrary::Find(const std::string& part_type) const {
  std::lock_guard<std::mutex> lock(mu_);
  auto it = models_.find(part_type);
  return it == models_.end() ? nullptr : it->second;
}

std::vector<std::shared_ptr<const PartModel>> ModelLibrary::List() const {
  std::lock_guard<std::mutex> lock(mu_);
  std::vector<std::shared_ptr<const PartModel>> out;
  for (const auto& [type, model] : models_) out.push_back(model);
  return out;
}

}  // namespace cell::perception
