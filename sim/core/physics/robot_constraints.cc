#include "sim/core/physics/robot_constraints.h"

#include "BulletDynamics/Featherstone/btMultiBodyLinkCollider.h"

namespace cell::sim::internal {

int MovingLinksIsland(const btMultiBody* mb) {
  for (int i = 0; i < mb->getNumLinks(); ++i) {
    const btMultiBodyLinkCollider* collider = mb->getLink(i).m_collider;
    if (collider != nullptr && !collider->isStaticOrKinematicObject()) {
      return collider->getIslandTag();
    }
  }
  return -1;
}

MimicConstraint::MimicConstraint(btMultiBody* mb, int mimic_link, int master_link)
    : btMultiBodyGearConstraint(mb, mimic_link, mb, master_link, btVector3(0, 0, 0),
                                btVector3(0, 0, 0), btMatrix3x3::getIdentity(),
                                btMatrix3x3::getIdentity()) {
  // Row: q̇_mimic + ratio · q̇_master = 0.
  setGearRatio(-1.0);
  setErp(0.2);
}

void JointLimit::createConstraintRows(btMultiBodyConstraintArray& rows,
                                      btMultiBodyJacobianData& data,
                                      const btContactSolverInfo& info) {
  if (m_numDofsFinalized != m_jacSizeBoth) finalizeMultiDof();
  const btScalar q = m_bodyA->getJointPos(m_linkA);
  // At this point of the step the velocity already includes this step's applied forces.
  const btScalar v = m_bodyA->getJointVel(m_linkA);
  const btScalar dt = info.m_timeStep;
  setPosition(0, q - m_lowerBound);
  setPosition(1, m_upperBound - q);
  const btMultibodyLink& link = m_bodyA->getLink(m_linkA);
  for (int row = 0; row < 2; ++row) {
    const btScalar gap = getPosition(row);         // > 0 inside the range
    const btScalar approach = row == 0 ? -v : v;   // speed toward this bound
    if (gap > 0 && gap > approach * dt) continue;  // cannot reach it in this step
    btMultiBodySolverConstraint& c = rows.expandNonInitializing();
    c.m_orgConstraint = this;
    c.m_orgDofIndex = row;
    c.m_multiBodyA = m_bodyA;
    c.m_multiBodyB = m_bodyB;
    const btVector3 zero(0, 0, 0);
    // rel_vel = speed away from the bound (row 0: q̇, row 1: -q̇).
    const btScalar rel_vel =
        fillMultiBodyConstraint(c, data, jacobianA(row), jacobianB(row), zero, zero, zero, zero, 0,
                                info, 0, m_maxAppliedImpulse);
    const btScalar direction = row == 0 ? 1 : -1;
    const btVector3 axis_W = direction * quatRotate(link.m_cachedWorldTransform.getRotation(),
                                                    link.m_jointType == btMultibodyLink::eRevolute
                                                        ? link.m_axes[0].m_topVec
                                                        : link.m_axes[0].m_bottomVec);
    if (link.m_jointType == btMultibodyLink::eRevolute) {
      c.m_contactNormal1.setZero();
      c.m_contactNormal2.setZero();
      c.m_relpos1CrossNormal = axis_W;
      c.m_relpos2CrossNormal = -axis_W;
    } else {
      c.m_contactNormal1 = axis_W;
      c.m_contactNormal2 = -axis_W;
      c.m_relpos1CrossNormal.setZero();
      c.m_relpos2CrossNormal.setZero();
    }
    // Inside: approach no faster than closes the gap. Beyond: move back at erp · depth / dt.
    const btScalar target = gap > 0 ? -gap / dt : -gap * info.m_erp / dt;
    c.m_rhs = (target - rel_vel) * c.m_jacDiagABInv;
    c.m_rhsPenetration = 0;
  }
}

}  // namespace cell::sim::internal
