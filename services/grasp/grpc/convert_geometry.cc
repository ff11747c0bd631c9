// Conversions of convert.h for poses, shapes, the scene cloud and joint states.
#include <bit>
#include <cmath>
#include <cstring>

#include "absl/strings/str_cat.h"
#include "services/common/core/status_macros.h"
#include "services/grasp/grpc/convert.h"
#include "services/grasp/grpc/convert_util.h"

namespace cell::grasp {
namespace {

namespace cpb = ::cell::common::v1;
using internal::At;
using internal::CheckFinite;
using internal::CheckNonNegative;
using internal::CheckPositive;
using internal::Sub;

static_assert(std::endian::native == std::endian::little,
              "packed cloud bytes are little-endian; this adapter reads them in place");

absl::Status AppendShape(const cpb::PlacedShape& placed, const std::string& field,
                         std::vector<model::PlacedShape>* out) {
  model::PlacedShape result;
  CELL_ASSIGN_OR_RETURN(
      result.X_parent_shape,
      RequiredPoseFromProto(placed.has_pose(), placed.pose(), Sub(field, "pose")));
  const std::string f = Sub(field, "shape");
  const cpb::Shape& shape = placed.shape();
  model::Shape& s = result.shape;
  switch (shape.geometry_case()) {
    case cpb::Shape::kBox: {
      const cpb::Vector3& size = shape.box().size();
      for (auto [axis, v] :
           {std::pair{"x", size.x()}, std::pair{"y", size.y()}, std::pair{"z", size.z()}}) {
        CELL_RETURN_IF_ERROR(CheckPositive(Sub(Sub(f, "box.size"), axis), v));
      }
      s.type = model::ShapeType::kBox;
      s.size = Eigen::Vector3d(size.x(), size.y(), size.z());
      break;
    }
    case cpb::Shape::kSphere:
      CELL_RETURN_IF_ERROR(CheckPositive(Sub(f, "sphere.radius"), shape.sphere().radius()));
      s.type = model::ShapeType::kSphere;
      s.radius = shape.sphere().radius();
      break;
    case cpb::Shape::kCylinder:
      CELL_RETURN_IF_ERROR(CheckPositive(Sub(f, "cylinder.radius"), shape.cylinder().radius()));
      CELL_RETURN_IF_ERROR(CheckPositive(Sub(f, "cylinder.length"), shape.cylinder().length()));
      s.type = model::ShapeType::kCylinder;
      s.radius = shape.cylinder().radius();
      s.length = shape.cylinder().length();
      break;
    case cpb::Shape::kCapsule: {
      const double r = shape.capsule().radius(), l = shape.capsule().length();
      CELL_RETURN_IF_ERROR(CheckPositive(Sub(f, "capsule.radius"), r));
      CELL_RETURN_IF_ERROR(CheckNonNegative(Sub(f, "capsule.length"), l));
      // The exact union: the cylindrical part and one sphere per cap.
      if (l > 0) {
        model::PlacedShape cylinder = result;
        cylinder.shape.type = model::ShapeType::kCylinder;
        cylinder.shape.radius = r;
        cylinder.shape.length = l;
        out->push_back(cylinder);
      }
      for (double z : l > 0 ? std::vector<double>{-l / 2, l / 2} : std::vector<double>{0.0}) {
        model::PlacedShape cap = result;
        cap.shape.type = model::ShapeType::kSphere;
        cap.shape.radius = r;
        cap.X_parent_shape = result.X_parent_shape * Eigen::Translation3d(0, 0, z);
        out->push_back(cap);
      }
      return absl::OkStatus();
    }
    case cpb::Shape::kMesh:
      return absl::InvalidArgumentError(
          absl::StrCat(Sub(f, "mesh"), " (uri '", shape.mesh().uri(),
                       "'): gripper shapes must be primitives (box, sphere, cylinder, capsule)"));
    case cpb::Shape::GEOMETRY_NOT_SET:
      return absl::InvalidArgumentError(
          absl::StrCat(f, " has no geometry (set one of box, sphere, cylinder, capsule)"));
  }
  out->push_back(std::move(result));
  return absl::OkStatus();
}

}  // namespace

absl::StatusOr<Eigen::Isometry3d> PoseFromProto(const cpb::Pose& pose, absl::string_view field) {
  const cpb::Vector3& t = pose.translation();
  const cpb::Quaternion& r = pose.rotation();
  for (auto [name, v] : {std::pair{"translation.x", t.x()}, std::pair{"translation.y", t.y()},
                         std::pair{"translation.z", t.z()}, std::pair{"rotation.w", r.w()},
                         std::pair{"rotation.x", r.x()}, std::pair{"rotation.y", r.y()},
                         std::pair{"rotation.z", r.z()}}) {
    CELL_RETURN_IF_ERROR(CheckFinite(Sub(field, name), v));
  }
  Eigen::Quaterniond q(r.w(), r.x(), r.y(), r.z());
  const double norm = q.norm();
  if (!(std::abs(norm - 1.0) <= kUnitQuaternionTolerance)) {
    return absl::InvalidArgumentError(
        absl::StrCat(Sub(field, "rotation"), " = (w ", r.w(), ", x ", r.x(), ", y ", r.y(), ", z ",
                     r.z(), ") has norm ", norm, norm == 0 ? " (unset)" : "",
                     ", expected a unit quaternion (within ", kUnitQuaternionTolerance, ")"));
  }
  q.normalize();
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.linear() = q.toRotationMatrix();
  X.translation() = Eigen::Vector3d(t.x(), t.y(), t.z());
  return X;
}

absl::StatusOr<Eigen::Isometry3d> RequiredPoseFromProto(bool has, const cpb::Pose& pose,
                                                        absl::string_view field) {
  if (!has) {
    return absl::InvalidArgumentError(
        absl::StrCat(field, " is unset (a required pose; unset never means identity)"));
  }
  return PoseFromProto(pose, field);
}

void PoseToProto(const Eigen::Isometry3d& X_AB, cpb::Pose* out) {
  cpb::Vector3* t = out->mutable_translation();
  t->set_x(X_AB.translation().x());
  t->set_y(X_AB.translation().y());
  t->set_z(X_AB.translation().z());
  const Eigen::Quaterniond q(X_AB.rotation());
  cpb::Quaternion* r = out->mutable_rotation();
  r->set_w(q.w());
  r->set_x(q.x());
  r->set_y(q.y());
  r->set_z(q.z());
}

absl::StatusOr<std::vector<model::PlacedShape>> ShapesFromProto(
    const google::protobuf::RepeatedPtrField<cpb::PlacedShape>& shapes, absl::string_view field) {
  std::vector<model::PlacedShape> out;
  for (int i = 0; i < shapes.size(); ++i) {
    CELL_RETURN_IF_ERROR(AppendShape(shapes[i], At(field, i), &out));
  }
  return out;
}

void ShapesToProto(const std::vector<model::PlacedShape>& shapes,
                   google::protobuf::RepeatedPtrField<cpb::PlacedShape>* out) {
  for (const model::PlacedShape& s : shapes) {
    cpb::PlacedShape* p = out->Add();
    PoseToProto(s.X_parent_shape, p->mutable_pose());
    cpb::Shape* shape = p->mutable_shape();
    switch (s.shape.type) {
      case model::ShapeType::kBox: {
        cpb::Vector3* size = shape->mutable_box()->mutable_size();
        size->set_x(s.shape.size.x());
        size->set_y(s.shape.size.y());
        size->set_z(s.shape.size.z());
        break;
      }
      case model::ShapeType::kSphere:
        shape->mutable_sphere()->set_radius(s.shape.radius);
        break;
      case model::ShapeType::kCylinder:
        shape->mutable_cylinder()->set_radius(s.shape.radius);
        shape->mutable_cylinder()->set_length(s.shape.length);
        break;
      case model::ShapeType::kMesh: {
        shape->mutable_mesh()->set_uri(s.shape.mesh_path);
        cpb::Vector3* scale = shape->mutable_mesh()->mutable_scale();
        scale->set_x(s.shape.mesh_scale.x());
        scale->set_y(s.shape.mesh_scale.y());
        scale->set_z(s.shape.mesh_scale.z());
        break;
      }
    }
  }
}

absl::StatusOr<SceneCloud> SceneCloudFromProto(const cpb::PointCloud& cloud,
                                               absl::string_view field) {
  const uint64_t n = cloud.num_points();
  if (!cloud.frame().empty() && cloud.frame() != "base") {
    return absl::InvalidArgumentError(absl::StrCat(Sub(field, "frame"), " = '", cloud.frame(),
                                                   "': the scene cloud must be in 'base'"));
  }
  if (cloud.xyz().size() != 12 * n) {
    return absl::InvalidArgumentError(absl::StrCat(Sub(field, "xyz"), " has ", cloud.xyz().size(),
                                                   " bytes, expected 12 x num_points = ", 12 * n));
  }
  if (!cloud.labels().empty() && cloud.labels().size() != 4 * n) {
    return absl::InvalidArgumentError(
        absl::StrCat(Sub(field, "labels"), " has ", cloud.labels().size(),
                     " bytes, expected 0 or 4 x num_points = ", 4 * n));
  }
  if (!cloud.normals().empty() && cloud.normals().size() != 12 * n) {
    return absl::InvalidArgumentError(
        absl::StrCat(Sub(field, "normals"), " has ", cloud.normals().size(),
                     " bytes, expected 0 or 12 x num_points = ", 12 * n));
  }
  SceneCloud out;
  out.points.resize(n);
  if (n > 0) std::memcpy(out.points.data()->data(), cloud.xyz().data(), 12 * n);
  for (uint64_t i = 0; i < n; ++i) {
    const Eigen::Vector3f& p = out.points[i];
    if (!p.allFinite()) {
      return absl::InvalidArgumentError(absl::StrCat(Sub(field, "xyz"), " point ", i, " = (", p.x(),
                                                     ", ", p.y(), ", ", p.z(), ") is not finite"));
    }
  }
  if (!cloud.labels().empty()) {
    out.labels.resize(n);
    std::memcpy(out.labels.data(), cloud.labels().data(), 4 * n);
  }
  return out;
}

void SceneCloudToProto(const SceneCloud& cloud, cpb::PointCloud* out) {
  out->set_frame("base");
  out->set_num_points(static_cast<uint32_t>(cloud.points.size()));
  std::string* xyz = out->mutable_xyz();
  xyz->resize(12 * cloud.points.size());
  for (size_t i = 0; i < cloud.points.size(); ++i) {
    std::memcpy(&(*xyz)[12 * i], cloud.points[i].data(), 12);
  }
  if (!cloud.labels.empty() && cloud.labels.size() == cloud.points.size()) {
    std::string* labels = out->mutable_labels();
    labels->resize(4 * cloud.labels.size());
    std::memcpy(labels->data(), cloud.labels.data(), 4 * cloud.labels.size());
  }
}

absl::Status CheckJointState(const cpb::JointState& state, absl::string_view field) {
  const int n = state.names_size();
  if (state.positions_size() != n) {
    return absl::InvalidArgumentError(
        absl::StrCat(Sub(field, "positions"), " has ", state.positions_size(), " values for ", n,
                     " names (parallel to ", Sub(field, "names"), ")"));
  }
  if (state.velocities_size() != 0 && state.velocities_size() != n) {
    return absl::InvalidArgumentError(
        absl::StrCat(Sub(field, "velocities"), " has ", state.velocities_size(), " values for ", n,
                     " names (empty or parallel to ", Sub(field, "names"), ")"));
  }
  for (int i = 0; i < n; ++i) {
    if (state.names(i).empty()) {
      return absl::InvalidArgumentError(absl::StrCat(At(Sub(field, "names"), i), " is empty"));
    }
    const std::string of = absl::StrCat(" (", state.names(i), ")");
    CELL_RETURN_IF_ERROR(
        CheckFinite(absl::StrCat(At(Sub(field, "positions"), i), of), state.positions(i)));
    if (state.velocities_size() == n) {
      CELL_RETURN_IF_ERROR(
          CheckFinite(absl::StrCat(At(Sub(field, "velocities"), i), of), state.velocities(i)));
    }
  }
  return absl::OkStatus();
}

}  // namespace cell::grasp
