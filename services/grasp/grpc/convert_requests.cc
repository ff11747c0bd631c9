// Conversions of convert.h for the PlanGrasps and PlanPlacement requests.
#include <algorithm>
#include <optional>
#include <set>
#include <string>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_join.h"
#include "services/common/core/status_macros.h"
#include "services/grasp/grpc/convert.h"
#include "services/grasp/grpc/convert_util.h"

namespace cell::grasp {
namespace {

namespace cpb = ::cell::common::v1;
namespace mpb = ::cell::motion::v1;
using internal::At;
using internal::CheckInRange;
using internal::CheckNonNegative;
using internal::Sub;

absl::Status CheckStation(const std::string& station, const ConvertContext& context) {
  if (station.empty() || context.cell == nullptr || context.cell->FindStation(station) != nullptr) {
    return absl::OkStatus();
  }
  std::vector<std::string> names;
  for (const model::Station& s : context.cell->stations) names.push_back(s.name);
  return absl::InvalidArgumentError(
      absl::StrCat("station_id = '", station,
                   "' is not a station of the cell (stations: ", absl::StrJoin(names, ", "), ")"));
}

/// The motion scene the reachability check sends on: x_world_base placed; for PlanGrasps
/// (`cloud_is_occupancy`) the occupancy left to the planner.
absl::Status CheckScene(const mpb::PlanningScene& scene, bool reachability,
                        bool cloud_is_occupancy) {
  if (!reachability) return absl::OkStatus();
  CELL_RETURN_IF_ERROR(
      RequiredPoseFromProto(scene.has_x_world_base(), scene.x_world_base(), "scene.x_world_base")
          .status());
  if (cloud_is_occupancy && scene.has_occupancy()) {
    return absl::InvalidArgumentError(
        "scene.occupancy is set: the planner adds scene_cloud as the occupancy (leave it unset)");
  }
  return absl::OkStatus();
}

absl::Status CheckDistance(absl::string_view field, double value) {
  return CheckInRange(field, value, 0, kMaxDistance);
}

absl::Status GraspOptionsFromProto(const v1::GraspOptions& o, PlanGraspsIn* out) {
  if (o.max_grasps() > kMaxGrasps) {
    return internal::Invalid(
        "options.max_grasps", o.max_grasps(),
        absl::StrCat("must be at most ", kMaxGrasps, " (0 means the configured limit)"));
  }
  if (o.max_rejected_reported() > kMaxRejectedReported) {
    return internal::Invalid("options.max_rejected_reported", o.max_rejected_reported(),
                             absl::StrCat("must be at most ", kMaxRejectedReported));
  }
  CELL_RETURN_IF_ERROR(CheckInRange("options.min_score", o.min_score(), 0, 1));
  CELL_RETURN_IF_ERROR(CheckDistance("options.approach_distance", o.approach_distance()));
  CELL_RETURN_IF_ERROR(CheckDistance("options.lift_height", o.lift_height()));
  out->max_grasps = o.max_grasps();
  out->min_score = o.min_score();
  out->model_free_fallback = o.model_free_fallback();
  out->approach_distance = o.approach_distance();
  out->lift_height = o.lift_height();
  out->max_rejected_reported = o.max_rejected_reported();
  return absl::OkStatus();
}

}  // namespace

absl::StatusOr<PlanGraspsIn> PlanGraspsFromProto(const v1::PlanGraspsRequest& request,
                                                 const ConvertContext& context) {
  PlanGraspsIn out;
  if (request.parts().empty()) {
    return absl::InvalidArgumentError(
        "parts is empty: give the detected parts (DetectPartsResponse.instances)");
  }
  std::set<std::string> ids;
  for (int i = 0; i < request.parts_size(); ++i) {
    CELL_ASSIGN_OR_RETURN(PartIn part, PartInFromProto(request.parts(i), At("parts", i), context));
    if (!ids.insert(part.instance_id).second) {
      return absl::InvalidArgumentError(
          absl::StrCat(At("parts", i), ".instance_id = '", part.instance_id, "' is listed twice"));
    }
    out.parts.push_back(std::move(part));
  }
  std::set<std::string> targets;
  for (int i = 0; i < request.target_instance_ids_size(); ++i) {
    const std::string& id = request.target_instance_ids(i);
    if (ids.count(id) == 0) {
      return absl::InvalidArgumentError(absl::StrCat(At("target_instance_ids", i), " = '", id,
                                                     "' is not the instance_id of any of parts"));
    }
    if (!targets.insert(id).second) {
      return absl::InvalidArgumentError(
          absl::StrCat(At("target_instance_ids", i), " = '", id, "' is listed twice"));
    }
    out.target_instance_ids.push_back(id);
  }
  CELL_RETURN_IF_ERROR(GraspOptionsFromProto(request.options(), &out));
  CELL_ASSIGN_OR_RETURN(out.cloud, SceneCloudFromProto(request.scene_cloud(), "scene_cloud"));
  if (out.model_free_fallback && out.cloud.points.empty()) {
    return absl::InvalidArgumentError(
        "scene_cloud is empty: options.model_free_fallback samples grasps on the segmented "
        "scene cloud (DetectPartsResponse.scene_cloud)");
  }
  CELL_ASSIGN_OR_RETURN(
      out.gripper,
      GripperSelectionFromProto(request.has_gripper(), request.gripper(), "gripper", context));
  CELL_ASSIGN_OR_RETURN(out.bin, BinFromProto(request.has_bin(), request.bin(), "bin"));
  CELL_RETURN_IF_ERROR(CheckStation(request.station_id(), context));
  CELL_RETURN_IF_ERROR(CheckJointState(request.start(), "start"));
  CELL_RETURN_IF_ERROR(CheckJointState(request.carry_posture(), "carry_posture"));
  CELL_ASSIGN_OR_RETURN(out.R_B_T_carry,
                        CarryOrientation(request.carry_posture(), request.start(), context));
  CELL_RETURN_IF_ERROR(CheckScene(request.scene(), !request.options().skip_reachability(), true));
  return out;
}

absl::StatusOr<std::optional<Eigen::Matrix3d>> CarryOrientation(
    const common::v1::JointState& posture, const common::v1::JointState& start,
    const ConvertContext& context) {
  if (context.robot == nullptr) return std::optional<Eigen::Matrix3d>();
  if (context.carry_default == nullptr && posture.names_size() == 0) {
    return std::optional<Eigen::Matrix3d>();
  }
  const std::vector<std::string>& joints = context.robot->actuated_joints();
  auto index = [&](const std::string& name) -> int {
    const auto it = std::find(joints.begin(), joints.end(), name);
    return it == joints.end() ? -1 : static_cast<int>(it - joints.begin());
  };
  Eigen::VectorXd q = Eigen::VectorXd::Zero(static_cast<int>(joints.size()));
  if (context.carry_default != nullptr) {
    q = *context.carry_default;
  } else {
    for (int i = 0; i < start.names_size() && i < start.positions_size(); ++i) {
      if (const int k = index(start.names(i)); k >= 0) q[k] = start.positions(i);
    }
  }
  for (int i = 0; i < posture.names_size(); ++i) {
    const int k = index(posture.names(i));
    if (k < 0) {
      return absl::InvalidArgumentError(absl::StrCat(At("carry_posture.names", i), " = '",
                                                     posture.names(i),
                                                     "' is not an actuated joint of the robot"));
    }
    q[k] = posture.positions(i);
  }
  absl::StatusOr<Eigen::Isometry3d> X_B_T = context.robot->ForwardKinematics(q, context.tcp_link);
  if (!X_B_T.ok()) {
    return absl::InvalidArgumentError(absl::StrCat("carry_posture: ", X_B_T.status().message()));
  }
  return std::optional<Eigen::Matrix3d>(X_B_T->linear());
}

absl::StatusOr<GraspPlanner::PlacementIn> PlanPlacementFromProto(
    const v1::PlanPlacementRequest& request, const ConvertContext& context) {
  GraspPlanner::PlacementIn out;
  PlacementRequestIn& r = out.request;
  r.part = context.parts != nullptr ? context.parts->Find(request.part_type()) : nullptr;
  if (r.part == nullptr) {
    std::vector<std::string> names;
    if (context.parts != nullptr) {
      for (const model::PartType& p : context.parts->parts()) names.push_back(p.name);
    }
    return absl::InvalidArgumentError(absl::StrCat("part_type = '", request.part_type(),
                                                   "' is not in the part library (it has ",
                                                   absl::StrJoin(names, ", "), ")"));
  }
  out.part_type = request.part_type();
  CELL_ASSIGN_OR_RETURN(
      r.X_T_P, RequiredPoseFromProto(request.has_x_tcp_part(), request.x_tcp_part(), "x_tcp_part"));
  switch (request.target_case()) {
    case v1::PlanPlacementRequest::kFixture: {
      const v1::FixtureTarget& f = request.fixture();
      if (f.fixture_id().empty()) {
        return absl::InvalidArgumentError("fixture.fixture_id is empty: name the cell's fixture");
      }
      if (context.cell != nullptr && f.fixture_id() != "fixture" &&
          f.fixture_id() != context.cell->fixture.solid) {
        return absl::InvalidArgumentError(absl::StrCat("fixture.fixture_id = '", f.fixture_id(),
                                                       "' is not the cell's fixture ('",
                                                       context.cell->fixture.solid, "')"));
      }
      r.target = PlacementRequestIn::Target::kFixture;
      CELL_ASSIGN_OR_RETURN(r.X_B_fixture,
                            RequiredPoseFromProto(f.has_x_base_fixture(), f.x_base_fixture(),
                                                  "fixture.x_base_fixture"));
      break;
    }
    case v1::PlanPlacementRequest::kConveyor: {
      const v1::ConveyorTarget& c = request.conveyor();
      r.target = PlacementRequestIn::Target::kConveyor;
      CELL_ASSIGN_OR_RETURN(r.X_B_conveyor,
                            RequiredPoseFromProto(c.has_x_base_conveyor(), c.x_base_conveyor(),
                                                  "conveyor.x_base_conveyor"));
      CELL_RETURN_IF_ERROR(CheckDistance("conveyor.release_height", c.release_height()));
      r.release_height = c.release_height();
      break;
    }
    case v1::PlanPlacementRequest::TARGET_NOT_SET:
      return absl::InvalidArgumentError("target is unset (required: fixture or conveyor)");
  }
  CELL_ASSIGN_OR_RETURN(
      out.gripper,
      GripperSelectionFromProto(request.has_gripper(), request.gripper(), "gripper", context));
  CELL_RETURN_IF_ERROR(CheckNonNegative("grasp_width", request.grasp_width()));
  if (request.grasp_width() > out.gripper.width_max) {
    return absl::InvalidArgumentError(absl::StrCat("grasp_width = ", request.grasp_width(),
                                                   " m exceeds the gripper's width_max ",
                                                   out.gripper.width_max, " m"));
  }
  r.grasp_width = request.grasp_width();
  const v1::PlacementOptions& o = request.options();
  CELL_RETURN_IF_ERROR(CheckDistance("options.approach_distance", o.approach_distance()));
  CELL_RETURN_IF_ERROR(CheckDistance("options.retreat_distance", o.retreat_distance()));
  CELL_RETURN_IF_ERROR(CheckDistance("options.release_margin", o.release_margin()));
  r.approach_distance = o.approach_distance();
  r.retreat_distance = o.retreat_distance();
  r.release_margin = o.release_margin();
  CELL_RETURN_IF_ERROR(CheckJointState(request.start(), "start"));
  CELL_RETURN_IF_ERROR(CheckScene(request.scene(), !o.skip_reachability(), false));
  return out;
}

}  // namespace cell::grasp
