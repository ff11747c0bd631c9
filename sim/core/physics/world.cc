// PhysicsWorld: set-up, stepping and the robot multibody.
#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <utility>

#include "LinearMath/btTransformUtil.h"
#include "absl/status/status.h"
#include "absl/strings/str_cat.h"
#include "services/common/core/status_macros.h"
#include "sim/core/physics/robot_constraints.h"
#include "sim/core/physics/world_impl.h"

namespace cell::sim {
namespace internal {
namespace {

btScalar CombinedFriction(const btCollisionObject* a, const btCollisionObject* b) {
  return CombineFriction(a->getFriction(), b->getFriction());
}
// Rolling and spinning friction are set on parts and solids, spinning friction also on the finger
// pads (their elastomer patch), so min() leaves them out of every other contact with the robot.
btScalar CombinedSpinning(const btCollisionObject* a, const btCollisionObject* b) {
  return std::min(a->getSpinningFriction(), b->getSpinningFriction());
}
btScalar CombinedRolling(const btCollisionObject* a, const btCollisionObject* b) {
  return std::min(a->getRollingFriction(), b->getRollingFriction());
}

// Two robot bodies whose shapes already overlap at rest never collide with each other.
struct OverlapCallback : btCollisionWorld::ContactResultCallback {
  bool overlap = false;
  bool needsCollision(btBroadphaseProxy*) const override { return true; }
  btScalar addSingleResult(btManifoldPoint& cp, const btCollisionObjectWrapper*, int, int,
                           const btCollisionObjectWrapper*, int, int) override {
    if (cp.getDistance() < -1e-4) overlap = true;
    return 0;
  }
};

// How far a contact's witness point may lie outside its own shape (shape margins are 1 mm).
constexpr double kWitnessTolerance = 0.0015;  // m

// Distance of p (shape frame) outside a box, Z-cylinder or sphere; 0 inside; 0 for others.
double OutsideShape(const btCollisionShape* shape, const btVector3& p) {
  switch (shape->getShapeType()) {
    case BOX_SHAPE_PROXYTYPE: {
      const btVector3 h = static_cast<const btBoxShape*>(shape)->getHalfExtentsWithMargin();
      const Eigen::Vector3d q(std::max(0.0, std::abs(p.x()) - h.x()),
                              std::max(0.0, std::abs(p.y()) - h.y()),
                              std::max(0.0, std::abs(p.z()) - h.z()));
      return q.norm();
    }
    case CYLINDER_SHAPE_PROXYTYPE: {
      const auto* c = static_cast<const btCylinderShape*>(shape);
      if (c->getUpAxis() != 2) return 0.0;
      const btVector3 h = c->getHalfExtentsWithMargin();
      const double dr = std::max(0.0, std::hypot(p.x(), p.y()) - h.x());
      const double dz = std::max(0.0, std::abs(p.z()) - h.z());
      return std::hypot(dr, dz);
    }
    case SPHERE_SHAPE_PROXYTYPE:
      return std::max(0.0, p.length() - static_cast<const btSphereShape*>(shape)->getRadius());
    default:
      return 0.0;
  }
}

// How far a manifold point's witness on object `o` (child `index` of a compound) lies outside
// that child shape.
double WitnessOutside(const btCollisionObject* o, int index, const btVector3& p_W) {
  const btCollisionShape* shape = o->getCollisionShape();
  btTransform X = o->getWorldTransform();
  if (shape->isCompound()) {
    const auto* compound = static_cast<const btCompoundShape*>(shape);
    if (index < 0 || index >= compound->getNumChildShapes()) return 0.0;
    X = X * compound->getChildTransform(index);
    shape = compound->getChildShape(index);
  }
  return OutsideShape(shape, X.inverse() * p_W);
}

// Bullet's multipoint manifolds (the perturbation that gives a part lying on a face several
// contact points) also run for curved shapes touching the robot, and there they can add points
// that lie off the shapes: a cylinder 5 mm from a box got a "touching" point 1 cm outside the
// box, and the solver pushed the arm away with hundreds of newtons. The bracket's boss (a
// cylinder) did the same to the fingers coming down beside it: a boss grasp turned 30° about
// its approach stopped 30 mm high on points 11 mm off the boss, pressed with 140-490 N.
// Contacts of the robot (with itself or anything else) whose witness points are not on their
// shapes are dropped before the solver sees them.
void DropPhantomContacts(btPersistentManifold* m) {
  for (int i = m->getNumContacts() - 1; i >= 0; --i) {
    const btManifoldPoint& p = m->getContactPoint(i);
    if (WitnessOutside(m->getBody0(), p.m_index0, p.getPositionWorldOnA()) > kWitnessTolerance ||
        WitnessOutside(m->getBody1(), p.m_index1, p.getPositionWorldOnB()) > kWitnessTolerance) {
      m->removeContactPoint(i);
    }
  }
}

void NearCallback(btBroadphasePair& pair, btCollisionDispatcher& dispatcher,
                  const btDispatcherInfo& info) {
  btCollisionDispatcher::defaultNearCallback(pair, dispatcher, info);
  if (pair.m_algorithm == nullptr) return;
  // Only pairs with a robot link are filtered: the others (parts in the pile, parts on the
  // workstation) return here.
  const auto* a = btMultiBodyLinkCollider::upcast(
      static_cast<const btCollisionObject*>(pair.m_pProxy0->m_clientObject));
  const auto* b = btMultiBodyLinkCollider::upcast(
      static_cast<const btCollisionObject*>(pair.m_pProxy1->m_clientObject));
  if (a == nullptr && b == nullptr) return;
  btManifoldArray manifolds;
  pair.m_algorithm->getAllContactManifolds(manifolds);
  for (int i = 0; i < manifolds.size(); ++i) DropPhantomContacts(manifolds[i]);
}

}  // namespace

PhysicsWorldImpl::PhysicsWorldImpl(const model::RobotModel& robot,
                                   const model::CellDescription& cell,
                                   const model::PartLibrary& parts, const PhysicsOptions& options)
    : robot_model_(robot), cell_(cell), library_(parts), options_(options) {}

PhysicsWorldImpl::~PhysicsWorldImpl() {
  if (world_ != nullptr) {
    for (auto& [id, part] : parts_) world_->removeRigidBody(part.body.get());
    for (auto& constraint : constraints_) world_->removeMultiBodyConstraint(constraint.get());
    for (auto& collider : robot_.colliders) world_->removeCollisionObject(collider.get());
    if (robot_.multibody != nullptr) world_->removeMultiBody(robot_.multibody.get());
    for (KinematicSolid* k : {&door_, &bin_}) {
      if (k->body != nullptr) world_->removeRigidBody(k->body.get());
    }
    for (auto& solid : solids_) world_->removeCollisionObject(solid.get());
  }
  world_.reset();
  solver_.reset();
  broadphase_.reset();
  dispatcher_.reset();
  collision_config_.reset();
}

absl::Status PhysicsWorldImpl::Init() {
  // Bullet keeps these as process globals; every world sets the same values.
  gDeactivationTime = kDeactivationTime;
  gContactAddedCallback = &OnContactAdded;
  gCalculateCombinedFrictionCallback = &CombinedFriction;
  gCalculateCombinedSpinningFrictionCallback = &CombinedSpinning;
  gCalculateCombinedRollingFrictionCallback = &CombinedRolling;

  collision_config_ = std::make_unique<btDefaultCollisionConfiguration>();
  // Several contact points per step for flat contacts (a part on a table, a pad on a face).
  collision_config_->setConvexConvexMultipointIterations(3, 3);
  collision_config_->setPlaneConvexMultipointIterations(3, 3);
  dispatcher_ = std::make_unique<btCollisionDispatcher>(collision_config_.get());
  dispatcher_->setNearCallback(&NearCallback);
  broadphase_ = std::make_unique<btDbvtBroadphase>();
  solver_ = std::make_unique<btMultiBodyConstraintSolver>();
  world_ = std::make_unique<CellDynamicsWorld>(dispatcher_.get(), broadphase_.get(), solver_.get(),
                                               collision_config_.get());
  world_->setGravity(ToBt(options_.gravity_W));
  // Sleeping parts keep their broadphase boxes: this is what makes a settled bin cheap.
  world_->setForceUpdateAllAabbs(false);
  btContactSolverInfo& info = world_->getSolverInfo();
  info.m_numIterations = options_.solver_iterations;
  info.m_timeStep = options_.time_step;
  // Two friction directions (one would let a held part slide sideways freely), and contact
  // points may carry their own friction directions (the conveyor belt's surface motion).
  info.m_solverMode |= SOLVER_USE_2_FRICTION_DIRECTIONS | SOLVER_ENABLE_FRICTION_DIRECTION_CACHING;
  // Penetration is removed by split impulses (position-only pseudo velocities) for every
  // contact, not by Bullet's default Baumgarte term for shallow ones, which feeds energy into
  // a pile of parts: jitter that kept a settled bin awake and once in a while threw a part
  // out of the bin.
  info.m_splitImpulse = true;
  info.m_splitImpulsePenetrationThreshold = 0.0;
  info.m_erp2 = 0.1;
  // A little compliance bounds the impulse of a contact along which the robot can hardly move
  // (a link driven into a solid by the kinematic base); without it the solver divides by a
  // near-zero mobility and flings the arm. 1e-5 1/kg caps the effective mass at 100 t and
  // leaves ordinary contacts (kilograms) practically rigid.
  info.m_globalCfm = 1e-5;
  info.m_leastSquaresResidualThreshold = 1e-10;

  CELL_RETURN_IF_ERROR(InitRobot());
  CELL_RETURN_IF_ERROR(InitWorkstation());
  return absl::OkStatus();
}

absl::Status PhysicsWorldImpl::InitRobot() {
  CELL_ASSIGN_OR_RETURN(robot_, BuildRobot(robot_model_, shapes_));
  btMultiBody* mb = robot_.multibody.get();
  world_->addMultiBody(mb);
  for (auto& collider : robot_.colliders) {
    const bool is_base = collider->m_link < 0;
    int group = kGroupRobot;
    int mask = kMaskRobot;
    if (is_base) {
      group = robot_.base_collides ? kGroupRobotBase : 0;
      mask = robot_.base_collides ? kMaskRobotBase : 0;
    }
    world_->addCollisionObject(collider.get(), group, mask);
  }
  for (const ActuatedJoint& joint : robot_.actuated) {
    if (!joint.limited) continue;
    auto limit = std::make_unique<JointLimit>(mb, joint.link, joint.lower, joint.upper);
    world_->addMultiBodyConstraint(limit.get());
    constraints_.push_back(std::move(limit));
  }
  for (const MimicJoint& mimic : robot_.mimics) {
    auto gear =
        std::make_unique<MimicConstraint>(mb, mimic.link, robot_.actuated[mimic.master].link);
    gear->setMaxAppliedImpulse(1e4 * options_.time_step);
    world_->addMultiBodyConstraint(gear.get());
    constraints_.push_back(std::move(gear));
  }
  tau_ = Eigen::VectorXd::Zero(static_cast<int>(robot_.actuated.size()));
  SetBasePose(Eigen::Isometry3d::Identity());
  base_at_last_step_ = mb->getBaseWorldTransform();
  DisableSelfCollisionsAtRest();
  return absl::OkStatus();
}

void PhysicsWorldImpl::DisableSelfCollisionsAtRest() {
  // The rest configurations: q = 0 (within the limits) and the "home" pose.
  Eigen::VectorXd zero = Eigen::VectorXd::Zero(tau_.size());
  for (int i = 0; i < zero.size(); ++i) {
    const ActuatedJoint& joint = robot_.actuated[i];
    if (joint.limited) zero[i] = std::clamp(0.0, joint.lower, joint.upper);
  }
  std::vector<Eigen::VectorXd> rest = {zero};
  auto home = robot_model_.named_poses().find("home");
  if (home != robot_model_.named_poses().end() && home->second.size() == tau_.size()) {
    rest.push_back(home->second);
  }
  for (const Eigen::VectorXd& q : rest) {
    SetJointState(q);
    for (size_t i = 0; i < robot_.colliders.size(); ++i) {
      for (size_t j = i + 1; j < robot_.colliders.size(); ++j) {
        RobotLinkCollider* a = robot_.colliders[i].get();
        RobotLinkCollider* b = robot_.colliders[j].get();
        if (!robot_.self_filter->Allowed(a->m_link, b->m_link)) continue;
        if ((a->m_link < 0 && !robot_.base_collides) || (b->m_link < 0 && !robot_.base_collides)) {
          continue;
        }
        OverlapCallback overlap;
        world_->contactPairTest(a, b, overlap);
        if (overlap.overlap) robot_.self_filter->Disable(a->m_link, b->m_link);
      }
    }
  }
  SetJointState(zero);
}

void PhysicsWorldImpl::Step() {
  btMultiBody* mb = robot_.multibody.get();
  // The kinematic base moves with the velocity of its pose change since the last step, so the
  // links' velocities (and the friction on a held part) include the walking motion.
  btVector3 v_base(0, 0, 0), w_base(0, 0, 0);
  const btTransform base = mb->getBaseWorldTransform();
  if (!(base.getOrigin() == base_at_last_step_.getOrigin() &&
        base.getBasis() == base_at_last_step_.getBasis())) {
    btTransformUtil::calculateVelocity(base_at_last_step_, base, options_.time_step, v_base,
                                       w_base);
  }
  mb->setBaseVel(v_base);
  mb->setBaseOmega(w_base);
  for (size_t i = 0; i < robot_.actuated.size(); ++i) {
    mb->addJointTorque(robot_.actuated[i].link, tau_[static_cast<int>(i)]);
  }
  // A mimic joint gets its master's force too: both jaws push with the commanded force.
  for (const MimicJoint& mimic : robot_.mimics) mb->addJointTorque(mimic.link, tau_[mimic.master]);
  // maxSubSteps = 0: exactly one step of time_step (no accumulator, no interpolation).
  world_->stepSimulation(options_.time_step, 0, options_.time_step);
  base_at_last_step_ = mb->getBaseWorldTransform();
  ++steps_;
  body_poses_valid_ = false;
}

void PhysicsWorldImpl::RefreshRobotColliders() {
  btMultiBody* mb = robot_.multibody.get();
  mb->forwardKinematics(scratch_q_, scratch_v_);
  mb->updateCollisionObjectWorldTransforms(scratch_q_, scratch_v_);
  for (auto& collider : robot_.colliders) world_->updateSingleAabb(collider.get());
  body_poses_valid_ = false;
}

void PhysicsWorldImpl::SetBasePose(const Eigen::Isometry3d& X_W_base) {
  CELL_DEMAND(X_W_base.matrix().allFinite());
  btMultiBody* mb = robot_.multibody.get();
  const btTransform next = ToBt(X_W_base * robot_.X_Bbase_root.inverse());
  const btTransform& previous = base_at_last_step_;
  const btTransform delta = previous.inverseTimes(next);
  const bool teleport = delta.getOrigin().length() > kMaxBaseStep ||
                        std::abs(delta.getRotation().getAngleShortestPath()) > kMaxBaseTurn;
  mb->setBaseWorldTransform(next);
  mb->setInterpolateBaseWorldTransform(next);
  if (teleport) base_at_last_step_ = next;
  RefreshRobotColliders();
}

Eigen::Isometry3d PhysicsWorldImpl::BasePose() const {
  return ToEigen(robot_.multibody->getBaseWorldTransform()) * robot_.X_Bbase_root;
}

Eigen::VectorXd PhysicsWorldImpl::JointPositions() const {
  Eigen::VectorXd q(static_cast<int>(robot_.actuated.size()));
  for (int i = 0; i < q.size(); ++i) q[i] = robot_.multibody->getJointPos(robot_.actuated[i].link);
  return q;
}

Eigen::VectorXd PhysicsWorldImpl::JointVelocities() const {
  Eigen::VectorXd v(static_cast<int>(robot_.actuated.size()));
  for (int i = 0; i < v.size(); ++i) v[i] = robot_.multibody->getJointVel(robot_.actuated[i].link);
  return v;
}

void PhysicsWorldImpl::SetJointState(const Eigen::VectorXd& q) {
  CELL_DEMAND(q.size() == static_cast<int>(robot_.actuated.size()));
  CELL_DEMAND(q.allFinite());
  btMultiBody* mb = robot_.multibody.get();
  for (int i = 0; i < q.size(); ++i) {
    mb->setJointPos(robot_.actuated[i].link, q[i]);
    mb->setJointVel(robot_.actuated[i].link, 0.0);
  }
  for (const MimicJoint& mimic : robot_.mimics) {
    mb->setJointPos(mimic.link, q[mimic.master]);
    mb->setJointVel(mimic.link, 0.0);
  }
  mb->wakeUp();
  RefreshRobotColliders();
}

void PhysicsWorldImpl::SetJointTorques(const Eigen::VectorXd& tau) {
  CELL_DEMAND(tau.size() == tau_.size());
  CELL_DEMAND(tau.allFinite());
  for (int i = 0; i < tau.size(); ++i) {
    const double effort = robot_.actuated[i].effort;
    tau_[i] = effort > 0.0 ? std::clamp(tau[i], -effort, effort) : tau[i];
  }
}

const std::vector<btTransform>& PhysicsWorldImpl::BodyPoses() const {
  if (body_poses_valid_) return body_poses_;
  const btMultiBody* mb = robot_.multibody.get();
  const int n = mb->getNumLinks();
  body_poses_.resize(static_cast<size_t>(n) + 1);
  body_poses_[0] = mb->getBaseWorldTransform();
  for (int k = 0; k < n; ++k) {
    const btTransform& parent = body_poses_[static_cast<size_t>(mb->getParent(k) + 1)];
    // getParentToLocalRot rotates parent-frame vectors into link k's frame; getRVector is the
    // parent COM -> link COM offset in link k's frame.
    const btMatrix3x3 R_W_k =
        parent.getBasis() * btMatrix3x3(mb->getParentToLocalRot(k)).transpose();
    body_poses_[static_cast<size_t>(k) + 1] =
        btTransform(R_W_k, parent.getOrigin() + R_W_k * mb->getRVector(k));
  }
  body_poses_valid_ = true;
  return body_poses_;
}

Eigen::Isometry3d PhysicsWorldImpl::LinkPose(const std::string& link) const {
  auto it = robot_.frames.find(link);
  CELL_DEMAND(it != robot_.frames.end());
  const btTransform& X_W_B = BodyPoses()[static_cast<size_t>(it->second.body + 1)];
  return ToEigen(X_W_B) * it->second.X_B_frame;
}

}  // namespace internal

absl::StatusOr<std::unique_ptr<PhysicsWorld>> PhysicsWorld::Create(
    const model::RobotModel& robot, const model::CellDescription& cell,
    const model::PartLibrary& parts, const PhysicsOptions& options) {
  if (!(options.time_step > 0.0) || !std::isfinite(options.time_step)) {
    return absl::InvalidArgumentError(
        absl::StrCat("PhysicsOptions.time_step must be positive, got ", options.time_step));
  }
  if (options.solver_iterations < 1) {
    return absl::InvalidArgumentError(absl::StrCat(
        "PhysicsOptions.solver_iterations must be at least 1, got ", options.solver_iterations));
  }
  if (!options.gravity_W.allFinite()) {
    return absl::InvalidArgumentError("PhysicsOptions.gravity_W must be finite");
  }
  auto world = std::make_unique<internal::PhysicsWorldImpl>(robot, cell, parts, options);
  CELL_RETURN_IF_ERROR(world->Init());
  return std::unique_ptr<PhysicsWorld>(std::move(world));
}

}  // namespace cell::sim
