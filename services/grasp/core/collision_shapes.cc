// FCL geometry, culling boxes, sweeps and point distances of primitive shapes
// (collision_internal.h).
#include <algorithm>
#include <cmath>
#include <limits>

#include "absl/strings/str_format.h"
#include "fcl/geometry/shape/box.h"
#include "fcl/geometry/shape/cylinder.h"
#include "fcl/geometry/shape/sphere.h"
#include "fcl/narrowphase/collision.h"
#include "fcl/narrowphase/distance.h"
#include "services/grasp/core/collision_internal.h"

namespace cell::grasp::internal {

std::shared_ptr<fcl::CollisionGeometryd> MakeGeometry(const model::Shape& s, double inflate) {
  switch (s.type) {
    case model::ShapeType::kBox: {
      const Eigen::Vector3d size = s.size + Eigen::Vector3d::Constant(2.0 * inflate);
      return std::make_shared<fcl::Boxd>(size.x(), size.y(), size.z());
    }
    case model::ShapeType::kCylinder:
      return std::make_shared<fcl::Cylinderd>(s.radius + inflate, s.length + 2.0 * inflate);
    case model::ShapeType::kSphere:
      return std::make_shared<fcl::Sphered>(s.radius + inflate);
    case model::ShapeType::kMesh:
      return nullptr;
  }
  return nullptr;
}

fcl::Transform3d ToFcl(const Eigen::Isometry3d& X) {
  fcl::Transform3d out = fcl::Transform3d::Identity();
  out.linear() = X.linear();
  out.translation() = X.translation();
  return out;
}

Eigen::AlignedBox3d ShapeAabb(const model::PlacedShape& s, const Eigen::Isometry3d& X_F_A) {
  const Eigen::Isometry3d X_F_S = X_F_A * s.X_parent_shape;
  Eigen::Vector3d half = Eigen::Vector3d::Zero();
  switch (s.shape.type) {
    case model::ShapeType::kBox:
      half = 0.5 * s.shape.size;
      break;
    case model::ShapeType::kCylinder:
      half = Eigen::Vector3d(s.shape.radius, s.shape.radius, 0.5 * s.shape.length);
      break;
    case model::ShapeType::kSphere:
      half = Eigen::Vector3d::Constant(s.shape.radius);
      break;
    case model::ShapeType::kMesh:
      break;
  }
  // A sphere's box does not depend on its orientation.
  const Eigen::Vector3d e = s.shape.type == model::ShapeType::kSphere
                                ? half
                                : Eigen::Vector3d(X_F_S.linear().cwiseAbs() * half);
  return Eigen::AlignedBox3d(X_F_S.translation() - e, X_F_S.translation() + e);
}

std::vector<model::PlacedShape> Sweep(const model::PlacedShape& s, const Eigen::Vector3d& d_A) {
  const double length = d_A.norm();
  if (length < 1e-12) return {s};
  const Eigen::Vector3d d_S = s.X_parent_shape.linear().transpose() * d_A;
  const double tolerance = 1e-9 + 1e-7 * length;
  auto only_along = [&](int k) {
    for (int i = 0; i < 3; ++i) {
      if (i != k && std::abs(d_S[i]) > tolerance) return false;
    }
    return true;
  };
  model::PlacedShape extended = s;
  extended.X_parent_shape.translation() += 0.5 * d_A;
  if (s.shape.type == model::ShapeType::kBox) {
    for (int k = 0; k < 3; ++k) {
      if (only_along(k)) {
        extended.shape.size[k] += length;
        return {extended};
      }
    }
  }
  if (s.shape.type == model::ShapeType::kCylinder && only_along(2)) {
    extended.shape.length += length;
    return {extended};
  }
  const int n = std::max(1, static_cast<int>(std::ceil(length / kSweepStep)));
  std::vector<model::PlacedShape> samples;
  samples.reserve(n + 1);
  for (int i = 0; i <= n; ++i) {
    model::PlacedShape sample = s;
    sample.X_parent_shape.translation() += d_A * (static_cast<double>(i) / n);
    samples.push_back(std::move(sample));
  }
  return samples;
}

double PointDistance(const model::PlacedShape& s, const Eigen::Vector3d& p_A) {
  const Eigen::Vector3d q = s.X_parent_shape.inverse() * p_A;
  // Distance to a box of half extents h centred at the origin, in 2 or 3 dimensions.
  auto box_distance = [](const auto& d) {
    return d.cwiseMax(0.0).norm() + std::min(d.maxCoeff(), 0.0);
  };
  switch (s.shape.type) {
    case model::ShapeType::kBox:
      return box_distance(Eigen::Vector3d(q.cwiseAbs() - 0.5 * s.shape.size));
    case model::ShapeType::kCylinder:
      return box_distance(Eigen::Vector2d(std::hypot(q.x(), q.y()) - s.shape.radius,
                                          std::abs(q.z()) - 0.5 * s.shape.length));
    case model::ShapeType::kSphere:
      return q.norm() - s.shape.radius;
    case model::ShapeType::kMesh:
      break;
  }
  return std::numeric_limits<double>::infinity();
}

Hit Collide(const fcl::CollisionGeometryd& a, const fcl::Transform3d& X_a,
            const fcl::CollisionGeometryd& b, const fcl::Transform3d& X_b, bool want_depth) {
  const fcl::CollisionRequestd request(1, want_depth);
  fcl::CollisionResultd result;
  fcl::collide(&a, X_a, &b, X_b, request, result);
  Hit hit;
  hit.hit = result.isCollision();
  if (hit.hit && want_depth && result.numContacts() > 0) {
    hit.depth = std::max(0.0, result.getContact(0).penetration_depth);
  }
  return hit;
}

double Distance(const fcl::CollisionGeometryd& a, const fcl::Transform3d& X_a,
                const fcl::CollisionGeometryd& b, const fcl::Transform3d& X_b) {
  const fcl::DistanceRequestd request;
  fcl::DistanceResultd result;
  return std::max(0.0, fcl::distance(&a, X_a, &b, X_b, request, result));
}

std::string Detail(const std::string& who, double depth, const std::string& what) {
  return absl::StrFormat("%s %.1f mm into %s", who, depth * 1e3, what);
}

}  // namespace cell::grasp::internal
