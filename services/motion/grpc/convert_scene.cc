// Conversions of convert.h for the planning scene and the planning options.
#include <bit>
#include <cmath>
#include <cstring>
#include <set>

#include "absl/strings/str_cat.h"
#include "services/common/core/status_macros.h"
#include "services/motion/grpc/convert.h"
#include "services/motion/grpc/convert_util.h"

namespace cell::motion {
namespace {

namespace cpb = ::cell::common::v1;
namespace mpb = ::cell::motion::v1;
using internal::At;
using internal::CheckFinite;
using internal::CheckNonNegative;
using internal::Sub;

static_assert(std::endian::native == std::endian::little,
              "PointCloud bytes are little-endian; this host reads them with memcpy");

absl::Status CheckFrame(const std::string& frame, const std::string& field) {
  if (frame == "base" || frame == "world") return absl::OkStatus();
  return absl::InvalidArgumentError(
      absl::StrCat(field, " = '", frame, "' is not a frame of the scene (base or world)"));
}

absl::Status CheckId(const std::string& id, const std::string& field, std::set<std::string>* ids) {
  if (id.empty()) return absl::InvalidArgumentError(absl::StrCat(field, " is empty"));
  if (!ids->insert(id).second) {
    return absl::InvalidArgumentError(
        absl::StrCat(field, " = '", id, "' is not unique among the scene's objects"));
  }
  return absl::OkStatus();
}

absl::StatusOr<OccupancyIn> OccupancyFromProto(const mpb::Occupancy& occupancy,
                                               const std::string& field) {
  OccupancyIn out;
  const cpb::PointCloud& cloud = occupancy.cloud();
  const std::string cf = Sub(field, "cloud");
  const uint64_t n = cloud.num_points();
  if (cloud.xyz().size() != 12 * n) {
    return absl::InvalidArgumentError(absl::StrCat(Sub(cf, "xyz"), " has ", cloud.xyz().size(),
                                                   " bytes, expected 12 x num_points = ", 12 * n));
  }
  if (!cloud.labels().empty() && cloud.labels().size() != 4 * n) {
    return absl::InvalidArgumentError(
        absl::StrCat(Sub(cf, "labels"), " has ", cloud.labels().size(),
                     " bytes, expected 0 or 4 x num_points = ", 4 * n));
  }
  if (n > 0) CELL_RETURN_IF_ERROR(CheckFrame(cloud.frame(), Sub(cf, "frame")));
  out.frame = cloud.frame().empty() ? "base" : cloud.frame();
  out.points.reserve(n);
  for (uint64_t i = 0; i < n; ++i) {
    float p[3];
    std::memcpy(p, cloud.xyz().data() + 12 * i, sizeof(p));
    if (!std::isfinite(p[0]) || !std::isfinite(p[1]) || !std::isfinite(p[2])) {
      return absl::InvalidArgumentError(absl::StrCat(Sub(cf, "xyz"), " point ", i, " = (", p[0],
                                                     ", ", p[1], ", ", p[2], ") is not finite"));
    }
    out.points.emplace_back(p[0], p[1], p[2]);
  }
  if (!cloud.labels().empty()) {
    out.labels.resize(n);
    std::memcpy(out.labels.data(), cloud.labels().data(), 4 * n);
  }
  const double r = occupancy.resolution();
  if (!(r == 0 || (r >= kMinOccupancyResolution && r <= kMaxOccupancyResolution))) {
    return internal::Invalid(Sub(field, "resolution"), r,
                             absl::StrCat("must lie in [", kMinOccupancyResolution, ", ",
                                          kMaxOccupancyResolution, "] m (0 means configured)"));
  }
  out.resolution = r;
  out.ignore_labels.assign(occupancy.ignore_labels().begin(), occupancy.ignore_labels().end());
  return out;
}

}  // namespace

namespace internal {

/// An attached object of the scene or of a pick goal; `ids` collects the scene's ids.
absl::StatusOr<AttachedIn> AttachedFromProto(const mpb::AttachedObject& attached,
                                             const std::string& field,
                                             const ConvertContext& context,
                                             std::set<std::string>* ids) {
  AttachedIn out;
  CELL_RETURN_IF_ERROR(CheckId(attached.id(), Sub(field, "id"), ids));
  out.id = attached.id();
  out.link = attached.link();
  switch (attached.geometry_case()) {
    case mpb::AttachedObject::kPartType:
      if (attached.part_type().empty()) {
        return absl::InvalidArgumentError(absl::StrCat(Sub(field, "part_type"), " is empty"));
      }
      out.part_type = attached.part_type();
      break;
    case mpb::AttachedObject::kShapes: {
      if (attached.shapes().shapes().empty()) {
        return absl::InvalidArgumentError(
            absl::StrCat(Sub(field, "shapes.shapes"), " is empty (at least one shape)"));
      }
      CELL_ASSIGN_OR_RETURN(out.shapes, ShapesFromProto(attached.shapes().shapes(),
                                                        Sub(field, "shapes.shapes"), context));
      break;
    }
    case mpb::AttachedObject::GEOMETRY_NOT_SET:
      return absl::InvalidArgumentError(
          absl::StrCat(field, " has no geometry (set part_type or shapes)"));
  }
  CELL_ASSIGN_OR_RETURN(
      out.X_link_object,
      RequiredPoseFromProto(attached.has_pose(), attached.pose(), Sub(field, "pose")));
  out.touch_links.assign(attached.touch_links().begin(), attached.touch_links().end());
  return out;
}

}  // namespace internal

absl::StatusOr<SceneIn> SceneFromProto(const mpb::PlanningScene& scene, absl::string_view field,
                                       const ConvertContext& context) {
  SceneIn out;
  out.moveit_scene_yaml = scene.moveit_scene_yaml();
  if (scene.has_x_world_base()) {
    CELL_ASSIGN_OR_RETURN(out.X_world_base,
                          PoseFromProto(scene.x_world_base(), Sub(field, "x_world_base")));
  } else if (out.moveit_scene_yaml.empty()) {
    return absl::InvalidArgumentError(absl::StrCat(
        Sub(field, "x_world_base"),
        " is unset (required: it places the cell description around the robot; only a scene "
        "with moveit_scene_yaml may omit it)"));
  }
  for (int i = 0; i < scene.articulations_size(); ++i) {
    const mpb::ArticulationState& a = scene.articulations(i);
    const std::string f = At(Sub(field, "articulations"), i);
    if (a.name().empty()) return absl::InvalidArgumentError(absl::StrCat(f, ".name is empty"));
    CELL_RETURN_IF_ERROR(CheckFinite(Sub(f, "position"), a.position()));
    if (!out.articulations.emplace(a.name(), a.position()).second) {
      return absl::InvalidArgumentError(
          absl::StrCat(f, ".name = '", a.name(), "' is listed twice"));
    }
  }
  std::set<std::string> ids;
  for (int i = 0; i < scene.objects_size(); ++i) {
    const mpb::CollisionObject& o = scene.objects(i);
    const std::string f = At(Sub(field, "objects"), i);
    ObjectIn object;
    CELL_RETURN_IF_ERROR(CheckId(o.id(), Sub(f, "id"), &ids));
    object.id = o.id();
    CELL_RETURN_IF_ERROR(CheckFrame(o.frame(), Sub(f, "frame")));
    object.frame = o.frame();
    CELL_ASSIGN_OR_RETURN(object.X_frame_object,
                          RequiredPoseFromProto(o.has_pose(), o.pose(), Sub(f, "pose")));
    if (o.shapes().empty()) {
      return absl::InvalidArgumentError(
          absl::StrCat(Sub(f, "shapes"), " is empty (at least one shape)"));
    }
    CELL_ASSIGN_OR_RETURN(object.shapes, ShapesFromProto(o.shapes(), Sub(f, "shapes"), context));
    out.objects.push_back(std::move(object));
  }
  if (scene.has_occupancy()) {
    CELL_ASSIGN_OR_RETURN(out.occupancy,
                          OccupancyFromProto(scene.occupancy(), Sub(field, "occupancy")));
  }
  for (int i = 0; i < scene.attached_size(); ++i) {
    CELL_ASSIGN_OR_RETURN(AttachedIn attached,
                          internal::AttachedFromProto(
                              scene.attached(i), At(Sub(field, "attached"), i), context, &ids));
    out.attached.push_back(std::move(attached));
  }
  for (int i = 0; i < scene.allowed_collisions_size(); ++i) {
    const mpb::AllowedCollision& a = scene.allowed_collisions(i);
    const std::string f = At(Sub(field, "allowed_collisions"), i);
    if (a.a().empty()) return absl::InvalidArgumentError(absl::StrCat(f, ".a is empty"));
    if (a.b().empty()) return absl::InvalidArgumentError(absl::StrCat(f, ".b is empty"));
    out.allowed_collisions.emplace_back(a.a(), a.b());
  }
  CELL_RETURN_IF_ERROR(CheckNonNegative(Sub(field, "padding"), scene.padding()));
  out.padding = scene.padding();
  CELL_RETURN_IF_ERROR(CheckNonNegative(Sub(field, "gripper_width"), scene.gripper_width()));
  // The message cannot tell "closed" from "unset": 0 takes the width from the start state.
  out.gripper_width = scene.gripper_width() > 0 ? scene.gripper_width() : -1.0;
  return out;
}

absl::StatusOr<PlanningOptions> PlanningOptionsFromProto(const mpb::PlanningOptions& options,
                                                         absl::string_view field) {
  PlanningOptions out;
  switch (options.planner()) {
    case mpb::PLANNER_TYPE_UNSPECIFIED:
    case mpb::PLANNER_TYPE_DEFAULT:
      out.planner = PlannerKind::kDefault;
      break;
    case mpb::PLANNER_TYPE_RRT_CONNECT:
      out.planner = PlannerKind::kRrtConnect;
      break;
    case mpb::PLANNER_TYPE_RRT_STAR:
      out.planner = PlannerKind::kRrtStar;
      break;
    case mpb::PLANNER_TYPE_PRM:
      out.planner = PlannerKind::kPrm;
      break;
    case mpb::PLANNER_TYPE_BIT_STAR:
      out.planner = PlannerKind::kBitStar;
      break;
    default:
      return absl::InvalidArgumentError(absl::StrCat(Sub(field, "planner"), " = ",
                                                     static_cast<int>(options.planner()),
                                                     " is not a PlannerType value"));
  }
  CELL_RETURN_IF_ERROR(CheckNonNegative(Sub(field, "timeout_s"), options.timeout_s()));
  out.timeout_s = options.timeout_s();
  const std::pair<const char*, double> scalings[] = {
      {"velocity_scaling", options.velocity_scaling()},
      {"acceleration_scaling", options.acceleration_scaling()},
      {"jerk_scaling", options.jerk_scaling()}};
  for (const auto& [name, value] : scalings) {
    CELL_RETURN_IF_ERROR(internal::CheckZeroOrInHalfOpen(Sub(field, name), value, 1.0, "1"));
  }
  out.velocity_scaling = options.velocity_scaling() == 0 ? 1.0 : options.velocity_scaling();
  out.acceleration_scaling =
      options.acceleration_scaling() == 0 ? 1.0 : options.acceleration_scaling();
  out.jerk_scaling = options.jerk_scaling() == 0 ? 1.0 : options.jerk_scaling();
  CELL_RETURN_IF_ERROR(internal::CheckZeroOrInHalfOpen(
      Sub(field, "validation_step"), options.validation_step(), 0.005, "0.005 m"));
  out.validation_step = options.validation_step();
  out.skip_smoothing = options.skip_smoothing();
  out.seed = options.seed();
  return out;
}

absl::StatusOr<CartesianOptions> CartesianOptionsFromProto(const mpb::CartesianOptions& options,
                                                           absl::string_view field) {
  const std::pair<const char*, double> values[] = {
      {"max_step", options.max_step()},
      {"max_rotation_step", options.max_rotation_step()},
      {"min_manipulability", options.min_manipulability()},
      {"max_joint_step", options.max_joint_step()}};
  for (const auto& [name, value] : values) {
    CELL_RETURN_IF_ERROR(CheckNonNegative(Sub(field, name), value));
  }
  CartesianOptions out;
  out.max_step = options.max_step();
  out.max_rotation_step = options.max_rotation_step();
  out.min_manipulability = options.min_manipulability();
  out.max_joint_step = options.max_joint_step();
  return out;
}

}  // namespace cell::motion
