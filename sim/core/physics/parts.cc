// PhysicsWorld: parts (dynamic rigid bodies) and the contacts of the last step.
#include <algorithm>
#include <cmath>
#include <utility>

#include "Eigen/Eigenvalues"
#include "absl/status/status.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_join.h"
#include "services/common/core/status_macros.h"
#include "sim/core/physics/world_impl.h"

namespace cell::sim::internal {

absl::StatusOr<const PhysicsWorldImpl::PartShape*> PhysicsWorldImpl::ShapeOf(
    const std::string& type) {
  auto cached = part_shapes_.find(type);
  if (cached != part_shapes_.end()) return &cached->second;
  const model::PartType* part = library_.Find(type);
  if (part == nullptr) {
    std::vector<std::string> known;
    for (const model::PartType& p : library_.parts()) known.push_back(p.name);
    return absl::NotFoundError(absl::StrCat("part type '", type, "' is not in the part library (",
                                            absl::StrJoin(known, ", "), ")"));
  }
  if (!(part->mass > 0.0) || !std::isfinite(part->mass)) {
    return absl::InvalidArgumentError(
        absl::StrCat("part type '", type, "': mass must be positive, got ", part->mass));
  }
  if (part->collision.empty()) {
    return absl::InvalidArgumentError(
        absl::StrCat("part type '", type, "' has no collision primitives"));
  }
  const Eigen::Matrix3d inertia = 0.5 * (part->inertia_com + part->inertia_com.transpose());
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eigen(inertia);
  if (eigen.info() != Eigen::Success || !(eigen.eigenvalues().minCoeff() > 0.0)) {
    return absl::InvalidArgumentError(absl::StrCat(
        "part type '", type, "': inertia_com must be positive definite, its eigenvalues are ",
        eigen.eigenvalues().x(), ", ", eigen.eigenvalues().y(), ", ", eigen.eigenvalues().z()));
  }
  PartShape shape;
  Eigen::Matrix3d V = eigen.eigenvectors();
  if (V.determinant() < 0.0) V.col(2) = -V.col(2);
  shape.X_P_com.linear() = V;
  shape.X_P_com.translation() = part->p_P_com;
  shape.mass = part->mass;
  shape.inertia = ToBt(Eigen::Vector3d(eigen.eigenvalues()));
  shape.friction = part->material.friction;
  shape.restitution = part->material.restitution;
  CELL_ASSIGN_OR_RETURN(shape.shape, shapes_.MakeCompound(part->collision, shape.X_P_com.inverse(),
                                                          /*is_static=*/false,
                                                          absl::StrCat("part type '", type, "'")));
  // Continuous collision detection with a sphere that fits inside the thinnest primitive.
  shape.ccd_radius = 0.8 * SmallestHalfExtent(part->collision);
  btVector3 lo, hi;
  shape.shape->getAabb(ToBt(shape.X_P_com), lo, hi);
  shape.geometry.p_P_centre = ToEigen((lo + hi) * 0.5);
  shape.geometry.radius = 0.5 * (hi - lo).length();
  return &part_shapes_.emplace(type, std::move(shape)).first->second;
}

absl::StatusOr<PartGeometry> PhysicsWorldImpl::GeometryOf(const std::string& type) {
  CELL_ASSIGN_OR_RETURN(const PartShape* shape, ShapeOf(type));
  return shape->geometry;
}

absl::StatusOr<int> PhysicsWorldImpl::AddPart(const std::string& type,
                                              const Eigen::Isometry3d& X_W_part) {
  if (!X_W_part.matrix().allFinite()) {
    return absl::InvalidArgumentError(absl::StrCat("AddPart('", type, "'): pose is not finite"));
  }
  CELL_ASSIGN_OR_RETURN(const PartShape* shape, ShapeOf(type));
  const int id = next_part_id_++;
  Part part;
  part.type = type;
  part.X_com_P = shape->X_P_com.inverse();
  btRigidBody::btRigidBodyConstructionInfo info(shape->mass, nullptr, shape->shape, shape->inertia);
  info.m_startWorldTransform = ToBt(X_W_part * shape->X_P_com);
  info.m_friction = shape->friction;
  info.m_restitution = shape->restitution;
  info.m_linearDamping = 0.0;
  info.m_angularDamping = 0.0;
  info.m_linearSleepingThreshold = kPartLinearSleep;
  info.m_angularSleepingThreshold = kPartAngularSleep;
  info.m_rollingFriction = kRollingFriction;
  info.m_spinningFriction = kSpinningFriction;
  part.body = std::make_unique<btRigidBody>(info);
  if (shape->ccd_radius > 0.0) {
    part.body->setCcdMotionThreshold(shape->ccd_radius);
    part.body->setCcdSweptSphereRadius(shape->ccd_radius);
  }
  part.tag = std::make_unique<BodyTag>();
  part.tag->name = absl::StrCat("part:", id);
  part.tag->friction = shape->friction;
  part.body->setUserPointer(part.tag.get());
  world_->addRigidBody(part.body.get(), kGroupPart, kMaskPart);
  parts_.emplace(id, std::move(part));
  return id;
}

void PhysicsWorldImpl::WakeTouching(const btCollisionObject* body) {
  for (int m = 0; m < dispatcher_->getNumManifolds(); ++m) {
    btPersistentManifold* manifold = dispatcher_->getManifoldByIndexInternal(m);
    if (manifold->getNumContacts() == 0) continue;
    const btCollisionObject* other = nullptr;
    if (manifold->getBody0() == body) other = manifold->getBody1();
    if (manifold->getBody1() == body) other = manifold->getBody0();
    if (other != nullptr && !other->isStaticOrKinematicObject()) {
      const_cast<btCollisionObject*>(other)->activate(true);
    }
  }
}

void PhysicsWorldImpl::RemovePart(int id) {
  auto it = parts_.find(id);
  CELL_DEMAND(it != parts_.end());
  // Whatever rested on it must not stay asleep in mid-air.
  WakeTouching(it->second.body.get());
  world_->removeRigidBody(it->second.body.get());
  parts_.erase(it);
}

std::vector<PartBody> PhysicsWorldImpl::Parts() const {
  std::vector<PartBody> out;
  out.reserve(parts_.size());
  for (const auto& [id, part] : parts_) {
    const btRigidBody& body = *part.body;
    PartBody p;
    p.id = id;
    p.type = part.type;
    const Eigen::Isometry3d X_W_com = ToEigen(body.getWorldTransform());
    p.X_W_part = X_W_com * part.X_com_P;
    const Eigen::Vector3d w = ToEigen(body.getAngularVelocity());
    p.w_W = w;
    p.v_W = ToEigen(body.getLinearVelocity()) +
            w.cross(p.X_W_part.translation() - X_W_com.translation());
    p.sleeping = body.getActivationState() == ISLAND_SLEEPING;
    out.push_back(std::move(p));
  }
  return out;
}

void PhysicsWorldImpl::SetPartPose(int id, const Eigen::Isometry3d& X_W_part) {
  auto it = parts_.find(id);
  CELL_DEMAND(it != parts_.end());
  CELL_DEMAND(X_W_part.matrix().allFinite());
  btRigidBody* body = it->second.body.get();
  WakeTouching(body);
  const btTransform X_W_com = ToBt(X_W_part * it->second.X_com_P.inverse());
  body->setWorldTransform(X_W_com);
  body->setInterpolationWorldTransform(X_W_com);
  body->setLinearVelocity(btVector3(0, 0, 0));
  body->setAngularVelocity(btVector3(0, 0, 0));
  body->setInterpolationLinearVelocity(btVector3(0, 0, 0));
  body->setInterpolationAngularVelocity(btVector3(0, 0, 0));
  body->clearForces();
  body->activate(true);
  world_->updateSingleAabb(body);
}

std::vector<Contact> PhysicsWorldImpl::Contacts() const {
  // Summed per pair of names; names are compared by address (each lives in one BodyTag).
  struct Sum {
    const std::string* a;
    const std::string* b;
    double force = 0.0;
    Eigen::Vector3d weighted_p = Eigen::Vector3d::Zero();
    Eigen::Vector3d plain_p = Eigen::Vector3d::Zero();
    int points = 0;
  };
  std::vector<Sum> sums;
  const double dt = options_.time_step;
  for (int m = 0; m < dispatcher_->getNumManifolds(); ++m) {
    const btPersistentManifold* manifold = dispatcher_->getManifoldByIndexInternal(m);
    const auto* tag_a = static_cast<const BodyTag*>(manifold->getBody0()->getUserPointer());
    const auto* tag_b = static_cast<const BodyTag*>(manifold->getBody1()->getUserPointer());
    if (tag_a == nullptr || tag_b == nullptr) continue;
    for (int p = 0; p < manifold->getNumContacts(); ++p) {
      const btManifoldPoint& point = manifold->getContactPoint(p);
      if (point.getDistance() > kContactDistance) continue;
      const std::string* a = &tag_a->NameOf(point.m_index0);
      const std::string* b = &tag_b->NameOf(point.m_index1);
      auto sum = std::find_if(sums.begin(), sums.end(),
                              [&](const Sum& s) { return s.a == a && s.b == b; });
      if (sum == sums.end()) sum = sums.insert(sums.end(), Sum{a, b});
      const double force = std::max(0.0, static_cast<double>(point.getAppliedImpulse())) / dt;
      const Eigen::Vector3d p_W =
          0.5 * (ToEigen(point.getPositionWorldOnA()) + ToEigen(point.getPositionWorldOnB()));
      sum->force += force;
      sum->weighted_p += force * p_W;
      sum->plain_p += p_W;
      ++sum->points;
    }
  }
  std::vector<Contact> out(sums.size());
  for (size_t i = 0; i < sums.size(); ++i) {
    const Sum& sum = sums[i];
    out[i].body_a = *sum.a;
    out[i].body_b = *sum.b;
    out[i].normal_force = sum.force;
    out[i].p_W = sum.force > 0.0 ? Eigen::Vector3d(sum.weighted_p / sum.force)
                                 : Eigen::Vector3d(sum.plain_p / sum.points);
  }
  return out;
}

}  // namespace cell::sim::internal
