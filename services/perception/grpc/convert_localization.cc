// Conversions of convert.h for LocateFixture and LocateStation.
#include "absl/strings/str_cat.h"
#include "services/common/core/status_macros.h"
#include "services/perception/grpc/convert.h"
#include "services/perception/grpc/convert_util.h"

namespace cell::perception {
namespace {

using internal::Sub;

v1::LocalizationMethod MethodToProto(LocalizationMethod method) {
  switch (method) {
    case LocalizationMethod::kAuto:
      return v1::LOCALIZATION_METHOD_AUTO;
    case LocalizationMethod::kFiducials:
      return v1::LOCALIZATION_METHOD_FIDUCIALS;
    case LocalizationMethod::kGeometry:
      return v1::LOCALIZATION_METHOD_GEOMETRY;
  }
  return v1::LOCALIZATION_METHOD_UNSPECIFIED;
}

}  // namespace

absl::StatusOr<LocalizationRequest> LocalizationRequestFromProto(const v1::LocalizationInput& input,
                                                                 absl::string_view field,
                                                                 const ConvertLimits& limits) {
  LocalizationRequest out;
  const std::string f_frame = Sub(field, "frame");
  if (!input.has_frame()) {
    return absl::InvalidArgumentError(absl::StrCat(f_frame, " is unset (required)"));
  }
  CELL_ASSIGN_OR_RETURN(out.image,
                        RgbdImageFromProto(input.frame(), f_frame, limits.max_frame_pixels));
  const bool nominal = !input.has_intrinsics();
  CELL_ASSIGN_OR_RETURN(
      out.intrinsics,
      IntrinsicsFromProto(nominal ? input.frame().intrinsics() : input.intrinsics(),
                          nominal ? Sub(f_frame, "intrinsics") : Sub(field, "intrinsics"),
                          out.image.width, out.image.height, Sub(f_frame, "depth")));
  CELL_RETURN_IF_ERROR(DepthRangeFromProto(input.frame(), f_frame, &out.depth_min, &out.depth_max));
  CELL_ASSIGN_OR_RETURN(out.X_BC,
                        RequiredPoseFromProto(input.has_x_base_camera(), input.x_base_camera(),
                                              Sub(field, "x_base_camera")));
  CELL_ASSIGN_OR_RETURN(
      out.X_W_base_prior,
      RequiredPoseFromProto(input.has_x_world_base_prior(), input.x_world_base_prior(),
                            Sub(field, "x_world_base_prior")));
  switch (input.method()) {
    case v1::LOCALIZATION_METHOD_UNSPECIFIED:
    case v1::LOCALIZATION_METHOD_AUTO:
      out.method = LocalizationMethod::kAuto;
      break;
    case v1::LOCALIZATION_METHOD_FIDUCIALS:
      out.method = LocalizationMethod::kFiducials;
      break;
    case v1::LOCALIZATION_METHOD_GEOMETRY:
      out.method = LocalizationMethod::kGeometry;
      break;
    default:
      return absl::InvalidArgumentError(absl::StrCat(Sub(field, "method"), " = ", input.method(),
                                                     " is not a LocalizationMethod"));
  }
  return out;
}

v1::LocalizationOutcome LocalizationOutcomeToProto(LocalizationOutcome outcome) {
  switch (outcome) {
    case LocalizationOutcome::kOk:
      return v1::LOCALIZATION_OUTCOME_OK;
    case LocalizationOutcome::kNotVisible:
      return v1::LOCALIZATION_OUTCOME_NOT_VISIBLE;
    case LocalizationOutcome::kLowConfidence:
      return v1::LOCALIZATION_OUTCOME_LOW_CONFIDENCE;
  }
  return v1::LOCALIZATION_OUTCOME_UNSPECIFIED;
}

void LocalizationQualityToProto(const LocalizationQuality& quality, v1::LocalizationQuality* out) {
  out->set_method(MethodToProto(quality.method));
  out->set_residual(quality.residual);
  out->set_position_stddev(quality.position_stddev);
  out->set_rotation_stddev(quality.rotation_stddev);
  for (const int id : quality.fiducial_ids) out->add_fiducial_ids(static_cast<uint32_t>(id));
}

void LocateFixtureResultToProto(const LocalizationResult& result, v1::LocateFixtureResponse* out) {
  out->set_outcome(LocalizationOutcomeToProto(result.outcome));
  out->set_message(result.message);
  if (result.outcome != LocalizationOutcome::kNotVisible) {
    PoseToProto(result.X_B_target, out->mutable_x_base_fixture());
    PoseToProto(result.X_W_base, out->mutable_x_world_base());
    PoseToProto(result.correction, out->mutable_correction());
  }
  LocalizationQualityToProto(result.quality, out->mutable_quality());
}

void LocateStationResultToProto(const LocalizationResult& result, v1::LocateStationResponse* out) {
  out->set_outcome(LocalizationOutcomeToProto(result.outcome));
  out->set_message(result.message);
  if (result.outcome != LocalizationOutcome::kNotVisible) {
    PoseToProto(result.X_W_base, out->mutable_x_world_base());
    PoseToProto(result.X_station_base, out->mutable_x_station_base());
    PoseToProto(result.correction, out->mutable_correction());
  }
  LocalizationQualityToProto(result.quality, out->mutable_quality());
}

}  // namespace cell::perception
