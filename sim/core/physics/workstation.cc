// PhysicsWorld: the workstation's solids, the sliding door, the shaking bin, the conveyor belt, and
// the contact-added callback (per-child friction of robot bodies, belt surface motion).
#include <algorithm>
#include <cmath>
#include <utility>

#include "absl/status/status.h"
#include "absl/strings/str_cat.h"
#include "services/common/core/status_macros.h"
#include "sim/core/physics/world_impl.h"

namespace cell::sim::internal {
namespace {

const BodyTag* TagOf(const btCollisionObjectWrapper* wrap) {
  return static_cast<const BodyTag*>(wrap->getCollisionObject()->getUserPointer());
}

// Points on the belt's top surface, within its rectangle (+ this margin), are driven.
constexpr double kBeltMargin = 0.005;  // m
// The belt drives contacts whose normal is within ~45° of the belt's up axis.
constexpr double kBeltMinNormalZ = 0.7;

}  // namespace

void ApplyBeltMotion(const BeltSurface& belt, bool belt_is_body0, btManifoldPoint& cp) {
  const btVector3& p_W = belt_is_body0 ? cp.m_positionWorldOnA : cp.m_positionWorldOnB;
  const Eigen::Vector3d p_belt = belt.X_W_belt.inverse() * ToEigen(p_W);
  if (std::abs(p_belt.x()) > belt.length / 2 + kBeltMargin ||
      std::abs(p_belt.y()) > belt.width / 2 + kBeltMargin || std::abs(p_belt.z()) > kBeltMargin) {
    return;
  }
  // m_normalWorldOnB points from body 1 to body 0.
  const btVector3 n_up = belt_is_body0 ? -cp.m_normalWorldOnB : cp.m_normalWorldOnB;
  const btVector3 z_belt = ToBt(Eigen::Vector3d(belt.X_W_belt.linear().col(2)));
  if (n_up.dot(z_belt) < kBeltMinNormalZ) return;
  const btVector3 x_belt = ToBt(Eigen::Vector3d(belt.X_W_belt.linear().col(0)));
  btVector3 dir = x_belt - cp.m_normalWorldOnB * x_belt.dot(cp.m_normalWorldOnB);
  if (dir.length2() < 1e-12) return;
  dir.normalize();
  cp.m_lateralFrictionDir1 = dir;
  cp.m_lateralFrictionDir2 = dir.cross(cp.m_normalWorldOnB);
  // The solver drives dir·(v0 - v1) to m_contactMotion1; the belt itself does not move.
  cp.m_contactMotion1 = belt_is_body0 ? -belt.speed : belt.speed;
  cp.m_contactMotion2 = 0.0;
  cp.m_contactPointFlags |= BT_CONTACT_FLAG_LATERAL_FRICTION_INITIALIZED;
}

bool OnContactAdded(btManifoldPoint& cp, const btCollisionObjectWrapper* wrap0, int /*part0*/,
                    int index0, const btCollisionObjectWrapper* wrap1, int /*part1*/, int index1) {
  const BodyTag* tag0 = TagOf(wrap0);
  const BodyTag* tag1 = TagOf(wrap1);
  if (tag0 == nullptr || tag1 == nullptr) return true;
  cp.m_combinedFriction = CombineFriction(tag0->FrictionOf(index0), tag1->FrictionOf(index1));
  if (tag0->belt != nullptr) {
    ApplyBeltMotion(*tag0->belt, /*belt_is_body0=*/true, cp);
  } else if (tag1->belt != nullptr) {
    ApplyBeltMotion(*tag1->belt, /*belt_is_body0=*/false, cp);
  }
  return true;
}

absl::Status PhysicsWorldImpl::InitWorkstation() {
  belt_ = std::make_unique<BeltSurface>();
  belt_->X_W_belt = cell_.conveyor.X_W_belt;
  belt_->length = cell_.conveyor.length;
  belt_->width = cell_.conveyor.width;
  for (const std::string* named : {&cell_.door.solid, &cell_.bin.solid, &cell_.conveyor.solid}) {
    if (!named->empty() && cell_.FindSolid(*named) == nullptr) {
      return absl::InvalidArgumentError(
          absl::StrCat("cell names solid '", *named, "', which is not among its solids"));
    }
  }
  for (const model::Solid& solid : cell_.solids) {
    if (solid.shapes.empty()) continue;
    const bool is_door = !cell_.door.solid.empty() && solid.name == cell_.door.solid;
    const bool is_bin = !cell_.bin.solid.empty() && solid.name == cell_.bin.solid;
    const bool is_belt = !cell_.conveyor.solid.empty() && solid.name == cell_.conveyor.solid;
    const bool moves = is_door || is_bin;
    CELL_ASSIGN_OR_RETURN(
        btCompoundShape * shape,
        shapes_.MakeCompound(solid.shapes, Eigen::Isometry3d::Identity(), /*is_static=*/!moves,
                             absl::StrCat("solid '", solid.name, "'")));
    auto tag = std::make_unique<BodyTag>();
    tag->name = "solid:" + solid.name;
    tag->friction = solid.material.friction;
    if (moves) {
      KinematicSolid& k = is_door ? door_ : bin_;
      k.X_W_rest = solid.X_W_solid;
      k.motion = std::make_unique<btDefaultMotionState>(ToBt(solid.X_W_solid));
      btRigidBody::btRigidBodyConstructionInfo info(0.0, k.motion.get(), shape);
      info.m_friction = solid.material.friction;
      info.m_restitution = solid.material.restitution;
      info.m_rollingFriction = kRollingFriction;
      info.m_spinningFriction = kSpinningFriction;
      k.body = std::make_unique<btRigidBody>(info);
      // Mass 0 made it static; a kinematic body must not be, or the world never lets it fall
      // asleep again after a move (and it keeps waking whatever it touches).
      k.body->setCollisionFlags(
          (k.body->getCollisionFlags() & ~btCollisionObject::CF_STATIC_OBJECT) |
          btCollisionObject::CF_KINEMATIC_OBJECT);
      // Asleep while it stands still (no cost per step); moving it wakes it.
      k.body->setSleepingThresholds(1e-6, 1e-6);
      k.body->setUserPointer(tag.get());
      world_->addRigidBody(k.body.get(), kGroupKinematic, kMaskKinematic);
      k.body->setActivationState(ISLAND_SLEEPING);
    } else {
      auto object = std::make_unique<btCollisionObject>();
      object->setCollisionShape(shape);
      object->setWorldTransform(ToBt(solid.X_W_solid));
      object->setFriction(solid.material.friction);
      object->setRestitution(solid.material.restitution);
      object->setRollingFriction(kRollingFriction);
      object->setSpinningFriction(kSpinningFriction);
      int flags = object->getCollisionFlags() | btCollisionObject::CF_STATIC_OBJECT;
      if (is_belt) {
        flags |= btCollisionObject::CF_CUSTOM_MATERIAL_CALLBACK;
        tag->belt = belt_.get();
        belt_object_ = object.get();
      }
      object->setCollisionFlags(flags);
      // As addRigidBody does for static bodies: a static object is never "active", so the
      // narrowphase skips its pairs with sleeping parts.
      object->setActivationState(ISLAND_SLEEPING);
      object->setUserPointer(tag.get());
      world_->addCollisionObject(object.get(), kGroupStatic, kMaskStatic);
      solids_.push_back(std::move(object));
    }
    solid_tags_.push_back(std::move(tag));
  }
  return absl::OkStatus();
}

void PhysicsWorldImpl::MoveKinematic(KinematicSolid& k, const Eigen::Isometry3d& X_W) {
  // The world reads the motion state at the start of the next step and derives the body's
  // velocity from the change, so a closing door or a shaking bin pushes the parts it touches.
  k.motion->setWorldTransform(ToBt(X_W));
  k.body->activate(true);
}

void PhysicsWorldImpl::SetDoorOpening(double opening_m) {
  if (door_.body == nullptr || !std::isfinite(opening_m)) return;
  const double opening = std::clamp(opening_m, 0.0, std::max(0.0, cell_.door.travel));
  Eigen::Vector3d direction = cell_.door.open_direction_W;
  if (direction.norm() > 0.0) direction.normalize();
  MoveKinematic(door_, Eigen::Translation3d(direction * opening) * door_.X_W_rest);
}

void PhysicsWorldImpl::SetBinOffset(const Eigen::Vector3d& offset_W) {
  if (bin_.body == nullptr || !offset_W.allFinite()) return;
  MoveKinematic(bin_, Eigen::Translation3d(offset_W) * bin_.X_W_rest);
}

void PhysicsWorldImpl::SetConveyorSpeed(double speed_mps) {
  if (!std::isfinite(speed_mps)) return;
  belt_->speed = speed_mps;
  if (belt_object_ == nullptr) return;
  // Points already on the belt take the new speed, and whatever sleeps on it wakes up.
  for (int m = 0; m < dispatcher_->getNumManifolds(); ++m) {
    btPersistentManifold* manifold = dispatcher_->getManifoldByIndexInternal(m);
    const bool belt_is_body0 = manifold->getBody0() == belt_object_;
    if (!belt_is_body0 && manifold->getBody1() != belt_object_) continue;
    for (int p = 0; p < manifold->getNumContacts(); ++p) {
      ApplyBeltMotion(*belt_, belt_is_body0, manifold->getContactPoint(p));
    }
    const btCollisionObject* other = belt_is_body0 ? manifold->getBody1() : manifold->getBody0();
    if (manifold->getNumContacts() > 0) const_cast<btCollisionObject*>(other)->activate(true);
  }
}

}  // namespace cell::sim::internal
