#pragma once
// Conversions between the perception API messages (cell.perception.v1, cell.common.v1) and the
// perception core's value types (services/perception/core: detector.h, scene.h, part_model.h),
// with the validation of everything that is malformed at the message level, before the core
// sees it. Every error is INVALID_ARGUMENT naming the proto field path and the value, e.g.
// "frame.color.width = 320 differs from frame.depth.width = 640":
//   - the frame: depth sizes > 0 and at most the configured pixel limit; a depth encoding in
//     `depth` (DEPTH_F32_M with depth_scale 0, DEPTH_U16_MM with depth_scale > 0); row_step 0
//     or >= width · bytes per pixel; data of height · row_step bytes; at least one valid depth
//     (finite and > 0); colour absent (width 0, no data) or RGB8 of the depth's size; a finite
//     depth range with depth_min < depth_max (0, 0 means the sensor defaults);
//   - the intrinsics (request.intrinsics, else frame.intrinsics): the image's size, fx and fy
//     finite and > 0, cx and cy finite, a distortion model with its coefficient count, finite
//     coefficients; the core undistorts Brown-Conrady only, so the rational and Kannala-Brandt
//     models are refused (naming `distortion_model`);
//   - poses: required ones set, finite, quaternions within kUnitQuaternionTolerance of unit
//     norm (normalized) as geometry.proto says;
//   - part types: at least one, each [a-z0-9_]{1,64}, none twice (whether a type is loaded is
//     the service's check, it knows the library);
//   - the region of interest: poses as above, inner sizes finite and > 0;
//   - options: min_score in [0, 1], scene_voxel_size in [0, kMaxSceneVoxel], max_instances at
//     most kMaxInstances, known estimator values;
//   - localization: the frame and camera as for DetectParts (under `input.`), the prior
//     x_world_base_prior required, a known method;
//   - LoadPartModel: part_type [a-z0-9_]{1,64}, a mesh (path or content), a path that exists
//     (NOT_FOUND naming mesh_path) with an .stl, .ply or .obj extension, content with a known
//     format, scale finite and >= 0 (0 means 1), a known estimator.
//
// Frames and units as in cell/common/v1/geometry.proto: every returned pose and cloud is in the
// robot base frame B. Thread safety: free functions.

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "Eigen/Core"
#include "Eigen/Geometry"
#include "absl/status/statusor.h"
#include "absl/strings/string_view.h"
#include "cell/common/v1/geometry.pb.h"
#include "cell/common/v1/sensors.pb.h"
#include "cell/perception/v1/detection.pb.h"
#include "cell/perception/v1/perception.pb.h"
#include "services/perception/core/detector.h"
#include "services/perception/core/localization.h"
#include "services/perception/core/part_model.h"
#include "services/perception/core/scene.h"

