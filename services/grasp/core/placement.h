#pragma once
// Where the TCP goes to put a held part into the CNC fixture or onto the conveyor: the seated
// pose from the part library (X_fixture_P) and the fixture pose perception measured, the
// pre-place on the insertion line, the release and the retreat; checks of the gripper and the
// part against the fixture's solids (plate, pins, nozzle) and of the seat clearance.
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "absl/status/statusor.h"
#include "services/common/model/cell_description.h"
#include "services/common/model/part_library.h"
#include "services/grasp/core/grasp_types.h"
#include "services/grasp/core/gripper.h"

namespace cell::grasp {

struct PlacementConfig {
  double approach_distance = 0.06;         ///< m, pre-place to place along the insertion axis
  double retreat_distance = 0.08;          ///< m, along T's -z after release
  double release_margin = 0.01;            ///< m added to the grasp width for the release
  double max_insertion_force = 40.0;       ///< N
  double conveyor_release_height = 0.005;  ///< m above the belt
  /// Contact of the part with the plate (belt) it is set on is ignored within this distance
  /// above the seat (the part sits ON the plate), m.
  double seat_allowance = 0.001;
};

struct PlacementRequestIn {
  const model::PartType* part = nullptr;
  Eigen::Isometry3d X_T_P = Eigen::Isometry3d::Identity();  ///< part in the hand
  double grasp_width = 0.0;
  enum class Target { kFixture, kConveyor } target = Target::kFixture;
  Eigen::Isometry3d X_B_fixture = Eigen::Isometry3d::Identity();   ///< measured
  Eigen::Isometry3d X_B_conveyor = Eigen::Isometry3d::Identity();  ///< belt place frame
  double release_height = 0.0;                                     ///< conveyor; 0: configured
  /// Conveyor: the TCP pose now (forward kinematics of the start state), when known. The part's
  /// yaw on the belt is then the one whose place orientation is closest to it (least wrist
  /// rotation); without it the part's x lies along the belt's x.
  std::optional<Eigen::Isometry3d> X_B_T_hold;
  double approach_distance = 0.0, retreat_distance = 0.0, release_margin = 0.0;  ///< 0: config
};

struct PlacementOut {
  bool ok = false;
  std::vector<Rejection> reasons;  ///< when !ok
  std::string message;
  Eigen::Isometry3d X_B_T_preplace = Eigen::Isometry3d::Identity();
  Eigen::Isometry3d X_B_T_place = Eigen::Isometry3d::Identity();
  Eigen::Isometry3d X_B_T_retreat = Eigen::Isometry3d::Identity();
  Eigen::Isometry3d X_B_P = Eigen::Isometry3d::Identity();
  Eigen::Vector3d insertion_direction_B = -Eigen::Vector3d::UnitZ();
  double insertion_distance = 0.0;
  double max_insertion_force = 0.0;
  double release_width = 0.0;
  double seat_clearance = 0.0;  ///< m, part to pins/nozzle when seated (fixture)
};

/// Thread safety: immutable after construction; Plan is const and may run concurrently.
class PlacementPlanner {
 public:
  /// The fixture's and conveyor's solids come from the cell description, expressed in the
  /// fixture and belt frames (so a measured fixture pose moves them all).
  PlacementPlanner(const model::CellDescription& cell, PlacementConfig config);

  /// Fixture: X_B_P = X_B_fixture · X_fixture_P; insertion along the fixture's -z; pre-place
  /// approach_distance above; retreat along T's -z. Conveyor: the part flat on the belt
  /// (P's z up), its yaw keeping the TCP's approach as it is held, at release_height.
  /// NO_PLACEMENT (ok = false) with COLLISION_TARGET when the gripper holding the part on its
  /// way down, the open gripper at the place pose or on its retreat, or the part on its way
  /// down hits the target's solids (fixture: plate, pins, nozzle; conveyor: belt and frame), or
  /// the seated part would not clear the pins; `message` names the gripper part or the part
  /// and the solid with the penetration. The poses are filled in either case. The part's
  /// collision primitives stand for it (the bolt holes stay open, so the pins pass through);
  /// on the conveyor the part's lowest point (bbox_min z) is at the release height. Pure
  /// geometry (reachability is the caller's). `in.part` must not be null.
  PlacementOut Plan(const PlacementRequestIn& in, const Gripper& gripper) const;

 private:
  struct Impl;
  std::shared_ptr<const Impl> impl_;
};

}  // namespace cell::grasp
