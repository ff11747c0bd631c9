// Conversions of convert.h for DetectParts: the request (frame, camera, part types, region of
// interest, options) and the result (instances, scene cloud, timings, outcome).
#include <cstring>
#include <set>

#include "absl/strings/str_cat.h"
#include "services/common/core/status_macros.h"
#include "services/perception/grpc/convert.h"
#include "services/perception/grpc/convert_util.h"

namespace cell::perception {
namespace {

namespace cpb = ::cell::common::v1;
using internal::At;
using internal::CheckPositive;
using internal::Sub;

absl::StatusOr<Eigen::Vector3d> PositiveSize(const cpb::Vector3& v, const std::string& field) {
  for (auto [name, value] : {std::pair{"x", v.x()}, std::pair{"y", v.y()}, std::pair{"z", v.z()}}) {
    CELL_RETURN_IF_ERROR(CheckPositive(Sub(field, name), value));
  }
  return Eigen::Vector3d(v.x(), v.y(), v.z());
}

absl::Status RoiFromProto(const v1::RegionOfInterest& roi, DetectRequest* out) {
  switch (roi.region_case()) {
    case v1::RegionOfInterest::kBin: {
      const v1::BinRegion& bin = roi.bin();
      BinRegion region;
      CELL_ASSIGN_OR_RETURN(
          region.X_B_bin,
          RequiredPoseFromProto(bin.has_x_base_bin(), bin.x_base_bin(), "roi.bin.x_base_bin"));
      CELL_ASSIGN_OR_RETURN(region.inner_size,
                            PositiveSize(bin.inner_size(), "roi.bin.inner_size"));
      out->bin = region;
      out->refine_bin = bin.refine();
      return absl::OkStatus();
    }
    case v1::RegionOfInterest::kBox: {
      const cpb::OrientedBox& box = roi.box();
      CELL_ASSIGN_OR_RETURN(out->X_B_box,
                            RequiredPoseFromProto(box.has_pose(), box.pose(), "roi.box.pose"));
      CELL_ASSIGN_OR_RETURN(out->box_size, PositiveSize(box.size(), "roi.box.size"));
      return absl::OkStatus();
    }
    case v1::RegionOfInterest::REGION_NOT_SET:
      return absl::OkStatus();
  }
  return absl::OkStatus();
}

absl::Status OptionsFromProto(const v1::DetectOptions& options, DetectRequest* out) {
  if (options.max_instances() > kMaxInstances) {
    return internal::Invalid(
        "options.max_instances", options.max_instances(),
        absl::StrCat("must be at most ", kMaxInstances, " (0 means the configured limit)"));
  }
  CELL_RETURN_IF_ERROR(internal::CheckInRange("options.min_score", options.min_score(), 0, 1));
  CELL_RETURN_IF_ERROR(internal::CheckInRange("options.scene_voxel_size",
                                              options.scene_voxel_size(), 0, kMaxSceneVoxel));
  CELL_ASSIGN_OR_RETURN(out->estimator,
                        EstimatorFromProto(options.estimator(), "options.estimator"));
  out->max_instances = static_cast<int>(options.max_instances());
  out->min_score = options.min_score();
  out->scene_voxel = static_cast<float>(options.scene_voxel_size());
  out->want_scene_cloud = !options.omit_scene_cloud();
  out->include_rejected = options.include_rejected();
  return absl::OkStatus();
}

void PackFloats(const std::vector<Eigen::Vector3f>& v, std::string* out) {
  out->resize(12 * v.size());
  for (size_t i = 0; i < v.size(); ++i) std::memcpy(&(*out)[12 * i], v[i].data(), 12);
}

}  // namespace

absl::StatusOr<DetectRequest> DetectRequestFromProto(const v1::DetectPartsRequest& request,
                                                     const ConvertLimits& limits) {
  DetectRequest out;
  if (!request.has_frame()) return absl::InvalidArgumentError("frame is unset (required)");
  CELL_ASSIGN_OR_RETURN(out.image,
                        RgbdImageFromProto(request.frame(), "frame", limits.max_frame_pixels));
  const bool nominal = !request.has_intrinsics();
  CELL_ASSIGN_OR_RETURN(
      out.intrinsics,
      IntrinsicsFromProto(nominal ? request.frame().intrinsics() : request.intrinsics(),
                          nominal ? "frame.intrinsics" : "intrinsics", out.image.width,
                          out.image.height, "frame.depth"));
  CELL_RETURN_IF_ERROR(
      DepthRangeFromProto(request.frame(), "frame", &out.depth_min, &out.depth_max));
  CELL_ASSIGN_OR_RETURN(out.X_BC, RequiredPoseFromProto(request.has_x_base_camera(),
                                                        request.x_base_camera(), "x_base_camera"));
  if (request.part_types().empty()) {
    return absl::InvalidArgumentError("part_types is empty: name at least one part type");
  }
  std::set<std::string> seen;
  for (int i = 0; i < request.part_types_size(); ++i) {
    const std::string& type = request.part_types(i);
    if (!IsPartTypeId(type)) {
      return absl::InvalidArgumentError(absl::StrCat(At("part_types", i), " = '", type,
                                                     "' is not a part type id [a-z0-9_]{1,64}"));
    }
    if (!seen.insert(type).second) {
      return absl::InvalidArgumentError(
          absl::StrCat(At("part_types", i), " = '", type, "' is listed twice"));
    }
    out.part_types.push_back(type);
  }
  CELL_RETURN_IF_ERROR(RoiFromProto(request.roi(), &out));
  CELL_RETURN_IF_ERROR(OptionsFromProto(request.options(), &out));
  return out;
}

// --- Results --------------------------------------------------------------------------------

v1::DetectionOutcome OutcomeToProto(Outcome outcome) {
  switch (outcome) {
    case Outcome::kOk:
      return v1::DETECTION_OUTCOME_OK;
    case Outcome::kNoPartFound:
      return v1::DETECTION_OUTCOME_NO_PART_FOUND;
    case Outcome::kNonePickable:
      return v1::DETECTION_OUTCOME_NONE_PICKABLE;
  }
  return v1::DETECTION_OUTCOME_UNSPECIFIED;
}

const char* OutcomeLabel(Outcome outcome) {
  switch (outcome) {
    case Outcome::kOk:
      return "ok";
    case Outcome::kNoPartFound:
      return "no_part_found";
    case Outcome::kNonePickable:
      return "none_pickable";
  }
  return "unspecified";
}

v1::InstanceRejection RejectionToProto(Rejection rejection) {
  switch (rejection) {
    case Rejection::kNone:
      return v1::INSTANCE_REJECTION_NONE;
    case Rejection::kLowScore:
      return v1::INSTANCE_REJECTION_LOW_SCORE;
    case Rejection::kOccluded:
      return v1::INSTANCE_REJECTION_OCCLUDED;
    case Rejection::kCovered:
      return v1::INSTANCE_REJECTION_COVERED;
    case Rejection::kFreeSpaceViolation:
      return v1::INSTANCE_REJECTION_FREE_SPACE_VIOLATION;
    case Rejection::kOutsideRoi:
      return v1::INSTANCE_REJECTION_OUTSIDE_ROI;
    case Rejection::kGraspSideHidden:
      return v1::INSTANCE_REJECTION_GRASP_SIDE_HIDDEN;
    case Rejection::kUncertainPose:
      return v1::INSTANCE_REJECTION_UNCERTAIN_POSE;
    case Rejection::kOutOfView:
      return v1::INSTANCE_REJECTION_OUT_OF_VIEW;
  }
  return v1::INSTANCE_REJECTION_UNSPECIFIED;
}

const char* RejectionLabel(Rejection rejection) {
  switch (rejection) {
    case Rejection::kNone:
      return "none";
    case Rejection::kLowScore:
      return "low_score";
    case Rejection::kOccluded:
      return "occluded";
    case Rejection::kCovered:
      return "covered";
    case Rejection::kFreeSpaceViolation:
      return "free_space_violation";
    case Rejection::kOutsideRoi:
      return "outside_roi";
    case Rejection::kGraspSideHidden:
      return "grasp_side_hidden";
    case Rejection::kUncertainPose:
      return "uncertain_pose";
    case Rejection::kOutOfView:
      return "out_of_view";
  }
  return "unspecified";
}

void SceneCloudToProto(const Cloud& cloud_B, const std::vector<uint32_t>& labels,
                       cpb::PointCloud* out) {
  out->set_frame("base");
  out->set_num_points(static_cast<uint32_t>(cloud_B.size()));
  PackFloats(cloud_B.points, out->mutable_xyz());
  if (cloud_B.has_normals()) PackFloats(cloud_B.normals, out->mutable_normals());
  if (!labels.empty() && labels.size() == cloud_B.size()) {
    std::string* bytes = out->mutable_labels();
    bytes->resize(4 * labels.size());
    std::memcpy(bytes->data(), labels.data(), 4 * labels.size());
  }
}

void DetectResultToProto(const DetectResult& result, const v1::DetectPartsRequest& request,
                         v1::DetectPartsResponse* out) {
  const uint64_t frame_id = request.frame().frame_id();
  out->set_outcome(OutcomeToProto(result.outcome));
  out->set_message(result.message);
  for (size_t i = 0; i < result.instances.size(); ++i) {
    const Instance& in = result.instances[i];
    v1::PartInstance* p = out->add_instances();
    p->set_instance_id(absl::StrCat("f", frame_id, "-i", i + 1));
    p->set_cloud_label(in.label);
    p->set_part_type(in.part_type);
    PoseToProto(in.X_BP, p->mutable_x_base_part());
    p->set_score(in.score);
    p->set_visibility(in.visibility);
    p->set_pickability(in.pickability);
    p->set_rank(static_cast<uint32_t>(std::max(in.rank, 0)));
    p->set_rejection(RejectionToProto(in.rejection));
    p->set_rejection_detail(in.rejection_detail);
    p->set_fit_rmse(in.fit_rmse);
    p->set_inlier_points(static_cast<uint32_t>(std::max(in.inlier_points, 0)));
    p->set_free_space_violation(in.free_space_violation);
    p->set_height_above_bin_floor(in.height_above_bin_floor);
    p->set_position_stddev(in.position_stddev);
    p->set_rotation_stddev(in.rotation_stddev);
    p->set_estimator(EstimatorToProto(in.estimator));
  }
  if (!request.options().omit_scene_cloud()) {
    cpb::PointCloud* cloud = out->mutable_scene_cloud();
    SceneCloudToProto(result.scene_cloud, result.scene_labels, cloud);
    if (request.frame().has_stamp()) *cloud->mutable_stamp() = request.frame().stamp();
  }
  if (request.roi().has_bin()) PoseToProto(result.X_B_bin, out->mutable_x_base_bin());
  out->set_bin_refined(result.bin_refined);
  out->set_valid_depth_fraction(result.valid_depth_fraction);
  out->set_used_nominal_intrinsics(!request.has_intrinsics());
  out->set_frame_id(frame_id);
  v1::StageTimings* t = out->mutable_timings();
  t->set_preprocess_s(result.timings.preprocess);
  t->set_segmentation_s(result.timings.segmentation);
  t->set_pose_s(result.timings.pose);
  t->set_refine_s(result.timings.refine);
  t->set_verify_s(result.timings.verify);
  t->set_total_s(result.timings.total);
}

}  // namespace cell::perception
