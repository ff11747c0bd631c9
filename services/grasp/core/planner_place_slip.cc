// The planner's slip inputs (shared by the pick's check, planner_checks.cc) and
// GraspPlanner::PlanPlacement's slip check: a grasp that holds the part in the bin and on the
// carry may not hold it turned to the place pose. At the fixture the hand points the part's
// seat side down and the weight's lever about the closing axis changes with it, so the part
// turns in the jaws on the way to the pre-place (the cycle lost parts there). The same model
// as the pick's check (slip.h), at the place pose's orientation.
#include <algorithm>

#include "absl/strings/str_cat.h"
#include "services/grasp/core/contact.h"
#include "services/grasp/core/planner_internal.h"
#include "services/grasp/core/slip.h"

namespace cell::grasp::internal {

double FrictionFor(const PreparedPart& part, const Gripper& gripper) {
  return gripper.friction_coefficient > 0 ? gripper.friction_coefficient : part.friction;
}

SlipInput HoldSlipInput(const GraspPlannerConfig& config, const PreparedPart& part,
                        const Gripper& gripper, const Eigen::Isometry3d& X_B_P,
                        const Eigen::Vector3d& p_B_contact_mid,
                        const Eigen::Vector3d& closing_axis_B, double grip_force,
                        double patch_radius) {
  SlipInput s;
  s.mass = part.type->mass;
  s.p_B_com = X_B_P * part.type->p_P_com;
  s.p_B_contact_mid = p_B_contact_mid;
  s.closing_axis_B = closing_axis_B;
  s.grip_force = grip_force / std::max(1.0, config.slip_safety_factor);
  s.friction = FrictionFor(part, gripper);
  s.patch_radius = patch_radius;
  return s;
}

std::optional<SlipResult> SlipAtPlace(const Model& m, const PreparedPart& part,
                                      const Gripper& gripper, const PlacementRequestIn& request,
                                      const PlacementOut& out) {
  if (part.mesh == nullptr || part.type == nullptr) return std::nullopt;
  ContactOptions options = m.config.model_sampling.contact;
  options.friction_coefficient = FrictionFor(part, gripper);
  const ContactResult contact =
      AnalyzeContacts(*part.mesh, gripper, request.X_T_P.inverse(), options);
  if (!contact.found) return std::nullopt;  // the geometry says nothing the check could use
  const SlipInput s = HoldSlipInput(
      m.config, part, gripper, out.X_B_P, out.X_B_P * (0.5 * (contact.left.p + contact.right.p)),
      out.X_B_T_place.linear().col(1), std::min(gripper.force_max, m.config.grip_force),
      contact.patch_radius);
  // Turned from the hand's orientation now (when the caller knows it) to the place pose's.
  std::optional<Eigen::Matrix3d> R_B_T_hold;
  if (request.X_B_T_hold.has_value()) R_B_T_hold = request.X_B_T_hold->linear();
  return CheckSlipCarried(s, out.X_B_T_place.linear(), R_B_T_hold);
}

}  // namespace cell::grasp::internal
