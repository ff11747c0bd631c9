#pragma once
// The last few scenes the planner used (their geometry and collision checker), by a digest of
// the request's scene: the grasp planner's reachability sends the same scene (the bin's cloud
// as occupancy) in every ComputeIk call of one PlanGrasps, and building its checker (voxels,
// AABB tree) costs far more than the IK it serves.
//
// Key: FNV-1a 64 (over 64-bit words) of every field of SceneIn that shapes the checker (poses,
// shapes, occupancy points and labels, ignored labels, attached bodies, allowed pairs,
// padding, the MoveIt YAML; not gripper_width, which only sets the start state's fingers) and
// the search padding floor. A different scene colliding on 64 bits is not guarded against
// (probability about 2^-64 per pair).
//
// Thread safety: Find and Put may be called concurrently; entries are immutable and shared.
#include <cstdint>
#include <deque>
#include <memory>
#include <utility>

#include "absl/synchronization/mutex.h"
#include "services/motion/core/collision_checker.h"
#include "services/motion/core/motion_planner.h"
#include "services/motion/core/scene_geometry.h"

namespace cell::motion::internal {

struct BuiltScene {
  SceneGeometry scene;
  Eigen::Isometry3d X_world_base = Eigen::Isometry3d::Identity();
  std::shared_ptr<const CollisionChecker> checker;
};

/// The digest of a scene as BuildProblem builds it (`padding_floor`: half the validation step).
uint64_t SceneDigest(const SceneIn& scene, double padding_floor);

class SceneCache {
 public:
  explicit SceneCache(size_t capacity = 4) : capacity_(capacity) {}
  std::shared_ptr<const BuiltScene> Find(uint64_t key) const;
  void Put(uint64_t key, std::shared_ptr<const BuiltScene> built);

 private:
  size_t capacity_;
  mutable absl::Mutex mu_;
  /// Most recently used first.
  mutable std::deque<std::pair<uint64_t, std::shared_ptr<const BuiltScene>>> entries_;
};

}  // namespace cell::motion::internal
