#pragma once
// The MoveIt-style baseline: every robot link's collision shapes as FCL objects (BVHModel<OBBRSS>
// meshes, FCL primitives), checked against every obstacle shape and occupancy voxel through an
// fcl::DynamicAABBTreeCollisionManager, plus the non-disabled link pairs (AABB test, then
// fcl::collide), honouring the same allowed pairs, attached bodies and touch links as
// CollisionChecker, without sphere culling. The comparison point of the benchmark and the
// reference of CollisionChecker's property tests.
//
// Frames: as CollisionChecker (base frame, X_base_link indexed like RobotModel::links()).
// Thread safety: not thread-safe (IsFree moves its robot objects); use one per thread. Keeps a
// reference to the RobotCollisionModel.

#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "Eigen/Geometry"
#include "absl/status/statusor.h"
#include "services/motion/core/robot_collision_model.h"
#include "services/motion/core/scene_geometry.h"

namespace cell::motion {

namespace internal {
struct BaselineWorld;
}

class FclBaselineChecker {
 public:
  /// The scene is validated like CollisionChecker::Create (same status codes).
  static absl::StatusOr<std::unique_ptr<FclBaselineChecker>> Create(
      const RobotCollisionModel& model, const SceneGeometry& scene);
  ~FclBaselineChecker();

  /// true = free. Fills *contact with the first collision found. Unpadded.
  /// Precondition: X_base_link.size() == robot links.
  bool IsFree(const std::vector<Eigen::Isometry3d>& X_base_link, Contact* contact = nullptr) const;

 private:
  FclBaselineChecker() = default;
  const RobotCollisionModel* model_ = nullptr;
  std::unique_ptr<internal::BaselineWorld> world_;
};

}  // namespace cell::motion
