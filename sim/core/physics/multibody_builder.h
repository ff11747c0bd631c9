#pragma once
// Internal: builds a Bullet btMultiBody (Featherstone) from a RobotModel.
//
// Links joined by fixed joints are merged into one Bullet body (mass, COM and inertia combined,
// collision shapes kept as children of one compound, each child remembering its URDF link).
// Bullet's body frame is the merged body's COM with principal axes (Bullet assumes a diagonal
// inertia), so every URDF link or fixed frame is stored as a pose in that body frame.
// Each revolute/continuous/prismatic joint is one multibody link; a mimic joint is a link of
// its own that the world couples to its master (gear constraint + the master's force).
// The base is fixed in the dynamics and kinematic in collision: the world moves it.
// Thread safety: not thread-safe.

#include <map>
#include <memory>
#include <string>
#include <vector>

#include "BulletDynamics/Featherstone/btMultiBody.h"
#include "BulletDynamics/Featherstone/btMultiBodyLinkCollider.h"
#include "Eigen/Core"
#include "Eigen/Geometry"
#include "absl/status/statusor.h"
#include "services/common/model/robot_model.h"
#include "sim/core/physics/body_tag.h"
#include "sim/core/physics/shapes_to_bullet.h"

namespace cell::sim::internal {

/// Which pairs of robot bodies may collide, indexed by multibody link + 1 (0 = base).
class SelfCollisionFilter {
 public:
  explicit SelfCollisionFilter(int num_bodies)
      : n_(num_bodies), allowed_(static_cast<size_t>(num_bodies * num_bodies), 1) {}
  bool Allowed(int link_a, int link_b) const { return allowed_[Index(link_a, link_b)] != 0; }
  void Disable(int link_a, int link_b) {
    allowed_[Index(link_a, link_b)] = 0;
    allowed_[Index(link_b, link_a)] = 0;
  }
  int num_bodies() const { return n_; }

 private:
  size_t Index(int a, int b) const { return static_cast<size_t>((a + 1) * n_ + (b + 1)); }
  int n_;
  std::vector<unsigned char> allowed_;
};

/// A link collider that asks the filter instead of Bullet's parent-only rule.
class RobotLinkCollider : public btMultiBodyLinkCollider {
 public:
  RobotLinkCollider(btMultiBody* multibody, int link, const SelfCollisionFilter* filter)
      : btMultiBodyLinkCollider(multibody, link), filter_(filter) {}
  bool checkCollideWithOverride(const btCollisionObject* other) const override {
    const btMultiBodyLinkCollider* link = btMultiBodyLinkCollider::upcast(other);
    if (link == nullptr || link->m_multiBody != m_multiBody) return true;
    return filter_->Allowed(m_link, link->m_link);
  }

 private:
  const SelfCollisionFilter* filter_;
};

/// A URDF link or fixed frame: the Bullet body it belongs to and its pose in that body's frame.
struct RobotFrame {
  int body = -1;  ///< multibody link index, -1 for the base
  Eigen::Isometry3d X_B_frame = Eigen::Isometry3d::Identity();
};

struct ActuatedJoint {
  std::string name;
  int link = -1;  ///< multibody link index
  double effort = 0.0;
  bool limited = false;
  double lower = 0.0;
  double upper = 0.0;
};

struct MimicJoint {
  int link = -1;    ///< multibody link index of the follower
  int master = -1;  ///< index into RobotBuild::actuated
};

struct RobotBuild {
  std::unique_ptr<btMultiBody> multibody;
  /// One per body that has collision shapes; the base always has one (kinematic flag lives on
  /// it). base_collides is false when the base has no shapes (then it collides with nothing).
  std::vector<std::unique_ptr<RobotLinkCollider>> colliders;
  std::vector<std::unique_ptr<BodyTag>> tags;
  bool base_collides = false;
  std::unique_ptr<SelfCollisionFilter> self_filter;
  std::map<std::string, RobotFrame> frames;
  /// Pose of the root link's frame in the base's Bullet frame.
  Eigen::Isometry3d X_Bbase_root = Eigen::Isometry3d::Identity();
  std::vector<ActuatedJoint> actuated;  ///< in RobotModel::actuated_joints() order
  std::vector<MimicJoint> mimics;
};

/// INVALID_ARGUMENT naming the link or joint for a model Bullet cannot simulate (a moving body
/// without mass, a zero joint axis, a bad shape).
absl::StatusOr<RobotBuild> BuildRobot(const model::RobotModel& robot, ShapeStore& shapes);

}  // namespace cell::sim::internal
