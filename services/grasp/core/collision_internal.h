#pragma once
// Internals of the collision and placement module (collision.h, placement.h): FCL geometry of
// primitive shapes, swept boxes, axis-aligned culling boxes, point-to-primitive distances, and
// the GraspWorld's obstacle tables. Not part of the public interface.
#include <cstdint>
#include <functional>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include "Eigen/Geometry"
#include "fcl/geometry/collision_geometry.h"
#include "fcl/math/geometry.h"
#include "services/common/model/shapes.h"
#include "services/grasp/core/collision.h"

namespace cell::grasp::internal {

/// The longest step between samples of a sweep that is not a single extended shape, m.
constexpr double kSweepStep = 0.005;

/// FCL geometry of a box, cylinder or sphere, grown by `inflate` on every side; nullptr for a
/// mesh (callers approximate meshes by their bounding box).
std::shared_ptr<fcl::CollisionGeometryd> MakeGeometry(const model::Shape& shape,
                                                      double inflate = 0.0);

fcl::Transform3d ToFcl(const Eigen::Isometry3d& X);

/// Axis-aligned box, in frame F, around `s` placed at X_F_shape = X_F_A · s.X_parent_shape.
Eigen::AlignedBox3d ShapeAabb(const model::PlacedShape& s, const Eigen::Isometry3d& X_F_A);

/// The volume `s` (placed in A) covers when it translates by `d_A` at constant orientation:
/// one box (cylinder) extended along the motion when it moves along one of its axes (its
/// axis), otherwise copies of `s` every kSweepStep along the motion.
std::vector<model::PlacedShape> Sweep(const model::PlacedShape& s, const Eigen::Vector3d& d_A);

/// Distance from p_A to the surface of `s` (placed in A), negative inside; meshes count as
/// far away (+inf).
double PointDistance(const model::PlacedShape& s, const Eigen::Vector3d& p_A);

/// One shape placed for a query: its FCL geometry and pose in B, its culling box in the bin
/// frame, and who it is ("left finger").
struct QueryShape {
  std::string who;
  std::shared_ptr<fcl::CollisionGeometryd> geometry;
  fcl::Transform3d X_B;
  Eigen::AlignedBox3d box_bin;
};

/// Contact of two FCL geometries; the penetration depth when `hit` and asked for.
struct Hit {
  bool hit = false;
  double depth = 0.0;
};
Hit Collide(const fcl::CollisionGeometryd& a, const fcl::Transform3d& X_a,
            const fcl::CollisionGeometryd& b, const fcl::Transform3d& X_b, bool want_depth);
/// FCL distance, 0 when they touch or overlap.
double Distance(const fcl::CollisionGeometryd& a, const fcl::Transform3d& X_a,
                const fcl::CollisionGeometryd& b, const fcl::Transform3d& X_b);

/// "left finger 3.2 mm into the bin wall +x".
std::string Detail(const std::string& who, double depth, const std::string& what);

/// The obstacle tables of a GraspWorld (collision_world.cc builds them, collision_checks.cc
/// queries them). Culling boxes are in the bin frame: the bin's boxes are exact there.
struct World {
  enum class Kind { kBinWall, kBinFloor, kBinRim, kPart, kScene };
  /// A geometry built on its first use (a scene chunk's octree: most chunks are never near a
  /// gripper). Thread-safe: the planner checks two targets at once.
  struct LazyGeometry {
    std::once_flag once;
    std::function<std::shared_ptr<const fcl::CollisionGeometryd>()> build;
    std::shared_ptr<const fcl::CollisionGeometryd> built;
  };
  struct Obstacle {
    Kind kind = Kind::kBinWall;
    std::string what;      ///< for details: "the bin wall +x", "part f3-i2"
    std::string obstacle;  ///< CollisionResult::obstacle: "bin_wall_+x", "part:f3-i2"
    std::shared_ptr<const fcl::CollisionGeometryd> geometry;  ///< null when `lazy`
    std::shared_ptr<LazyGeometry> lazy;
    fcl::Transform3d X_B;
    Eigen::AlignedBox3d box_bin;
    uint32_t label = 0;  ///< scene: the cloud label of its points (0: unlabelled)

    const fcl::CollisionGeometryd& Geometry() const {
      if (geometry != nullptr) return *geometry;
      std::call_once(lazy->once, [this] { lazy->built = lazy->build(); });
      return *lazy->built;
    }
  };
  /// One detected part: its primitives are part_obstacles[first, first + count).
  struct PartGroup {
    std::string instance_id;
    Eigen::AlignedBox3d box_bin;
    size_t first = 0, count = 0;
  };

  Bin bin;
  WorldOptions options;
  Eigen::Isometry3d X_bin_B = Eigen::Isometry3d::Identity();
  /// Checked in this order: the bin's walls and floor, its rim bands, the parts, the scene.
  std::vector<Obstacle> bin_obstacles;
  std::vector<Obstacle> rim_obstacles;
  std::vector<Obstacle> part_obstacles;
  std::vector<PartGroup> parts;
  std::vector<Obstacle> scene;  ///< one octree per label
  size_t scene_points = 0;

  /// The open gripper at X_B_T and opening `width` as query shapes.
  std::vector<QueryShape> GripperShapes(const Gripper& g, const Eigen::Isometry3d& X_B_T,
                                        double width, bool fingers_only) const;
  QueryShape Query(const std::string& who, const model::PlacedShape& s_B) const;
  /// The first obstacle (in the order above) one of `shapes` hits, the target (its part, and
  /// the scene points of `target_label` when not 0) excluded.
  CollisionResult FirstHit(const std::vector<QueryShape>& shapes, const std::string& target,
                           uint32_t target_label) const;
  /// The gripper at opening `width` swept from X_B_T_from to X_B_T_to (one extended shape per
  /// shape for a translation, else poses along the way): the first hit as `reason`, its detail
  /// followed by `where` (" on the approach").
  CollisionResult SweptHit(const Gripper& g, const Eigen::Isometry3d& X_B_T_from,
                           const Eigen::Isometry3d& X_B_T_to, double width,
                           const std::string& target, uint32_t target_label, Rejection reason,
                           const char* where) const;
  /// Smallest distance from `shapes` to an obstacle but the target, capped at `cap`.
  double MinDistance(const std::vector<QueryShape>& shapes, const std::string& target,
                     uint32_t target_label, double cap) const;
};

}  // namespace cell::grasp::internal

namespace cell::grasp {
struct GraspWorld::Impl : internal::World {};
}  // namespace cell::grasp
