// Conversions of convert.h for the gripper, the bin and the detected parts.
#include <string>
#include <vector>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_join.h"
#include "services/common/core/status_macros.h"
#include "services/grasp/core/gripper.h"
#include "services/grasp/grpc/convert.h"
#include "services/grasp/grpc/convert_util.h"

namespace cell::grasp {
namespace {

namespace cpb = ::cell::common::v1;
namespace ppb = ::cell::perception::v1;
using internal::CheckInRange;
using internal::CheckNonNegative;
using internal::CheckPositive;
using internal::Sub;

std::string Names(const std::map<std::string, Gripper>* grippers) {
  std::vector<std::string> names;
  if (grippers != nullptr) {
    for (const auto& [name, g] : *grippers) names.push_back(name);
  }
  return names.empty() ? "none" : absl::StrJoin(names, ", ");
}

std::string PartNames(const model::PartLibrary& parts) {
  std::vector<std::string> names;
  for (const model::PartType& p : parts.parts()) names.push_back(p.name);
  return names.empty() ? "none" : absl::StrJoin(names, ", ");
}

}  // namespace

absl::StatusOr<Gripper> GripperFromProto(const v1::GripperModel& model, absl::string_view field) {
  Gripper g;
  g.name = model.name();
  g.width_min = model.width_min();
  g.width_max = model.width_max();
  g.force_max = model.force_max();
  g.speed_max = model.speed_max();
  CELL_ASSIGN_OR_RETURN(g.X_flange_tcp,
                        RequiredPoseFromProto(model.has_x_flange_tcp(), model.x_flange_tcp(),
                                              Sub(field, "x_flange_tcp")));
  CELL_ASSIGN_OR_RETURN(g.palm, ShapesFromProto(model.palm(), Sub(field, "palm")));
  CELL_ASSIGN_OR_RETURN(g.finger, ShapesFromProto(model.finger(), Sub(field, "finger")));
  g.pad_length = model.pad_length();
  g.pad_width = model.pad_width();
  g.friction_coefficient = model.friction_coefficient();
  if (!g.finger.empty()) g.pad_center_z = g.finger.front().X_parent_shape.translation().z();
  CELL_RETURN_IF_ERROR(ValidateGripper(g, std::string(field)));
  return g;
}

void GripperToProto(const Gripper& g, v1::GripperModel* out) {
  out->set_name(g.name);
  out->set_width_min(g.width_min);
  out->set_width_max(g.width_max);
  out->set_force_max(g.force_max);
  out->set_speed_max(g.speed_max);
  PoseToProto(g.X_flange_tcp, out->mutable_x_flange_tcp());
  ShapesToProto(g.palm, out->mutable_palm());
  ShapesToProto(g.finger, out->mutable_finger());
  out->set_pad_length(g.pad_length);
  out->set_pad_width(g.pad_width);
  out->set_friction_coefficient(g.friction_coefficient);
}

absl::StatusOr<Gripper> GripperSelectionFromProto(bool has, const v1::GripperSelection& selection,
                                                  absl::string_view field,
                                                  const ConvertContext& context) {
  switch (has ? selection.gripper_case() : v1::GripperSelection::GRIPPER_NOT_SET) {
    case v1::GripperSelection::kGripperId: {
      const std::string& id = selection.gripper_id();
      if (context.grippers != nullptr) {
        if (auto it = context.grippers->find(id); it != context.grippers->end()) return it->second;
      }
      return absl::InvalidArgumentError(absl::StrCat(
          Sub(field, "gripper_id"), " = '", id,
          "' is not a configured gripper (configured: ", Names(context.grippers), ")"));
    }
    case v1::GripperSelection::kModel:
      return GripperFromProto(selection.model(), Sub(field, "model"));
    case v1::GripperSelection::GRIPPER_NOT_SET:
      break;
  }
  return absl::InvalidArgumentError(absl::StrCat(
      field, " is unset (required: a configured gripper_id, e.g. '",
      context.grippers != nullptr && !context.grippers->empty() ? context.grippers->begin()->first
                                                                : "parallel_90",
      "', or a full model)"));
}

absl::StatusOr<Bin> BinFromProto(bool has, const v1::BinModel& bin, absl::string_view field) {
  if (!has) return absl::InvalidArgumentError(absl::StrCat(field, " is unset (required)"));
  Bin out;
  CELL_ASSIGN_OR_RETURN(out.X_B_bin, RequiredPoseFromProto(bin.has_x_base_bin(), bin.x_base_bin(),
                                                           Sub(field, "x_base_bin")));
  const cpb::Vector3& size = bin.inner_size();
  for (auto [axis, v] :
       {std::pair{"x", size.x()}, std::pair{"y", size.y()}, std::pair{"z", size.z()}}) {
    CELL_RETURN_IF_ERROR(CheckPositive(Sub(Sub(field, "inner_size"), axis), v));
  }
  out.inner_size = Eigen::Vector3d(size.x(), size.y(), size.z());
  CELL_RETURN_IF_ERROR(CheckPositive(Sub(field, "wall_thickness"), bin.wall_thickness()));
  CELL_RETURN_IF_ERROR(CheckNonNegative(Sub(field, "wall_clearance"), bin.wall_clearance()));
  out.wall_thickness = bin.wall_thickness();
  out.wall_clearance = bin.wall_clearance();
  return out;
}

void BinToProto(const Bin& bin, v1::BinModel* out) {
  PoseToProto(bin.X_B_bin, out->mutable_x_base_bin());
  out->mutable_inner_size()->set_x(bin.inner_size.x());
  out->mutable_inner_size()->set_y(bin.inner_size.y());
  out->mutable_inner_size()->set_z(bin.inner_size.z());
  out->set_wall_thickness(bin.wall_thickness);
  out->set_wall_clearance(bin.wall_clearance);
}

absl::StatusOr<PartIn> PartInFromProto(const ppb::PartInstance& part, absl::string_view field,
                                       const ConvertContext& context) {
  PartIn out;
  if (part.instance_id().empty()) {
    return absl::InvalidArgumentError(
        absl::StrCat(Sub(field, "instance_id"), " is empty (perception's instance id)"));
  }
  out.instance_id = part.instance_id();
  out.cloud_label = part.cloud_label();
  if (context.parts == nullptr || context.parts->Find(part.part_type()) == nullptr) {
    return absl::InvalidArgumentError(absl::StrCat(
        Sub(field, "part_type"), " = '", part.part_type(), "' is not in the part library (it has ",
        context.parts != nullptr ? PartNames(*context.parts) : "none", ")"));
  }
  out.part_type = part.part_type();
  CELL_ASSIGN_OR_RETURN(out.X_B_P, RequiredPoseFromProto(part.has_x_base_part(), part.x_base_part(),
                                                         Sub(field, "x_base_part")));
  CELL_RETURN_IF_ERROR(CheckInRange(Sub(field, "pickability"), part.pickability(), 0, 1));
  CELL_RETURN_IF_ERROR(CheckNonNegative(Sub(field, "position_stddev"), part.position_stddev()));
  CELL_RETURN_IF_ERROR(CheckNonNegative(Sub(field, "rotation_stddev"), part.rotation_stddev()));
  out.pickability = part.pickability();
  out.pickable = part.rejection() == ppb::INSTANCE_REJECTION_NONE ||
                 part.rejection() == ppb::INSTANCE_REJECTION_UNSPECIFIED;
  out.position_stddev = part.position_stddev();
  out.rotation_stddev = part.rotation_stddev();
  return out;
}

void PartInToProto(const PartIn& part, ppb::PartInstance* out) {
  out->set_instance_id(part.instance_id);
  out->set_cloud_label(part.cloud_label);
  out->set_part_type(part.part_type);
  PoseToProto(part.X_B_P, out->mutable_x_base_part());
  out->set_pickability(part.pickability);
  out->set_rejection(part.pickable ? ppb::INSTANCE_REJECTION_NONE
                                   : ppb::INSTANCE_REJECTION_LOW_SCORE);
  out->set_position_stddev(part.position_stddev);
  out->set_rotation_stddev(part.rotation_stddev);
}

}  // namespace cell::grasp
