#pragma once
// Helpers for the checker tests: obstacles, support points of a link's geometry, and a box
// placed against a link at a signed gap.

#include <limits>
#include <string>
#include <vector>

#include "Eigen/Geometry"
#include "services/motion/core/collision_checker.h"
#include "services/motion/core/scene_geometry.h"
#include "services/motion/core/test/collision_test_util.h"

namespace cell::motion::testing {

inline model::PlacedShape BoxShape(const Eigen::Vector3d& size,
                                   const Eigen::Isometry3d& X = Eigen::Isometry3d::Identity()) {
  model::PlacedShape s;
  s.shape.type = model::ShapeType::kBox;
  s.shape.size = size;
  s.X_parent_shape = X;
  return s;
}

inline Obstacle BoxObstacle(const std::string& name, const Eigen::Isometry3d& X_base_box,
                            const Eigen::Vector3d& size) {
  return {name, X_base_box, {BoxShape(size)}};
}

/// The point of a shape (placed at X_base_shape) farthest along unit direction d.
inline Eigen::Vector3d Support(const internal::ShapeGeometry& g, const Eigen::Isometry3d& X,
                               const Eigen::Vector3d& d) {
  const Eigen::Vector3d dl = X.linear().transpose() * d;  // direction in the shape frame
  Eigen::Vector3d p = Eigen::Vector3d::Zero();
  switch (g.shape.type) {
    case model::ShapeType::kBox:
      for (int i = 0; i < 3; ++i) p[i] = (dl[i] >= 0 ? 0.5 : -0.5) * g.shape.size[i];
      break;
    case model::ShapeType::kCylinder: {
      p.z() = (dl.z() >= 0 ? 0.5 : -0.5) * g.shape.length;
      const Eigen::Vector2d r = dl.head<2>();
      if (r.norm() > 1e-12) p.head<2>() = g.shape.radius * r.normalized();
      break;
    }
    case model::ShapeType::kSphere:
      p = g.shape.radius * dl;
      break;
    case model::ShapeType::kMesh: {
      double best = -std::numeric_limits<double>::infinity();
      for (const Eigen::Vector3f& v : g.mesh.vertices) {
        if (v.cast<double>().dot(dl) > best) best = v.cast<double>().dot(dl), p = v.cast<double>();
      }
      break;
    }
  }
  return X * p;
}

/// The support point of a whole body (robot link) along d, base frame.
inline Eigen::Vector3d LinkSupport(const RobotCollisionModel& m, int link,
                                   const Eigen::Isometry3d& X_base_link, const Eigen::Vector3d& d) {
  Eigen::Vector3d best = Eigen::Vector3d::Zero();
  double value = -std::numeric_limits<double>::infinity();
  for (const internal::ShapeGeometry& g : m.link(link).shapes) {
    const Eigen::Vector3d p = Support(g, X_base_link * g.X_body_shape, d);
    if (p.dot(d) > value) value = p.dot(d), best = p;
  }
  return best;
}

/// The support point of the whole robot along d, and the link it belongs to.
inline Eigen::Vector3d RobotSupport(const RobotCollisionModel& m,
                                    const std::vector<Eigen::Isometry3d>& X,
                                    const Eigen::Vector3d& d, int* link = nullptr) {
  Eigen::Vector3d best = Eigen::Vector3d::Zero();
  double value = -std::numeric_limits<double>::infinity();
  for (int l = 0; l < m.num_links(); ++l) {
    if (m.link(l).empty()) continue;
    const Eigen::Vector3d p = LinkSupport(m, l, X[l], d);
    if (p.dot(d) > value) {
      value = p.dot(d), best = p;
      if (link != nullptr) *link = l;
    }
  }
  return best;
}

/// A 6 x 6 x 2 cm box whose near face is perpendicular to d at `gap` beyond the link's support
/// point along d (negative: the box reaches into the link by -gap), centred over that point.
inline Obstacle BoxAgainstLink(const RobotCollisionModel& m, int link,
                               const Eigen::Isometry3d& X_base_link, const Eigen::Vector3d& d,
                               double gap, const std::string& name = "box") {
  const Eigen::Vector3d p = LinkSupport(m, link, X_base_link, d);
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.linear() = Eigen::Quaterniond::FromTwoVectors(Eigen::Vector3d::UnitZ(), d).toRotationMatrix();
  X.translation() = p + d * (gap + 0.01);
  return BoxObstacle(name, X, Eigen::Vector3d(0.06, 0.06, 0.02));
}

/// Allowed pairs that leave only `link` to collide with `obstacle`.
inline std::vector<std::pair<std::string, std::string>> OnlyLink(const model::RobotModel& robot,
                                                                 const std::string& link,
                                                                 const std::string& obstacle) {
  std::vector<std::pair<std::string, std::string>> out;
  for (const model::Link& l : robot.links()) {
    if (l.name != link) out.emplace_back(l.name, obstacle);
  }
  return out;
}

inline std::unique_ptr<CollisionChecker> MakeChecker(const RobotCollisionModel& m,
                                                     const SceneGeometry& scene) {
  absl::StatusOr<std::unique_ptr<CollisionChecker>> c = CollisionChecker::Create(m, scene);
  EXPECT_TRUE(c.ok()) << c.status();
  return c.ok() ? std::move(*c) : nullptr;
}

inline Eigen::VectorXd PandaReady() {
  Eigen::VectorXd q(7);
  q << 0, -0.785, 0, -2.356, 0, 1.571, 0.785;
  return q;
}

}  // namespace cell::motion::testing
