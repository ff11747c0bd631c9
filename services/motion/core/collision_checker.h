#pragma once
// Exact and fast collision checking of robot configurations against a scene (the planner's
// state validity check and the final validation of every returned trajectory).
//
// Every body (robot link, attached body) carries a conservative two-level sphere cover
// (sphere_cover.h): its surface lies in the union of its patches' sphere ∩ box, each patch
// inside its parent sphere. A check culls in stages and lets FCL decide:
//   1. the body's bounding sphere against an AABB tree of the obstacle primitives (obstacle
//      shapes and occupancy voxels), with exact sphere-box, sphere-cylinder and sphere-sphere
//      distances;
//   2. the body's spheres, then the hit spheres' patches (structure-of-arrays loops), then the
//      patches' boxes (separating axes) against each candidate primitive;
//   3. fcl::collide (BVHModel<OBBRSS> for meshes, fcl primitives) only for the shapes whose
//      patches came close. A patch box wholly inside a solid primitive is a collision without
//      the narrow phase; an obstacle inside a solid primitive of a body (touching no patch) is
//      caught by a containment test.
// Bodies made only of primitives skip the patch stages (FCL's primitive tests are cheaper) and
// cull by each shape's bounding sphere. Self-collision runs the same stages on sphere and patch
// pairs of the non-disabled link pairs. The culling only skips pairs that cannot touch, so
// IsFree reports what FCL reports on every pair (the property tests compare it with
// FclBaselineChecker on random and near-contact states). Meshes are surfaces, as in FCL and
// MoveIt; primitives are solid.
//
// Frames: X_base_link indexed like RobotModel::links() in the robot's base frame; the scene is
// in the same frame. Units: metres.
// Thread safety: immutable after Create; the const methods may be called concurrently (their
// scratch space is thread_local). Keeps a reference to the RobotCollisionModel.

#include <memory>
#include <string>
#include <vector>

#include "Eigen/Core"
#include "Eigen/Geometry"
#include "absl/status/statusor.h"
#include "services/motion/core/checker_internal.h"
#include "services/motion/core/robot_collision_model.h"
#include "services/motion/core/scene_geometry.h"

namespace cell::motion {

class CollisionChecker {
 public:
  /// INVALID_ARGUMENT for bad shapes (non-positive sizes, non-finite poses), duplicate or empty
  /// names, an attached body on an unknown link or touching an unknown link, an allowed pair
  /// naming something that is not a link, obstacle, attached id, "occupancy" or "*", negative
  /// padding, a non-positive occupancy resolution or non-finite points; NOT_FOUND for a missing
  /// mesh file. Messages name the offending entry.
  static absl::StatusOr<std::unique_ptr<CollisionChecker>> Create(const RobotCollisionModel& model,
                                                                  const SceneGeometry& scene);

  /// Exact check against the unpadded geometry; true = free. Fills *contact with the first
  /// collision found (and FCL's penetration depth) when not free.
  /// Precondition: X_base_link.size() == robot links.
  bool IsFree(const std::vector<Eigen::Isometry3d>& X_base_link, Contact* contact = nullptr) const;
  /// Same with every obstacle and voxel inflated by the scene's padding (boxes grow by the
  /// padding on each side, cylinders and spheres likewise; mesh obstacles count as hit within
  /// the padding by FCL distance). Self-collision is not padded. Free here implies IsFree.
  bool IsFreePadded(const std::vector<Eigen::Isometry3d>& X_base_link) const;
  /// The cover only (spheres, patches and their boxes; no narrow phase), obstacles padded: the
  /// cheapest check, conservative (free here implies IsFreePadded and IsFree), but it rejects
  /// states whose patches come within their thickness (a few mm) of an obstacle or of another
  /// link.
  bool IsFreeSpheres(const std::vector<Eigen::Isometry3d>& X_base_link) const;

  /// Smallest distance between the robot (links and attached bodies) and any obstacle or
  /// voxel not allowed to touch it, by FCL (fcl::distance; fcl::collide's penetration depth,
  /// negated, when in contact). +inf without obstacles. *closest (optional) names the pair.
  /// Slow (for reports), not for the search.
  double MinClearance(const std::vector<Eigen::Isometry3d>& X_base_link,
                      Contact* closest = nullptr) const;

  /// RobotCollisionModel::DisplacementBound including this scene's attached bodies.
  double DisplacementBound(const Eigen::VectorXd& dq) const;
  /// Per actuated joint R_i of DisplacementBound (m per rad, 1 for prismatic joints).
  const Eigen::VectorXd& lever_arms() const { return lever_; }

  const RobotCollisionModel& model() const { return *model_; }
  int num_primitives() const { return static_cast<int>(prims_.size()); }
  int num_voxels() const { return num_voxels_; }

 private:
  enum class Mode { kExact, kPadded, kSpheres };
  CollisionChecker() = default;
  bool Check(const std::vector<Eigen::Isometry3d>& X, Mode mode, Contact* contact) const;
  bool Allowed(int body, int obstacle) const {
    return allowed_obstacle_[body * num_obstacles_with_occupancy_ + obstacle] != 0;
  }

  const RobotCollisionModel* model_ = nullptr;
  std::vector<std::shared_ptr<const internal::BodyGeometry>> attached_geometry_;
  std::vector<internal::CheckBody> bodies_;
  std::vector<std::pair<int, int>> self_pairs_;  // body pairs to check
  // Spheres of every body (body frame, structure of arrays) and their patch ranges.
  std::vector<double> sx_, sy_, sz_, sr_;
  std::vector<int> first_patch_, end_patch_;
  // Patches of every body: spheres, shape masks and boxes (axes, centre, half extents).
  std::vector<double> px_, py_, pz_, pr_;
  std::vector<uint64_t> pmask_;
  std::vector<Eigen::Matrix3d> box_axes_;
  std::vector<Eigen::Vector3d> box_centre_, box_half_;

  std::vector<std::string> obstacle_names_;  // the last one is "occupancy"
  int num_obstacles_with_occupancy_ = 1;
  std::vector<char> allowed_obstacle_;  // body x (obstacles + occupancy)
  std::vector<internal::CheckPrim> prims_;
  internal::AabbTree tree_;
  std::vector<std::shared_ptr<const fcl::CollisionGeometryd>> geometry_;  // owned FCL shapes
  int num_voxels_ = 0;
  double padding_ = 0.0;
  Eigen::VectorXd lever_;
};

}  // namespace cell::motion
