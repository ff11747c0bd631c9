// RollAboutClosingAxis (sampling.h): a model grasp's approach turned about its closing axis.
#include <cmath>
#include <vector>

#include "services/grasp/core/sampling.h"

namespace cell::grasp {

Eigen::Isometry3d RolledPose(const Eigen::Isometry3d& X_P_T, const Eigen::Vector3d& pivot_T,
                             double angle) {
  return X_P_T * Eigen::Translation3d(pivot_T) *
         Eigen::AngleAxisd(angle, Eigen::Vector3d::UnitY()) * Eigen::Translation3d(-pivot_T);
}

std::vector<RolledGrasp> RollAboutClosingAxis(const MeshRaycaster& part, const Gripper& gripper,
                                              const ModelGrasp& grasp, int steps,
                                              const ContactOptions& contact,
                                              double min_antipodality) {
  std::vector<RolledGrasp> out;
  if (steps < 2 || !grasp.contact.found) return out;
  // The contact midpoint in T: the turn keeps it (and both contact points) where they are.
  const Eigen::Vector3d mid_P = 0.5 * (grasp.contact.left.p + grasp.contact.right.p);
  const Eigen::Vector3d pivot_T = grasp.X_P_T.inverse() * mid_P;
  for (int k = 1; k < steps; ++k) {
    double angle = 2.0 * M_PI * k / steps;
    if (angle > M_PI) angle -= 2.0 * M_PI;
    RolledGrasp r;
    r.angle = angle;
    r.X_P_T = RolledPose(grasp.X_P_T, pivot_T, angle);
    if (!GripperClearOfPart(part, gripper, r.X_P_T)) continue;
    r.contact = AnalyzeContacts(part, gripper, r.X_P_T, contact);
    if (r.contact.rejection != Rejection::kNone || !r.contact.found ||
        r.contact.antipodality < min_antipodality) {
      continue;
    }
    out.push_back(std::move(r));
  }
  return out;
}

}  // namespace cell::grasp
