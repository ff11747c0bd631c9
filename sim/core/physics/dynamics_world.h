#pragma once
// Internal: Bullet's multibody world with islands built from contacts.
//
// Bullet unites two bodies into one simulation island as soon as their (enlarged) broadphase
// boxes overlap, and an island sleeps only when all of it is still. The robot never sleeps, so
// a part in the bin merely near an arm link (a few centimetres) kept the whole settled bin
// awake. Here bodies are united only by contact points (closer than kIslandContactDistance):
// a settled bin sleeps next to the robot, and anything that touches it still wakes it in the
// same step (the touching contact unites them before the island's state is decided).
// Thread safety: not thread-safe.

#include "BulletCollision/CollisionDispatch/btSimulationIslandManager.h"
#include "BulletDynamics/Featherstone/btMultiBodyConstraintSolver.h"
#include "BulletDynamics/Featherstone/btMultiBodyDynamicsWorld.h"

namespace cell::sim::internal {

inline constexpr double kIslandContactDistance = 0.005;  // m

class ContactIslandManager final : public btSimulationIslandManager {
 public:
  void updateActivationState(btCollisionWorld* world, btDispatcher* dispatcher) override;
};

class CellDynamicsWorld final : public btMultiBodyDynamicsWorld {
 public:
  CellDynamicsWorld(btDispatcher* dispatcher, btBroadphaseInterface* broadphase,
                    btMultiBodyConstraintSolver* solver, btCollisionConfiguration* config);
};

}  // namespace cell::sim::internal
