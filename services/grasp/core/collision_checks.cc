// The GraspWorld's checks (collision.h): the open gripper at the grasp, its sweep along the
// approach, the fingers' closing sweep and the clearance, each culled by boxes in the bin frame
// before FCL's narrow phase.
#include <algorithm>
#include <cmath>

#include "services/grasp/core/collision.h"
#include "services/grasp/core/collision_internal.h"

namespace cell::grasp {
namespace {

using World = internal::World;
using internal::QueryShape;

Rejection ReasonOf(World::Kind kind) {
  switch (kind) {
    case World::Kind::kBinWall:
    case World::Kind::kBinFloor:
      return Rejection::kCollisionBinWall;
    case World::Kind::kBinRim:
      return Rejection::kCollisionBinRim;
    case World::Kind::kPart:
      return Rejection::kCollisionNeighbour;
    case World::Kind::kScene:
      return Rejection::kCollisionScene;
  }
  return Rejection::kNone;
}

// Distance between two axis-aligned boxes (0 when they overlap).
double BoxGap(const Eigen::AlignedBox3d& a, const Eigen::AlignedBox3d& b) {
  return (a.min() - b.max()).cwiseMax(b.min() - a.max()).cwiseMax(0.0).norm();
}

// A hit found by a sweep is reported as the sweep's reason, the detail saying when.
CollisionResult AsSweep(CollisionResult r, Rejection reason, const char* when) {
  if (r.rejection == Rejection::kNone) return r;
  r.rejection = reason;
  r.detail += when;
  return r;
}

}  // namespace

QueryShape World::Query(const std::string& who, const model::PlacedShape& s_B) const {
  QueryShape q;
  q.who = who;
  q.geometry = internal::MakeGeometry(s_B.shape);
  q.X_B = internal::ToFcl(s_B.X_parent_shape);
  q.box_bin = internal::ShapeAabb(s_B, X_bin_B);
  return q;
}

std::vector<QueryShape> World::GripperShapes(const Gripper& g, const Eigen::Isometry3d& X_B_T,
                                             double width, bool fingers_only) const {
  const PlacedGripper placed = PlaceGripper(g, X_B_T, width);
  std::vector<QueryShape> out;
  for (const model::PlacedShape& s : placed.left) out.push_back(Query("left finger", s));
  for (const model::PlacedShape& s : placed.right) out.push_back(Query("right finger", s));
  if (!fingers_only) {
    for (const model::PlacedShape& s : placed.palm) out.push_back(Query("palm", s));
  }
  return out;
}

CollisionResult World::FirstHit(const std::vector<QueryShape>& shapes, const std::string& target,
                                uint32_t target_label) const {
  CollisionResult result;
  auto hits = [&](const QueryShape& q, const Obstacle& o) {
    if (q.geometry == nullptr || !q.box_bin.intersects(o.box_bin)) return false;
    if (!internal::Collide(*q.geometry, q.X_B, o.Geometry(), o.X_B, false).hit) return false;
    const internal::Hit hit = internal::Collide(*q.geometry, q.X_B, o.Geometry(), o.X_B, true);
    result.rejection = ReasonOf(o.kind);
    result.detail = internal::Detail(q.who, hit.depth, o.what);
    result.obstacle = o.obstacle;
    result.penetration = hit.depth;
    return true;
  };
  for (const std::vector<Obstacle>* list : {&bin_obstacles, &rim_obstacles}) {
    for (const QueryShape& q : shapes) {
      for (const Obstacle& o : *list) {
        if (hits(q, o)) return result;
      }
    }
  }
  for (const QueryShape& q : shapes) {
    for (const PartGroup& part : parts) {
      if (!target.empty() && part.instance_id == target) continue;
      if (!q.box_bin.intersects(part.box_bin)) continue;
      for (size_t i = part.first; i < part.first + part.count; ++i) {
        if (hits(q, part_obstacles[i])) return result;
      }
    }
  }
  for (const QueryShape& q : shapes) {
    for (const Obstacle& o : scene) {
      if (target_label != 0 && o.label == target_label) continue;
      if (hits(q, o)) return result;
    }
  }
  return result;
}

double World::MinDistance(const std::vector<QueryShape>& shapes, const std::string& target,
                          uint32_t target_label, double cap) const {
  // Pairs within the cap by their boxes' gap (a lower bound), nearest first: FCL's distance
  // runs only until the next lower bound exceeds the best distance found.
  struct Pair {
    double bound;
    const QueryShape* q;
    const Obstacle* o;
  };
  std::vector<Pair> pairs;
  auto consider = [&](const QueryShape& q, const Obstacle& o) {
    if (q.geometry == nullptr) return;
    const double bound = BoxGap(q.box_bin, o.box_bin);
    if (bound < cap) pairs.push_back({bound, &q, &o});
  };
  for (const QueryShape& q : shapes) {
    for (const Obstacle& o : bin_obstacles) consider(q, o);
    for (const Obstacle& o : rim_obstacles) consider(q, o);
    for (const PartGroup& part : parts) {
      if (!target.empty() && part.instance_id == target) continue;
      if (BoxGap(q.box_bin, part.box_bin) >= cap) continue;
      for (size_t i = part.first; i < part.first + part.count; ++i) consider(q, part_obstacles[i]);
    }
    for (const Obstacle& o : scene) {
      if (target_label == 0 || o.label != target_label) consider(q, o);
    }
  }
  std::sort(pairs.begin(), pairs.end(),
            [](const Pair& a, const Pair& b) { return a.bound < b.bound; });
  double best = cap;
  for (const Pair& p : pairs) {
    if (p.bound >= best) break;
    best = std::min(best, internal::Distance(*p.q->geometry, p.q->X_B, p.o->Geometry(), p.o->X_B));
    if (best <= 0.0) return 0.0;
  }
  return best;
}

CollisionResult GraspWorld::CheckGripper(const Gripper& g, const Eigen::Isometry3d& X_B_T,
                                         double open_width, const std::string& target_instance,
                                         uint32_t target_label) const {
  return impl_->FirstHit(impl_->GripperShapes(g, X_B_T, open_width, false), target_instance,
                         target_label);
}

CollisionResult GraspWorld::CheckApproach(const Gripper& g, const Eigen::Isometry3d& X_B_T_pregrasp,
                                          const Eigen::Isometry3d& X_B_T_grasp, double open_width,
                                          const std::string& target_instance,
                                          uint32_t target_label) const {
  return impl_->SweptHit(g, X_B_T_pregrasp, X_B_T_grasp, open_width, target_instance, target_label,
                         Rejection::kCollisionApproach, " on the approach");
}

CollisionResult GraspWorld::CheckLift(const Gripper& g, const Eigen::Isometry3d& X_B_T_grasp,
                                      const Eigen::Isometry3d& X_B_T_lift, double grasp_width,
                                      const std::string& target_instance,
                                      uint32_t target_label) const {
  return impl_->SweptHit(g, X_B_T_grasp, X_B_T_lift, grasp_width, target_instance, target_label,
                         Rejection::kTransferBlocked, " on the lift");
}

CollisionResult World::SweptHit(const Gripper& g, const Eigen::Isometry3d& X_B_T_from,
                                const Eigen::Isometry3d& X_B_T_to, double width,
                                const std::string& target, uint32_t target_label, Rejection reason,
                                const char* where) const {
  const Eigen::Vector3d d = X_B_T_to.translation() - X_B_T_from.translation();
  const Eigen::Quaterniond q_from(X_B_T_from.linear()), q_to(X_B_T_to.linear());
  const double angle = q_from.angularDistance(q_to);
  std::vector<internal::QueryShape> shapes;
  if (angle < 1e-9) {
    // A translation: every shape sweeps to one extended shape (or samples, see Sweep).
    const PlacedGripper placed = PlaceGripper(g, X_B_T_from, width);
    auto add = [&](const char* who, const std::vector<model::PlacedShape>& list) {
      for (const model::PlacedShape& s : list) {
        for (const model::PlacedShape& swept : internal::Sweep(s, d)) {
          shapes.push_back(Query(who, swept));
        }
      }
    };
    add("left finger", placed.left);
    add("right finger", placed.right);
    add("palm", placed.palm);
  } else {
    // Not a pure translation: poses every kSweepStep of TCP travel (0.1 m lever for rotation).
    const double travel = std::max(d.norm(), 0.1 * angle);
    const int n = std::max(1, static_cast<int>(std::ceil(travel / internal::kSweepStep)));
    for (int i = 0; i <= n; ++i) {
      const double s = static_cast<double>(i) / n;
      Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
      X.linear() = q_from.slerp(s, q_to).toRotationMatrix();
      X.translation() = X_B_T_from.translation() + s * d;
      for (QueryShape& q : GripperShapes(g, X, width, false)) {
        shapes.push_back(std::move(q));
      }
    }
  }
  return AsSweep(FirstHit(shapes, target, target_label), reason, where);
}

CollisionResult GraspWorld::CheckLiftedPart(const std::string& target_instance,
                                            const Eigen::Vector3d& lift_B,
                                            uint32_t target_label) const {
  const World& w = *impl_;
  std::vector<QueryShape> shapes;
  const Eigen::Vector3d lift_bin = w.X_bin_B.linear() * lift_B;
  for (const World::PartGroup& part : w.parts) {
    if (part.instance_id != target_instance) continue;
    for (size_t i = part.first; i < part.first + part.count; ++i) {
      const World::Obstacle& o = w.part_obstacles[i];
      QueryShape q;
      q.who = "the part";
      q.geometry = std::const_pointer_cast<fcl::CollisionGeometryd>(o.geometry);
      q.X_B = o.X_B;
      q.X_B.translation() += lift_B;
      q.box_bin = Eigen::AlignedBox3d(o.box_bin.min() + lift_bin, o.box_bin.max() + lift_bin);
      shapes.push_back(std::move(q));
    }
  }
  if (shapes.empty()) return {};
  return AsSweep(w.FirstHit(shapes, target_instance, target_label), Rejection::kTransferBlocked,
                 " at the lift height");
}

CollisionResult GraspWorld::CheckClosing(const Gripper& g, const Eigen::Isometry3d& X_B_T,
                                         double open_width, double grasp_width,
                                         const std::string& target_instance,
                                         uint32_t target_label) const {
  const PlacedGripper open = PlaceGripper(g, X_B_T, open_width);
  const PlacedGripper closed = PlaceGripper(g, X_B_T, grasp_width);
  std::vector<QueryShape> shapes;
  auto add = [&](const char* who, const std::vector<model::PlacedShape>& from,
                 const std::vector<model::PlacedShape>& to) {
    for (size_t i = 0; i < from.size() && i < to.size(); ++i) {
      const Eigen::Vector3d d =
          to[i].X_parent_shape.translation() - from[i].X_parent_shape.translation();
      for (const model::PlacedShape& swept : internal::Sweep(from[i], d)) {
        shapes.push_back(impl_->Query(who, swept));
      }
    }
  };
  add("left finger", open.left, closed.left);
  add("right finger", open.right, closed.right);
  return AsSweep(impl_->FirstHit(shapes, target_instance, target_label),
                 Rejection::kCollisionClosing, " while closing");
}

double GraspWorld::Clearance(const Gripper& g, const Eigen::Isometry3d& X_B_T, double open_width,
                             const std::string& target_instance, uint32_t target_label) const {
  return impl_->MinDistance(impl_->GripperShapes(g, X_B_T, open_width, false), target_instance,
                            target_label, 4.0 * impl_->options.clearance_full);
}

}  // namespace cell::grasp
