#include "services/motion/core/collision_geometry.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <utility>

#include "absl/status/status.h"
#include "absl/strings/str_cat.h"
#include "fcl/geometry/bvh/BVH_model.h"
#include "fcl/geometry/shape/box.h"
#include "fcl/geometry/shape/cylinder.h"
#include "fcl/geometry/shape/sphere.h"
#include "fcl/math/bv/OBBRSS.h"
#include "fcl/narrowphase/collision.h"
#include "fcl/narrowphase/distance.h"
#include "services/common/core/status_macros.h"

namespace cell::motion::internal {
namespace {

bool Positive(double v) { return v > 0 && std::isfinite(v); }

absl::Status CheckShape(const model::Shape& s, const std::string& what) {
  switch (s.type) {
    case model::ShapeType::kBox:
      if (!Positive(s.size.x()) || !Positive(s.size.y()) || !Positive(s.size.z())) {
        return absl::InvalidArgumentError(absl::StrCat(what, ": box size must be positive, got [",
                                                       s.size.x(), ", ", s.size.y(), ", ",
                                                       s.size.z(), "]"));
      }
      return absl::OkStatus();
    case model::ShapeType::kCylinder:
      if (!Positive(s.radius) || !Positive(s.length)) {
        return absl::InvalidArgumentError(absl::StrCat(
            what, ": cylinder radius and length must be positive, got ", s.radius, ", ", s.length));
      }
      return absl::OkStatus();
    case model::ShapeType::kSphere:
      if (!Positive(s.radius)) {
        return absl::InvalidArgumentError(
            absl::StrCat(what, ": sphere radius must be positive, got ", s.radius));
      }
      return absl::OkStatus();
    case model::ShapeType::kMesh:
      return absl::OkStatus();
  }
  return absl::InvalidArgumentError(absl::StrCat(what, ": unknown shape type"));
}

}  // namespace

absl::StatusOr<std::shared_ptr<const fcl::CollisionGeometryd>> MakeFclGeometry(
    const model::Shape& s, const model::TriangleMesh& mesh, double inflate,
    const std::string& what) {
  CELL_RETURN_IF_ERROR(CheckShape(s, what));
  std::shared_ptr<fcl::CollisionGeometryd> g;
  switch (s.type) {
    case model::ShapeType::kBox: {
      const Eigen::Vector3d size = s.size + Eigen::Vector3d::Constant(2 * inflate);
      g = std::make_shared<fcl::Boxd>(size.x(), size.y(), size.z());
      break;
    }
    case model::ShapeType::kCylinder:
      g = std::make_shared<fcl::Cylinderd>(s.radius + inflate, s.length + 2 * inflate);
      break;
    case model::ShapeType::kSphere:
      g = std::make_shared<fcl::Sphered>(s.radius + inflate);
      break;
    case model::ShapeType::kMesh: {
      if (mesh.triangles.empty()) {
        return absl::InvalidArgumentError(
            absl::StrCat(what, ": mesh '", s.mesh_path, "' has no triangles"));
      }
      const int n = static_cast<int>(mesh.vertices.size());
      std::vector<Eigen::Vector3d> vertices;
      vertices.reserve(n);
      for (const Eigen::Vector3f& v : mesh.vertices) vertices.push_back(v.cast<double>());
      std::vector<fcl::Triangle> triangles;
      triangles.reserve(mesh.triangles.size());
      for (const Eigen::Vector3i& t : mesh.triangles) {
        if (t.minCoeff() < 0 || t.maxCoeff() >= n) {
          return absl::InvalidArgumentError(absl::StrCat(
              what, ": mesh '", s.mesh_path, "' has a vertex index outside [0, ", n, ")"));
        }
        triangles.emplace_back(t[0], t[1], t[2]);
      }
      auto bvh = std::make_shared<fcl::BVHModel<fcl::OBBRSSd>>();
      bvh->beginModel(static_cast<int>(triangles.size()), n);
      bvh->addSubModel(vertices, triangles);
      bvh->endModel();
      g = bvh;
      break;
    }
  }
  g->computeLocalAABB();
  return std::shared_ptr<const fcl::CollisionGeometryd>(std::move(g));
}

absl::StatusOr<ShapeGeometry> MakeShapeGeometry(const model::PlacedShape& placed,
                                                const std::string& what) {
  ShapeGeometry out;
  out.shape = placed.shape;
  out.X_body_shape = placed.X_parent_shape;
  if (!placed.X_parent_shape.matrix().allFinite()) {
    return absl::InvalidArgumentError(absl::StrCat(what, ": pose is not finite"));
  }
  CELL_RETURN_IF_ERROR(CheckShape(placed.shape, what));
  const model::Shape& s = placed.shape;
  switch (s.type) {
    case model::ShapeType::kBox:
      out.box_half = s.size / 2;
      break;
    case model::ShapeType::kCylinder:
      out.box_half = Eigen::Vector3d(s.radius, s.radius, s.length / 2);
      break;
    case model::ShapeType::kSphere:
      out.box_half = Eigen::Vector3d::Constant(s.radius);
      break;
    case model::ShapeType::kMesh: {
      absl::StatusOr<model::TriangleMesh> mesh = model::Tessellate(s);
      if (!mesh.ok()) {
        return absl::Status(mesh.status().code(),
                            absl::StrCat(what, ": ", mesh.status().message()));
      }
      out.mesh = std::move(*mesh);
      Eigen::Vector3d lo = Eigen::Vector3d::Constant(std::numeric_limits<double>::infinity());
      Eigen::Vector3d hi = -lo;
      for (const Eigen::Vector3f& v : out.mesh.vertices) {
        lo = lo.cwiseMin(v.cast<double>());
        hi = hi.cwiseMax(v.cast<double>());
      }
      out.box_centre = (lo + hi) / 2;
      out.box_half = (hi - lo) / 2;
      break;
    }
  }
  CELL_ASSIGN_OR_RETURN(out.fcl, MakeFclGeometry(s, out.mesh, 0.0, what));
  return out;
}

absl::StatusOr<BodyGeometry> MakeBodyGeometry(const std::vector<model::PlacedShape>& shapes,
                                              const SphereCoverOptions& options,
                                              const std::string& what) {
  BodyGeometry body;
  std::vector<const model::TriangleMesh*> meshes;
  for (size_t i = 0; i < shapes.size(); ++i) {
    CELL_ASSIGN_OR_RETURN(ShapeGeometry g,
                          MakeShapeGeometry(shapes[i], absl::StrCat(what, " shape ", i)));
    body.shapes.push_back(std::move(g));
  }
  for (const ShapeGeometry& g : body.shapes) {
    meshes.push_back(g.shape.type == model::ShapeType::kMesh ? &g.mesh : nullptr);
  }
  absl::StatusOr<SphereCover> cover = ComputeSphereCover(shapes, meshes, options);
  if (!cover.ok()) {
    return absl::Status(cover.status().code(), absl::StrCat(what, ": ", cover.status().message()));
  }
  body.cover = std::move(*cover);
  if (body.cover.spheres.empty()) return body;
  std::vector<Eigen::Vector3d> extreme;
  for (const CoverSphere& s : body.cover.spheres) {
    body.reach = std::max(body.reach, s.centre.norm() + s.radius);
    for (int k = 0; k < 3; ++k) {
      for (double side : {-1.0, 1.0}) {
        extreme.push_back(s.centre + side * s.radius * Eigen::Vector3d::Unit(k));
      }
    }
  }
  // Bounding sphere: centre of the spheres' box, radius reaching every sphere.
  Eigen::Vector3d lo = extreme[0], hi = extreme[0];
  for (const Eigen::Vector3d& p : extreme) {
    lo = lo.cwiseMin(p);
    hi = hi.cwiseMax(p);
  }
  body.bound_centre = (lo + hi) / 2;
  for (const CoverSphere& s : body.cover.spheres) {
    body.bound_radius =
        std::max(body.bound_radius, (s.centre - body.bound_centre).norm() + s.radius + 1e-9);
  }
  return body;
}

bool Collide(const fcl::CollisionGeometryd* a, const Eigen::Isometry3d& Xa,
             const fcl::CollisionGeometryd* b, const Eigen::Isometry3d& Xb) {
  const fcl::CollisionRequestd request;
  fcl::CollisionResultd result;
  return fcl::collide(a, Xa, b, Xb, request, result) > 0;
}

double Penetration(const fcl::CollisionGeometryd* a, const Eigen::Isometry3d& Xa,
                   const fcl::CollisionGeometryd* b, const Eigen::Isometry3d& Xb) {
  fcl::CollisionRequestd request(/*num_max_contacts=*/8, /*enable_contact=*/true);
  fcl::CollisionResultd result;
  fcl::collide(a, Xa, b, Xb, request, result);
  double depth = 0;
  for (size_t i = 0; i < result.numContacts(); ++i) {
    depth = std::max(depth, result.getContact(i).penetration_depth);
  }
  return depth;
}

double SignedDistance(const fcl::CollisionGeometryd* a, const Eigen::Isometry3d& Xa,
                      const fcl::CollisionGeometryd* b, const Eigen::Isometry3d& Xb) {
  if (Collide(a, Xa, b, Xb)) return -Penetration(a, Xa, b, Xb);
  const fcl::DistanceRequestd request;
  fcl::DistanceResultd result;
  fcl::distance(a, Xa, b, Xb, request, result);
  return std::max(0.0, result.min_distance);
}

bool InsidePrimitive(const model::Shape& s, const Eigen::Vector3d& p) {
  switch (s.type) {
    case model::ShapeType::kBox:
      return (p.cwiseAbs() - s.size / 2).maxCoeff() <= 0;
    case model::ShapeType::kCylinder:
      return std::abs(p.z()) <= s.length / 2 && p.head<2>().squaredNorm() <= s.radius * s.radius;
    case model::ShapeType::kSphere:
      return p.squaredNorm() <= s.radius * s.radius;
    case model::ShapeType::kMesh:
      return false;
  }
  return false;
}

}  // namespace cell::motion::internal
