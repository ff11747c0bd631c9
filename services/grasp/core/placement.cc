// PlacementPlanner (placement.h): the seated or released part pose, the TCP poses of the
// insertion and the retreat, and the checks of the gripper and the part against the target's
// solids (collision_internal.h for the FCL helpers).
#include "services/grasp/core/placement.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "absl/strings/str_join.h"
#include "services/common/core/status_macros.h"
#include "services/grasp/core/collision_internal.h"

namespace cell::grasp {

namespace internal {

/// A shape of the target's solids in the target's frame F (fixture or belt).
struct TargetSolid {
  std::string name;      ///< the cell solid's name, "fixture_pin_1"
  std::string category;  ///< fixture, pin, nozzle, conveyor
  bool seat = false;     ///< the plate (belt) the part is set on
  model::PlacedShape shape_F;
  std::shared_ptr<fcl::CollisionGeometryd> geometry;
};

}  // namespace internal

struct PlacementPlanner::Impl {
  std::vector<internal::TargetSolid> fixture;
  std::vector<internal::TargetSolid> conveyor;
  PlacementConfig config;
};

namespace {

using Solid = internal::TargetSolid;

// Every primitive shape of the solids `take` accepts, in the frame F (X_W_F given).
std::vector<Solid> SolidsIn(const model::CellDescription& cell, const Eigen::Isometry3d& X_W_F,
                            const std::string& seat_solid, bool (*take)(const model::Solid&)) {
  std::vector<Solid> out;
  const Eigen::Isometry3d X_F_W = X_W_F.inverse();
  for (const model::Solid& solid : cell.solids) {
    if (!take(solid)) continue;
    const Eigen::Isometry3d X_F_solid = X_F_W * solid.X_W_solid;
    for (const model::PlacedShape& s : solid.shapes) {
      Solid o;
      o.name = solid.name;
      o.category = solid.category;
      o.seat = solid.name == seat_solid;
      o.shape_F = {s.shape, X_F_solid * s.X_parent_shape};
      o.geometry = internal::MakeGeometry(s.shape);
      if (o.geometry != nullptr) out.push_back(std::move(o));  // meshes: none at the targets
    }
  }
  return out;
}

// A shape of the gripper or the part, placed in B, and who it is.
struct Mover {
  std::string who;
  model::PlacedShape s_B;
};

// The first of `movers` that hits one of `solids` (placed by X_B_F); `skip_seat` leaves out the
// plate the part is set on. Empty when free.
std::string FirstHit(const std::vector<Mover>& movers, const std::vector<Solid>& solids,
                     const Eigen::Isometry3d& X_B_F, bool skip_seat) {
  for (const Mover& m : movers) {
    const auto geometry = internal::MakeGeometry(m.s_B.shape);
    if (geometry == nullptr) continue;
    const fcl::Transform3d X_m = internal::ToFcl(m.s_B.X_parent_shape);
    const Eigen::AlignedBox3d box = internal::ShapeAabb(m.s_B, Eigen::Isometry3d::Identity());
    for (const Solid& solid : solids) {
      if (skip_seat && solid.seat) continue;
      const model::PlacedShape solid_B{solid.shape_F.shape, X_B_F * solid.shape_F.X_parent_shape};
      if (!box.intersects(internal::ShapeAabb(solid_B, Eigen::Isometry3d::Identity()))) continue;
      const fcl::Transform3d X_s = internal::ToFcl(solid_B.X_parent_shape);
      if (!internal::Collide(*geometry, X_m, *solid.geometry, X_s, false).hit) continue;
      const internal::Hit hit = internal::Collide(*geometry, X_m, *solid.geometry, X_s, true);
      return internal::Detail(m.who, hit.depth, solid.name);
    }
  }
  return "";
}

// The gripper's shapes at X_B_T and `width`, each swept by d_B.
std::vector<Mover> GripperMovers(const Gripper& g, const Eigen::Isometry3d& X_B_T, double width,
                                 const Eigen::Vector3d& d_B) {
  const PlacedGripper placed = PlaceGripper(g, X_B_T, width);
  std::vector<Mover> out;
  auto add = [&](const char* who, const std::vector<model::PlacedShape>& list) {
    for (const model::PlacedShape& s : list) {
      for (model::PlacedShape& swept : internal::Sweep(s, d_B)) out.push_back({who, swept});
    }
  };
  add("left finger", placed.left);
  add("right finger", placed.right);
  add("palm", placed.palm);
  return out;
}

// The part's collision primitives at X_B_P, each swept by d_B.
std::vector<Mover> PartMovers(const model::PartType& part, const Eigen::Isometry3d& X_B_P,
                              const Eigen::Vector3d& d_B) {
  std::vector<Mover> out;
  for (const model::PlacedShape& s : part.collision) {
    const model::PlacedShape s_B{s.shape, X_B_P * s.X_parent_shape};
    for (model::PlacedShape& swept : internal::Sweep(s_B, d_B)) {
      out.push_back({absl::StrCat("the part (", part.name, ")"), swept});
    }
  }
  return out;
}

// Smallest distance between the part at X_B_P and the pins and nozzle placed by X_B_F.
double SeatClearance(const model::PartType& part, const Eigen::Isometry3d& X_B_P,
                     const std::vector<Solid>& solids, const Eigen::Isometry3d& X_B_F,
                     std::string* nearest) {
  double best = std::numeric_limits<double>::infinity();
  for (const model::PlacedShape& s : part.collision) {
    const auto geometry = internal::MakeGeometry(s.shape);
    if (geometry == nullptr) continue;
    const fcl::Transform3d X_p = internal::ToFcl(X_B_P * s.X_parent_shape);
    for (const Solid& solid : solids) {
      if (solid.category != "pin" && solid.category != "nozzle") continue;
      const double d = internal::Distance(*geometry, X_p, *solid.geometry,
                                          internal::ToFcl(X_B_F * solid.shape_F.X_parent_shape));
      if (d < best) {
        best = d;
        *nearest = solid.name;
      }
    }
  }
  return best;
}

// The yaw about the belt's z that brings the place orientation R_B_belt Rz(yaw) R_P_T closest
// to R_B_hold (largest trace of R_hold^T R_place).
double YawClosestTo(const Eigen::Matrix3d& R_B_belt, const Eigen::Matrix3d& R_P_T,
                    const Eigen::Matrix3d& R_B_hold) {
  const Eigen::Matrix3d M = R_P_T * R_B_hold.transpose() * R_B_belt;
  return std::atan2(M(0, 1) - M(1, 0), M(0, 0) + M(1, 1));
}

}  // namespace

PlacementPlanner::PlacementPlanner(const model::CellDescription& cell, PlacementConfig config) {
  auto impl = std::make_shared<Impl>();
  impl->config = config;
  impl->fixture =
      SolidsIn(cell, cell.fixture.X_W_fixture, cell.fixture.solid, [](const model::Solid& s) {
        return s.category == "fixture" || s.category == "pin" || s.category == "nozzle";
      });
  impl->conveyor = SolidsIn(cell, cell.conveyor.X_W_belt, cell.conveyor.solid,
                            [](const model::Solid& s) { return s.category == "conveyor"; });
  impl_ = std::move(impl);
}

PlacementOut PlacementPlanner::Plan(const PlacementRequestIn& in, const Gripper& gripper) const {
  CELL_DEMAND(in.part != nullptr);
  const model::PartType& part = *in.part;
  const PlacementConfig& c = impl_->config;
  const double approach = in.approach_distance > 0 ? in.approach_distance : c.approach_distance;
  const double retreat = in.retreat_distance > 0 ? in.retreat_distance : c.retreat_distance;
  const double margin = in.release_margin > 0 ? in.release_margin : c.release_margin;
  const bool fixture = in.target == PlacementRequestIn::Target::kFixture;
  const Eigen::Isometry3d X_T_P_inv = in.X_T_P.inverse();

  PlacementOut out;
  Eigen::Isometry3d X_B_F;  // the target frame: fixture or belt
  if (fixture) {
    X_B_F = in.X_B_fixture;
    out.X_B_P = X_B_F * part.X_fixture_P;
  } else {
    X_B_F = in.X_B_conveyor;
    const double height = in.release_height > 0 ? in.release_height : c.conveyor_release_height;
    const double yaw = in.X_B_T_hold.has_value() ? YawClosestTo(X_B_F.linear(), X_T_P_inv.linear(),
                                                                in.X_B_T_hold->linear())
                                                 : 0.0;
    out.X_B_P = X_B_F * Eigen::Translation3d(0, 0, height - part.bbox_min.z()) *
                Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ());
  }
  const Eigen::Vector3d up_B = X_B_F.linear().col(2);
  out.X_B_T_place = out.X_B_P * X_T_P_inv;
  out.X_B_T_preplace = out.X_B_T_place;
  out.X_B_T_preplace.translation() += approach * up_B;
  out.X_B_T_retreat = out.X_B_T_place * Eigen::Translation3d(0, 0, -retreat);
  out.insertion_direction_B = -up_B;
  out.insertion_distance = approach;
  out.max_insertion_force = c.max_insertion_force;
  out.release_width = in.grasp_width + margin;

