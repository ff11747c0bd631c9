// Conversions of convert.h for poses, shapes, joint states and trajectories.
#include <cmath>
#include <filesystem>
#include <system_error>

#include "absl/strings/ascii.h"
#include "absl/strings/match.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_join.h"
#include "services/common/core/status_macros.h"
#include "services/motion/grpc/convert.h"
#include "services/motion/grpc/convert_util.h"

namespace cell::motion {
namespace {

namespace cpb = ::cell::common::v1;
namespace fs = std::filesystem;
using internal::At;
using internal::CheckFinite;
using internal::CheckNonNegative;
using internal::CheckPositive;
using internal::Sub;

bool IsFile(const fs::path& path) {
  std::error_code ec;
  return fs::is_regular_file(path, ec);
}

/// An existing STL, PLY or OBJ file for a Mesh.uri.
absl::StatusOr<std::string> ResolveMeshUri(const std::string& uri, const std::string& field,
                                           const ConvertContext& context) {
  if (uri.empty()) return absl::InvalidArgumentError(absl::StrCat(field, " is empty"));
  std::string resolved;
  constexpr absl::string_view kPackage = "package://";
  if (absl::StartsWith(uri, kPackage)) {
    const std::string rest = uri.substr(kPackage.size());
    const size_t slash = rest.find('/');
    if (slash == std::string::npos || slash == 0 || slash + 1 == rest.size()) {
      return absl::InvalidArgumentError(
          absl::StrCat(field, " = '", uri, "' is not of the form package://<pkg>/<path>"));
    }
    for (const std::string& root : context.package_roots) {
      for (const fs::path& candidate :
           {fs::path(root) / rest, fs::path(root) / rest.substr(slash + 1)}) {
        if (IsFile(candidate)) {
          resolved = candidate.lexically_normal().string();
          break;
        }
      }
      if (!resolved.empty()) break;
    }
    if (resolved.empty()) {
      return absl::InvalidArgumentError(
          absl::StrCat(field, " = '", uri, "' names no file under the package roots (",
                       absl::StrJoin(context.package_roots, ", "), ")"));
    }
  } else {
    const fs::path path(uri);
    if (path.is_relative()) {
      return absl::InvalidArgumentError(
          absl::StrCat(field, " = '", uri,
                       "' must be an absolute path on the server or package://<pkg>/<path>"));
    }
    if (!IsFile(path)) {
      return absl::InvalidArgumentError(
          absl::StrCat(field, " = '", uri, "' is not a file on the server"));
    }
    resolved = path.lexically_normal().string();
  }
  const std::string extension = absl::AsciiStrToLower(fs::path(resolved).extension().string());
  if (extension != ".stl" && extension != ".ply" && extension != ".obj") {
    return absl::InvalidArgumentError(
        absl::StrCat(field, " = '", uri, "' is not an STL, PLY or OBJ file (by its extension)"));
  }
  return resolved;
}

absl::Status CheckVector(const cpb::Vector3& v, const std::string& field, bool positive) {
  for (auto [name, value] : {std::pair{"x", v.x()}, std::pair{"y", v.y()}, std::pair{"z", v.z()}}) {
    CELL_RETURN_IF_ERROR(positive ? CheckPositive(Sub(field, name), value)
                                  : CheckFinite(Sub(field, name), value));
  }
  return absl::OkStatus();
}

/// Appends the shapes of one PlacedShape (three for a capsule) to `out`.
absl::Status AppendShape(const cpb::PlacedShape& placed, const std::string& field,
                         const ConvertContext& context, std::vector<model::PlacedShape>* out) {
  CELL_ASSIGN_OR_RETURN(
      const Eigen::Isometry3d X_object_shape,
      RequiredPoseFromProto(placed.has_pose(), placed.pose(), Sub(field, "pose")));
  const std::string f = Sub(field, "shape");
  const cpb::Shape& shape = placed.shape();
  model::PlacedShape result;
  result.X_parent_shape = X_object_shape;
  model::Shape& s = result.shape;
  switch (shape.geometry_case()) {
    case cpb::Shape::kBox:
      CELL_RETURN_IF_ERROR(CheckVector(shape.box().size(), Sub(f, "box.size"), true));
      s.type = model::ShapeType::kBox;
      s.size =
          Eigen::Vector3d(shape.box().size().x(), shape.box().size().y(), shape.box().size().z());
      break;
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
      const double r = shape.capsule().radius();
      const double l = shape.capsule().length();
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
        cap.X_parent_shape = X_object_shape * Eigen::Translation3d(0, 0, z);
        out->push_back(cap);
      }
      return absl::OkStatus();
    }
    case cpb::Shape::kMesh: {
      CELL_ASSIGN_OR_RETURN(s.mesh_path,
                            ResolveMeshUri(shape.mesh().uri(), Sub(f, "mesh.uri"), context));
      s.type = model::ShapeType::kMesh;
      if (shape.mesh().has_scale()) {
        CELL_RETURN_IF_ERROR(CheckVector(shape.mesh().scale(), Sub(f, "mesh.scale"), true));
        s.mesh_scale = Eigen::Vector3d(shape.mesh().scale().x(), shape.mesh().scale().y(),
                                       shape.mesh().scale().z());
      }
      break;
    }
    case cpb::Shape::GEOMETRY_NOT_SET:
      return absl::InvalidArgumentError(absl::StrCat(
          f, " has no geometry (set exactly one of box, sphere, cylinder, capsule, mesh)"));
  }
  out->push_back(std::move(result));
  return absl::OkStatus();
}

}  // namespace

