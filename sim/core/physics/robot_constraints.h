#pragma once
// Internal: the robot's multibody constraints. Bullet files a multibody constraint under the
// island of the base collider; our base is kinematic (no island), so these file themselves
// under the island of the moving links (Bullet unites all of them into one) and get solved.
// Thread safety: not thread-safe.

#include "BulletDynamics/Featherstone/btMultiBody.h"
#include "BulletDynamics/Featherstone/btMultiBodyGearConstraint.h"
#include "BulletDynamics/Featherstone/btMultiBodyJointLimitConstraint.h"

namespace cell::sim::internal {

/// Island tag of the first moving link collider of `mb`, -1 if it has none.
int MovingLinksIsland(const btMultiBody* mb);

/// Keeps a mimic joint equal to its master: q̇_mimic = q̇_master, drift corrected by erp.
class MimicConstraint final : public btMultiBodyGearConstraint {
 public:
  MimicConstraint(btMultiBody* mb, int mimic_link, int master_link);
  int getIslandIdA() const override { return MovingLinksIsland(m_bodyA); }
  int getIslandIdB() const override { return MovingLinksIsland(m_bodyB); }
};

/// A joint's position limits as unilateral velocity rows. Unlike Bullet's limit (which acts
/// only once the limit is crossed, so a fast joint overshoots, and whose deep violations are
/// left to a split-impulse pass multibody limits do not get), a row is created as soon as the
/// joint can reach a bound within the step, lets it close the gap exactly, and pushes a
/// violation back with the solver's erp.
class JointLimit final : public btMultiBodyJointLimitConstraint {
 public:
  JointLimit(btMultiBody* mb, int link, double lower, double upper)
      : btMultiBodyJointLimitConstraint(mb, link, lower, upper) {}
  int getIslandIdA() const override { return MovingLinksIsland(m_bodyA); }
  int getIslandIdB() const override { return MovingLinksIsland(m_bodyB); }
  void createConstraintRows(btMultiBodyConstraintArray& rows, btMultiBodyJacobianData& data,
                            const btContactSolverInfo& info) override;
};

}  // namespace cell::sim::internal
