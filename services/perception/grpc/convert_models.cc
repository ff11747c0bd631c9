// Conversions of convert.h for the part model library: LoadPartModel requests, model figures
// and the estimator enum.
#include <filesystem>
#include <system_error>

#include "absl/strings/ascii.h"
#include "absl/strings/str_cat.h"
#include "services/common/core/status_macros.h"
#include "services/perception/grpc/convert.h"
#include "services/perception/grpc/convert_util.h"

namespace cell::perception {
namespace {

namespace fs = std::filesystem;

}  // namespace

bool IsPartTypeId(absl::string_view id) {
  if (id.empty() || id.size() > 64) return false;
  for (const char c : id) {
    if (!((c >= 'a' && c <= 'z') || (c >= '0' && c <= '9') || c == '_')) return false;
  }
  return true;
}

absl::StatusOr<std::optional<EstimatorKind>> EstimatorFromProto(int estimator,
                                                                absl::string_view field) {
  switch (estimator) {
    case v1::POSE_ESTIMATOR_UNSPECIFIED:
      return std::optional<EstimatorKind>();
    case v1::POSE_ESTIMATOR_PPF:
      return std::optional<EstimatorKind>(EstimatorKind::kPpf);
    case v1::POSE_ESTIMATOR_FPFH_RANSAC:
      return std::optional<EstimatorKind>(EstimatorKind::kFpfhRansac);
    default:
      return absl::InvalidArgumentError(
          absl::StrCat(field, " = ", estimator, " is not a PoseEstimator"));
  }
}

v1::PoseEstimator EstimatorToProto(EstimatorKind kind) {
  switch (kind) {
    case EstimatorKind::kPpf:
      return v1::POSE_ESTIMATOR_PPF;
    case EstimatorKind::kFpfhRansac:
      return v1::POSE_ESTIMATOR_FPFH_RANSAC;
  }
  return v1::POSE_ESTIMATOR_UNSPECIFIED;
}

const char* EstimatorLabel(EstimatorKind kind) {
  return kind == EstimatorKind::kPpf ? "ppf" : "fpfh_ransac";
}

absl::StatusOr<PartModelSpec> PartModelSpecFromProto(const v1::LoadPartModelRequest& request,
                                                     EstimatorKind default_estimator) {
  PartModelSpec spec;
  if (!IsPartTypeId(request.part_type())) {
    return absl::InvalidArgumentError(
        absl::StrCat("part_type = '", request.part_type(), "' must match [a-z0-9_]{1,64}"));
  }
  spec.part_type = request.part_type();
  switch (request.mesh_case()) {
    case v1::LoadPartModelRequest::kMeshPath: {
      const std::string& path = request.mesh_path();
      std::error_code ec;
      if (path.empty()) return absl::InvalidArgumentError("mesh_path is empty");
      if (!fs::is_regular_file(path, ec)) {
        return absl::NotFoundError(
            absl::StrCat("mesh_path = '", path, "' is not a file on the perception server"));
      }
      const std::string ext = absl::AsciiStrToLower(fs::path(path).extension().string());
      if (ext != ".stl" && ext != ".ply" && ext != ".obj") {
        return absl::InvalidArgumentError(
            absl::StrCat("mesh_path = '", path, "' has extension '", ext,
                         "': the format follows the extension, one of .stl, .ply, .obj"));
      }
      spec.mesh_path = path;
      spec.format = MeshFormat::kFromPath;
      break;
    }
    case v1::LoadPartModelRequest::kMeshData:
      if (request.mesh_data().empty()) {
        return absl::InvalidArgumentError("mesh_data is empty");
      }
      switch (request.format()) {
        case v1::MESH_FORMAT_STL:
          spec.format = MeshFormat::kStl;
          break;
        case v1::MESH_FORMAT_PLY:
          spec.format = MeshFormat::kPly;
          break;
        case v1::MESH_FORMAT_OBJ:
          spec.format = MeshFormat::kObj;
          break;
        case v1::MESH_FORMAT_UNSPECIFIED:
          return absl::InvalidArgumentError(
              "format is unset: mesh_data needs MESH_FORMAT_STL, _PLY or _OBJ");
        default:
          return absl::InvalidArgumentError(
              absl::StrCat("format = ", request.format(), " is not a MeshFormat"));
      }
      spec.mesh_data = request.mesh_data();
      break;
    case v1::LoadPartModelRequest::MESH_NOT_SET:
      return absl::InvalidArgumentError("mesh is unset: give mesh_path or mesh_data");
  }
  CELL_RETURN_IF_ERROR(internal::CheckNonNegative("scale", request.scale()));
  spec.scale = request.scale() == 0 ? 1.0 : request.scale();
  CELL_ASSIGN_OR_RETURN(const std::optional<EstimatorKind> estimator,
                        EstimatorFromProto(request.estimator(), "estimator"));
  spec.estimator = estimator.value_or(default_estimator);
  spec.rebuild = request.rebuild();
  return spec;
}

void PartModelInfoToProto(const PartModel& model, v1::PartModelInfo* out) {
  out->set_part_type(model.part_type);
  out->set_model_digest(model.digest);
  out->set_estimator(EstimatorToProto(model.estimator_kind));
  out->set_model_points(static_cast<uint32_t>(model.points.size()));
  out->set_diameter(model.diameter);
  for (const Eigen::Isometry3d& S : model.symmetries) PoseToProto(S, out->add_symmetries());
}

}  // namespace cell::perception
