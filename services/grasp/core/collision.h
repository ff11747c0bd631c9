#pragma once
// The gripper against the world of one request (FCL): the bin (floor, walls and rim as boxes
// from BinModel), the neighbouring parts (their collision primitives at their detected poses),
// and the scene points no part explains (an octree), minus the target part itself. Checks the
// open gripper at the grasp, the approach from the pre-grasp (swept), and the closing fingers'
// sweep; reports the first obstacle hit with a reason and a detail, and the clearance.
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "absl/status/statusor.h"
#include "services/common/model/part_library.h"
#include "services/grasp/core/grasp_types.h"
#include "services/grasp/core/gripper.h"

namespace cell::grasp {

struct WorldOptions {
  /// m; the motion core's occupancy_resolution (config/motion.yaml): both grids are aligned
  /// at the base frame's origin, so the same points make the same voxels and a gripper clear
  /// of them here is clear for PlanPick's descend and lift.
  double octree_resolution = 0.005;
  /// Every scene point is an obstacle unless it carries the checked target's label, as in the
  /// motion service's occupancy (PlanPick ignores only the picked part's labels): a grasp
  /// passed here then also passes PlanPick's descend and lift. False: the points of detected
  /// pickable parts, and those the margins below give to the bin or a part, are left to their
  /// exact geometry (fewer voxels and rejections, but grasps PlanPick then refuses). The
  /// target's own points are told apart by their label only, as in PlanPick: an unlabelled
  /// cloud makes them obstacles (perception labels its scene cloud).
  bool points_as_motion_sees_them = true;
  /// (points_as_motion_sees_them false) Scene points within this distance of the bin's floor or
  /// walls belong to the bin (the bin geometry stands for them), m.
  double bin_point_margin = 0.006;
  /// (points_as_motion_sees_them false) Scene points within this distance of a detected part's
  /// surface are that part's, m
  /// (labels first; this catches unlabelled points on a part). Points with a label of no known
  /// instance are scene obstacles.
  double part_point_margin = 0.004;
  /// The height of the rim band at the top of the walls: a contact there is COLLISION_BIN_RIM.
  double rim_band = 0.01;
  /// Clearance at which the clearance term reaches 1, m.
  double clearance_full = 0.01;
};

/// The result of one check.
struct CollisionResult {
  Rejection rejection = Rejection::kNone;  ///< kNone when free
  /// "left finger 3.2 mm into the bin wall +x", "palm 1.5 mm into part f3-i2 on the approach"
  std::string detail;
  /// "bin_wall_+x", "bin_rim_+x", "bin_floor", "part:<instance_id>", "scene" (unlabelled
  /// points), "scene:<label>" (points of a label no instance has).
  std::string obstacle;
  double penetration = 0.0;  ///< m
};

/// The checks test, in this order, the bin's walls and floor, its rim bands, the neighbours and
/// the scene (for each: left finger, right finger, palm); the first hit decides. Every check
/// also takes `target_label`: the scene points with that cloud label (an unknown segment a
/// model-free grasp takes; 0: none) are not obstacles for it. Cost with culling: see
/// collision_test (PrintsTimings).
/// Thread safety: immutable after Create; the const checks may run concurrently.
class GraspWorld {
 public:
  /// Builds the world. `parts` are all detected parts (obstacles except the target of each
  /// check); `library` gives their collision primitives. INVALID_ARGUMENT naming
  /// "parts[i].part_type" for an unknown type.
  static absl::StatusOr<std::unique_ptr<GraspWorld>> Create(const Bin& bin,
                                                            const std::vector<PartIn>& parts,
                                                            const model::PartLibrary& library,
                                                            const SceneCloud& cloud,
                                                            const WorldOptions& options);
  ~GraspWorld();

  /// The open gripper (opening `open_width`) at X_B_T against everything but the part with
  /// `target_instance` (empty: none excluded). COLLISION_BIN_WALL / _RIM / _NEIGHBOUR / _SCENE.
  CollisionResult CheckGripper(const Gripper& g, const Eigen::Isometry3d& X_B_T, double open_width,
                               const std::string& target_instance, uint32_t target_label = 0) const;
  /// The open gripper swept from X_B_T_pregrasp to X_B_T_grasp (straight line, same
  /// orientation) against everything but the target: COLLISION_APPROACH (detail names what).
  CollisionResult CheckApproach(const Gripper& g, const Eigen::Isometry3d& X_B_T_pregrasp,
                                const Eigen::Isometry3d& X_B_T_grasp, double open_width,
                                const std::string& target_instance,
                                uint32_t target_label = 0) const;
  /// The gripper closed to `grasp_width` swept from the grasp straight to the lift pose against
  /// everything but the target: TRANSFER_BLOCKED (detail "... on the lift"): a neighbour leaning
  /// over the fingers, or a wall the lift would drag them along.
  CollisionResult CheckLift(const Gripper& g, const Eigen::Isometry3d& X_B_T_grasp,
                            const Eigen::Isometry3d& X_B_T_lift, double grasp_width,
                            const std::string& target_instance, uint32_t target_label = 0) const;
  /// The part `target_instance` itself lifted by `lift_B` (its primitives translated, as it
  /// hangs in the jaws at the lift pose, where the transfer starts) against everything but
  /// itself: TRANSFER_BLOCKED (detail "the part ... at the lift height"). PlanPick checks the
  /// held part there and refuses a transfer that starts in contact; a part lying under a
  /// neighbour's edge fails here. Free when there is no such part.
  CollisionResult CheckLiftedPart(const std::string& target_instance, const Eigen::Vector3d& lift_B,
                                  uint32_t target_label = 0) const;
  /// The fingers' sweep from `open_width` to `grasp_width` against everything but the target:
  /// COLLISION_CLOSING.
  CollisionResult CheckClosing(const Gripper& g, const Eigen::Isometry3d& X_B_T, double open_width,
                               double grasp_width, const std::string& target_instance,
                               uint32_t target_label = 0) const;
  /// Smallest distance of the open gripper at X_B_T to any obstacle but the target, m
  /// (capped at options.clearance_full · 4).
  double Clearance(const Gripper& g, const Eigen::Isometry3d& X_B_T, double open_width,
                   const std::string& target_instance, uint32_t target_label = 0) const;

  /// Counts, for diagnosis and tests.
  size_t scene_obstacle_points() const;
  const Bin& bin() const;

 private:
  GraspWorld();
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace cell::grasp