// --- Geometry -------------------------------------------------------------------------------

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
    const google::protobuf::RepeatedPtrField<cpb::PlacedShape>& shapes, absl::string_view field,
    const ConvertContext& context) {
  std::vector<model::PlacedShape> out;
  for (int i = 0; i < shapes.size(); ++i) {
    CELL_RETURN_IF_ERROR(AppendShape(shapes[i], At(field, i), context, &out));
  }
  return out;
}

// --- Joints ---------------------------------------------------------------------------------

absl::StatusOr<JointStateIn> JointStateFromProto(const cpb::JointState& state,
                                                 absl::string_view field) {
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
  JointStateIn out;
  for (int i = 0; i < n; ++i) {
    const std::string of = absl::StrCat(" (", state.names(i), ")");
    CELL_RETURN_IF_ERROR(
        CheckFinite(absl::StrCat(At(Sub(field, "positions"), i), of), state.positions(i)));
    if (state.velocities_size() == n) {
      CELL_RETURN_IF_ERROR(
          CheckFinite(absl::StrCat(At(Sub(field, "velocities"), i), of), state.velocities(i)));
    }
  }
  out.name.assign(state.names().begin(), state.names().end());
  out.position.assign(state.positions().begin(), state.positions().end());
  out.velocity.assign(state.velocities().begin(), state.velocities().end());
  return out;
}

absl::StatusOr<TrajectoryIn> TrajectoryFromProto(const cpb::JointTrajectory& trajectory,
                                                 absl::string_view field) {
  const int n = trajectory.joint_names_size();
  if (n == 0) {
    return absl::InvalidArgumentError(absl::StrCat(Sub(field, "joint_names"), " is empty"));
  }
  if (trajectory.points_size() == 0) {
    return absl::InvalidArgumentError(
        absl::StrCat(Sub(field, "points"), " is empty (at least one point)"));
  }
  TrajectoryIn out;
  out.joint_names.assign(trajectory.joint_names().begin(), trajectory.joint_names().end());
  for (int p = 0; p < trajectory.points_size(); ++p) {
    const cpb::JointTrajectoryPoint& point = trajectory.points(p);
    const std::string pf = At(Sub(field, "points"), p);
    const double t = point.time_from_start_s();
    CELL_RETURN_IF_ERROR(CheckFinite(Sub(pf, "time_from_start_s"), t));
    if (p == 0 && t != 0) {
      return internal::Invalid(Sub(pf, "time_from_start_s"), t, "must be 0 (the first point)");
    }
    if (p > 0 && !(t > out.time_from_start.back())) {
      return internal::Invalid(
          Sub(pf, "time_from_start_s"), t,
          absl::StrCat("must be > ", out.time_from_start.back(), " (strictly increasing)"));
    }
    out.time_from_start.push_back(t);
    const std::pair<const char*, const google::protobuf::RepeatedField<double>*> arrays[] = {
        {"positions", &point.positions()},
        {"velocities", &point.velocities()},
        {"accelerations", &point.accelerations()}};
    for (const auto& [name, values] : arrays) {
      const bool required = std::string(name) == "positions";
      if (values->size() != n && (required || values->size() != 0)) {
        return absl::InvalidArgumentError(
            absl::StrCat(Sub(pf, name), " has ", values->size(), " values for ", n, " joint_names",
                         required ? "" : " (empty or parallel to joint_names)"));
      }
      for (int j = 0; j < values->size(); ++j) {
        CELL_RETURN_IF_ERROR(
            CheckFinite(absl::StrCat(At(Sub(pf, name), j), " (", trajectory.joint_names(j), ")"),
                        (*values)[j]));
      }
    }
    out.positions.emplace_back(point.positions().begin(), point.positions().end());
    out.velocities.emplace_back(point.velocities().begin(), point.velocities().end());
    out.accelerations.emplace_back(point.accelerations().begin(), point.accelerations().end());
  }
  return out;
}

void TrajectoryToProto(const std::vector<std::string>& joint_names,
                       const TimedTrajectory& trajectory, cpb::JointTrajectory* out) {
  for (const std::string& name : joint_names) out->add_joint_names(name);
  for (size_t i = 0; i < trajectory.t.size(); ++i) {
    cpb::JointTrajectoryPoint* p = out->add_points();
    p->set_time_from_start_s(trajectory.t[i]);
    if (i < trajectory.q.size()) {
      p->mutable_positions()->Add(trajectory.q[i].data(),
                                  trajectory.q[i].data() + trajectory.q[i].size());
    }
    if (i < trajectory.qd.size()) {
      p->mutable_velocities()->Add(trajectory.qd[i].data(),
                                   trajectory.qd[i].data() + trajectory.qd[i].size());
    }
    if (i < trajectory.qdd.size()) {
      p->mutable_accelerations()->Add(trajectory.qdd[i].data(),
                                      trajectory.qdd[i].data() + trajectory.qdd[i].size());
    }
  }
}

}  // namespace cell::motion
