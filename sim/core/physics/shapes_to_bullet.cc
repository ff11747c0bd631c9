#include "sim/core/physics/shapes_to_bullet.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <utility>

#include "absl/status/status.h"
#include "absl/strings/str_cat.h"
#include "services/common/core/status_macros.h"

namespace cell::sim::internal {
namespace {

absl::Status CheckPositive(double value, const std::string& what, const char* field) {
  if (!(value > 0.0) || !std::isfinite(value)) {
    return absl::InvalidArgumentError(
        absl::StrCat(what, ": shape ", field, " must be positive and finite, got ", value));
  }
  return absl::OkStatus();
}

}  // namespace

ShapeStore::~ShapeStore() = default;

btCollisionShape* ShapeStore::Adopt(std::unique_ptr<btCollisionShape> shape) {
  shapes_.push_back(std::move(shape));
  return shapes_.back().get();
}

absl::StatusOr<btCollisionShape*> ShapeStore::MakeConvex(const model::Shape& shape,
                                                         const std::string& what) {
  switch (shape.type) {
    case model::ShapeType::kBox: {
      for (int i = 0; i < 3; ++i) CELL_RETURN_IF_ERROR(CheckPositive(shape.size[i], what, "size"));
      auto box = std::make_unique<btBoxShape>(ToBt(Eigen::Vector3d(shape.size / 2.0)));
      box->setMargin(std::min(kShapeMargin, shape.size.minCoeff() / 4.0));
      return Adopt(std::move(box));
    }
    case model::ShapeType::kCylinder: {
      CELL_RETURN_IF_ERROR(CheckPositive(shape.radius, what, "radius"));
      CELL_RETURN_IF_ERROR(CheckPositive(shape.length, what, "length"));
      auto cylinder = std::make_unique<btCylinderShapeZ>(
          btVector3(shape.radius, shape.radius, shape.length / 2));
      cylinder->setMargin(std::min(kShapeMargin, std::min(shape.radius, shape.length / 2) / 2.0));
      return Adopt(std::move(cylinder));
    }
    case model::ShapeType::kSphere: {
      CELL_RETURN_IF_ERROR(CheckPositive(shape.radius, what, "radius"));
      return Adopt(std::make_unique<btSphereShape>(shape.radius));
    }
    case model::ShapeType::kMesh: {
      CELL_ASSIGN_OR_RETURN(model::TriangleMesh mesh, model::LoadMesh(shape.mesh_path));
      if (mesh.vertices.size() < 4) {
        return absl::InvalidArgumentError(absl::StrCat(what, ": mesh '", shape.mesh_path, "' has ",
                                                       mesh.vertices.size(),
                                                       " vertices, a convex hull needs 4"));
      }
      auto hull = std::make_unique<btConvexHullShape>();
      for (const Eigen::Vector3f& v : mesh.vertices) {
        hull->addPoint(btVector3(v.x(), v.y(), v.z()), false);
      }
      hull->setLocalScaling(ToBt(shape.mesh_scale));
      hull->recalcLocalAabb();
      hull->optimizeConvexHull();
      hull->setMargin(kShapeMargin);
      return Adopt(std::move(hull));
    }
  }
  return absl::InvalidArgumentError(absl::StrCat(what, ": unknown shape type"));
}

absl::StatusOr<btCollisionShape*> ShapeStore::MakeStatic(const model::Shape& shape,
                                                         const std::string& what) {
  if (shape.type != model::ShapeType::kMesh) return MakeConvex(shape, what);
  CELL_ASSIGN_OR_RETURN(model::TriangleMesh mesh, model::LoadMesh(shape.mesh_path));
  if (mesh.triangles.empty()) {
    return absl::InvalidArgumentError(
        absl::StrCat(what, ": mesh '", shape.mesh_path, "' has no triangles"));
  }
  auto data =
      std::make_unique<btTriangleMesh>(/*use32bitIndices=*/true, /*use4componentVertices=*/false);
  const int n = static_cast<int>(mesh.vertices.size());
  for (const Eigen::Vector3i& t : mesh.triangles) {
    if (t.minCoeff() < 0 || t.maxCoeff() >= n) {
      return absl::InvalidArgumentError(absl::StrCat(
          what, ": mesh '", shape.mesh_path, "' has a triangle index outside [0, ", n, ")"));
    }
    btVector3 v[3];
    for (int k = 0; k < 3; ++k) {
      const Eigen::Vector3f& p = mesh.vertices[t[k]];
      v[k] = btVector3(p.x() * shape.mesh_scale.x(), p.y() * shape.mesh_scale.y(),
                       p.z() * shape.mesh_scale.z());
    }
    data->addTriangle(v[0], v[1], v[2], /*removeDuplicateVertices=*/false);
  }
  auto bvh =
      std::make_unique<btBvhTriangleMeshShape>(data.get(), /*useQuantizedAabbCompression=*/true);
  bvh->setMargin(kShapeMargin);
  meshes_.push_back(std::move(data));
  return Adopt(std::move(bvh));
}

absl::StatusOr<btCompoundShape*> ShapeStore::MakeCompound(
    const std::vector<model::PlacedShape>& shapes, const Eigen::Isometry3d& X_frame_parent,
    bool is_static, const std::string& what) {
  auto compound = std::make_unique<btCompoundShape>(/*enableDynamicAabbTree=*/true,
                                                    static_cast<int>(shapes.size()));
  for (size_t i = 0; i < shapes.size(); ++i) {
    const std::string child_what = absl::StrCat(what, " shape ", i);
    btCollisionShape* child = nullptr;
    if (is_static) {
      CELL_ASSIGN_OR_RETURN(child, MakeStatic(shapes[i].shape, child_what));
    } else {
      CELL_ASSIGN_OR_RETURN(child, MakeConvex(shapes[i].shape, child_what));
    }
    compound->addChildShape(ToBt(X_frame_parent * shapes[i].X_parent_shape), child);
  }
  compound->setMargin(kShapeMargin);
  auto* out = compound.get();
  Adopt(std::move(compound));
  return out;
}

double SmallestHalfExtent(const std::vector<model::PlacedShape>& shapes) {
  double smallest = std::numeric_limits<double>::infinity();
  for (const model::PlacedShape& placed : shapes) {
    const model::Shape& s = placed.shape;
    switch (s.type) {
      case model::ShapeType::kBox:
        smallest = std::min(smallest, s.size.minCoeff() / 2.0);
        break;
      case model::ShapeType::kCylinder:
        smallest = std::min(smallest, std::min(s.radius, s.length / 2.0));
        break;
      case model::ShapeType::kSphere:
        smallest = std::min(smallest, s.radius);
        break;
      case model::ShapeType::kMesh:
        break;
    }
  }
  return std::isfinite(smallest) ? smallest : 0.0;
}

}  // namespace cell::sim::internal