  const std::vector<Solid>& solids = fixture ? impl_->fixture : impl_->conveyor;
  std::vector<std::string> problems;
  auto note = [&](const std::string& detail, const char* when) {
    if (!detail.empty()) problems.push_back(absl::StrCat(detail, when));
  };
  if (fixture) {
    std::string nearest;
    out.seat_clearance = SeatClearance(part, out.X_B_P, solids, X_B_F, &nearest);
    if (!(out.seat_clearance > 0)) {
      problems.push_back(
          absl::StrCat("the seated part (", part.name, ") does not clear ", nearest));
    }
    if (!std::isfinite(out.seat_clearance)) out.seat_clearance = 0.0;
  }
  // The part on its way down: against the plate it stops seat_allowance short of the seat.
  const Eigen::Vector3d down = -approach * up_B;
  const Eigen::Isometry3d X_B_P_pre = Eigen::Translation3d(approach * up_B) * out.X_B_P;
  note(FirstHit(PartMovers(part, X_B_P_pre, down), solids, X_B_F, true), " on the insertion");
  std::vector<Solid> seats;
  for (const Solid& s : solids) {
    if (s.seat) seats.push_back(s);
  }
  const Eigen::Vector3d down_to_allowance = down + c.seat_allowance * up_B;
  note(FirstHit(PartMovers(part, X_B_P_pre, down_to_allowance), seats, X_B_F, false),
       " on the insertion");
  // The gripper holding the part on the way down, open at the release, and on the retreat.
  note(FirstHit(GripperMovers(gripper, out.X_B_T_preplace, in.grasp_width, down), solids, X_B_F,
                false),
       " on the insertion");
  const std::string at_release =
      FirstHit(GripperMovers(gripper, out.X_B_T_place, out.release_width, Eigen::Vector3d::Zero()),
               solids, X_B_F, false);
  note(at_release, " at the release");
  if (at_release.empty()) {  // the retreat's sweep starts at the release pose
    note(FirstHit(GripperMovers(gripper, out.X_B_T_place, out.release_width,
                                out.X_B_T_retreat.translation() - out.X_B_T_place.translation()),
                  solids, X_B_F, false),
         " on the retreat");
  }

  out.ok = problems.empty();
  if (!out.ok) {
    out.reasons = {Rejection::kCollisionTarget};
    out.message = absl::StrJoin(problems, "; ");
  } else if (fixture) {
    out.message = absl::StrFormat("seated with %.2f mm clearance to the pins and nozzle",
                                  out.seat_clearance * 1e3);
  } else {
    out.message = "released on the conveyor";
  }
  return out;
}

}  // namespace cell::grasp