namespace cell::perception {

/// Largest allowed | |q| - 1 | of a request quaternion (as the motion adapter). Quaternions
/// within it are normalized; others, the all-zero default included, are INVALID_ARGUMENT.
inline constexpr double kUnitQuaternionTolerance = 1e-3;
/// Default of the max_frame_pixels configuration key: 4096 x 3072.
inline constexpr int64_t kDefaultMaxFramePixels = int64_t{4096} * 3072;
/// Largest DetectOptions.max_instances.
inline constexpr uint32_t kMaxInstances = 1000;
/// Largest DetectOptions.scene_voxel_size, m.
inline constexpr double kMaxSceneVoxel = 0.1;

/// What request conversion needs from the service's configuration.
struct ConvertLimits {
  int64_t max_frame_pixels = kDefaultMaxFramePixels;
};

/// [a-z0-9_]{1,64}.
bool IsPartTypeId(absl::string_view id);

// --- Geometry -------------------------------------------------------------------------------

/// X_AB from a Pose. `field` names it in errors ("x_base_camera").
absl::StatusOr<Eigen::Isometry3d> PoseFromProto(const common::v1::Pose& pose,
                                                absl::string_view field);
/// As PoseFromProto, with INVALID_ARGUMENT "<field> is unset" when `has` is false.
absl::StatusOr<Eigen::Isometry3d> RequiredPoseFromProto(bool has, const common::v1::Pose& pose,
                                                        absl::string_view field);
void PoseToProto(const Eigen::Isometry3d& X_AB, common::v1::Pose* out);

// --- Camera ---------------------------------------------------------------------------------

/// The frame's depth (as float metres, NaN for holes) and colour (empty when absent).
/// `field` is the frame's path ("frame").
absl::StatusOr<RgbdImage> RgbdImageFromProto(const common::v1::RgbdFrame& frame,
                                             absl::string_view field, int64_t max_frame_pixels);
/// Intrinsics for an image of width x height; `field` names them ("intrinsics" or
/// "frame.intrinsics") and `image_field` the image they are compared with ("frame.depth").
absl::StatusOr<Intrinsics> IntrinsicsFromProto(const common::v1::CameraIntrinsics& intrinsics,
                                               absl::string_view field, int width, int height,
                                               absl::string_view image_field);

/// The frame's depth range (`field` = "frame"): finite, >= 0, depth_min < depth_max; both 0
/// leaves `depth_min` and `depth_max` (the sensor defaults) unchanged.
absl::Status DepthRangeFromProto(const common::v1::RgbdFrame& frame, absl::string_view field,
                                 float* depth_min, float* depth_max);

// --- Part models ----------------------------------------------------------------------------

/// nullopt for UNSPECIFIED; INVALID_ARGUMENT naming `field` for a value the enum lacks.
absl::StatusOr<std::optional<EstimatorKind>> EstimatorFromProto(int estimator,
                                                                absl::string_view field);
v1::PoseEstimator EstimatorToProto(EstimatorKind kind);
/// "ppf" or "fpfh_ransac" (configuration values, logs).
const char* EstimatorLabel(EstimatorKind kind);

/// The spec of a LoadPartModel request; `default_estimator` for UNSPECIFIED. Grasp approaches
/// are left empty (the service adds them from the part library).
absl::StatusOr<PartModelSpec> PartModelSpecFromProto(const v1::LoadPartModelRequest& request,
                                                     EstimatorKind default_estimator);
void PartModelInfoToProto(const PartModel& model, v1::PartModelInfo* out);

// --- DetectParts ----------------------------------------------------------------------------

/// Everything of the request but the stop predicate (the service sets it from the call).
/// Part types are checked for form, not against the library.
absl::StatusOr<DetectRequest> DetectRequestFromProto(const v1::DetectPartsRequest& request,
                                                     const ConvertLimits& limits);

v1::DetectionOutcome OutcomeToProto(Outcome outcome);
/// "ok", "no_part_found", "none_pickable": metric labels.
const char* OutcomeLabel(Outcome outcome);
v1::InstanceRejection RejectionToProto(Rejection rejection);
/// "none", "low_score", "occluded", ...: metric labels.
const char* RejectionLabel(Rejection rejection);

/// Points (and normals, and labels when they are parallel) packed as float32 / uint32
/// little-endian, in frame "base".
void SceneCloudToProto(const Cloud& cloud_B, const std::vector<uint32_t>& labels,
                       common::v1::PointCloud* out);
/// Every field of the response. `request` gives the frame id and stamp, whether the nominal
/// intrinsics were used and whether a bin ROI was given.
void DetectResultToProto(const DetectResult& result, const v1::DetectPartsRequest& request,
                         v1::DetectPartsResponse* out);

// --- Localization ---------------------------------------------------------------------------

/// The camera inputs of LocateFixture / LocateStation (`field` = "input"): the frame as for
/// DetectParts, x_base_camera and x_world_base_prior required, intrinsics as for DetectParts,
/// a known method (UNSPECIFIED means AUTO).
absl::StatusOr<LocalizationRequest> LocalizationRequestFromProto(const v1::LocalizationInput& input,
                                                                 absl::string_view field,
                                                                 const ConvertLimits& limits);
v1::LocalizationOutcome LocalizationOutcomeToProto(LocalizationOutcome outcome);
void LocalizationQualityToProto(const LocalizationQuality& quality, v1::LocalizationQuality* out);
void LocateFixtureResultToProto(const LocalizationResult& result, v1::LocateFixtureResponse* out);
void LocateStationResultToProto(const LocalizationResult& result, v1::LocateStationResponse* out);

}  // namespace cell::perception
