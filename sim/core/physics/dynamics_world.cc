#include "sim/core/physics/dynamics_world.h"

#include <new>

namespace cell::sim::internal {

void ContactIslandManager::updateActivationState(btCollisionWorld* world,
                                                 btDispatcher* dispatcher) {
  // As Bullet's: every moving object gets an index into the union-find...
  int index = 0;
  btCollisionObjectArray& objects = world->getCollisionObjectArray();
  for (int i = 0; i < objects.size(); ++i) {
    btCollisionObject* object = objects[i];
    if (!object->isStaticOrKinematicObject()) object->setIslandTag(index++);
    object->setCompanionId(-1);
    object->setHitFraction(1.0);
  }
  initUnionFind(index);
  // ... but objects are united by contact points, not by overlapping broadphase boxes.
  for (int m = 0; m < dispatcher->getNumManifolds(); ++m) {
    const btPersistentManifold* manifold = dispatcher->getManifoldByIndexInternal(m);
    const btCollisionObject* a = manifold->getBody0();
    const btCollisionObject* b = manifold->getBody1();
    if (!a->mergesSimulationIslands() || !b->mergesSimulationIslands()) continue;
    for (int p = 0; p < manifold->getNumContacts(); ++p) {
      if (manifold->getContactPoint(p).getDistance() <= kIslandContactDistance) {
        getUnionFind().unite(a->getIslandTag(), b->getIslandTag());
        break;
      }
    }
  }
}

CellDynamicsWorld::CellDynamicsWorld(btDispatcher* dispatcher, btBroadphaseInterface* broadphase,
                                     btMultiBodyConstraintSolver* solver,
                                     btCollisionConfiguration* config)
    : btMultiBodyDynamicsWorld(dispatcher, broadphase, solver, config) {
  // btDiscreteDynamicsWorld owns its island manager (m_ownsIslandManager) and frees it with
  // btAlignedFree through the virtual destructor; replace it the same way it was made.
  m_islandManager->~btSimulationIslandManager();
  btAlignedFree(m_islandManager);
  void* memory = btAlignedAlloc(sizeof(ContactIslandManager), 16);
  m_islandManager = new (memory) ContactIslandManager();
}

}  // namespace cell::sim::internal
