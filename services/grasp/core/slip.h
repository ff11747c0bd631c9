#pragma once
// Will the part stay in the hand: the weight's torque about the grasp (closing) axis against
// the torsional friction the two pads hold, and the weight against the pads' linear friction.
//
// The model (quasi-static, rigid part, Coulomb friction, uniform pad pressure):
//  - A parallel gripper squeezes with F per jaw along the closing axis u. Each pad can hold a
//    tangential force up to μ F and a torque about u up to μ F · mean(r) over its patch, which
//    is (2/3) μ F R for the disc-equivalent patch radius R (contact.h): together
//    force_limit = 2 μ F and torque_limit = 2 · (2/3) μ F R. A point or line contact has a
//    small R, so a parallel gripper holds little torque about its closing axis.
//  - The load is the weight plus the transfer's inertial force: gravity g along -z of B acts
//    at the centre of mass, r = p_com - p_contact_mid. Its torque about u is
//    m |(r × g)·u| (zero when the COM is on the axis, or straight below or above it: the part
//    hangs like a pendulum); the transfer acceleration a may point anywhere, so it adds its
//    worst case m a |u × r|. torque = m (|(r × g)·u| + a |u × r|).
//  - The force the friction must hold is the load's part across the axis (along u the pads
//    hold by their normal force): force = m (|g - (g·u) u| + a).
//  - The two ratios are checked separately (not the coupled limit surface, Howe & Cutkosky
//    1996, which is somewhat stricter when both are large); margin = 1 - max(ratio).
// Thread safety: a pure function.
#include <optional>

#include "services/grasp/core/grasp_types.h"

namespace cell::grasp {

struct SlipInput {
  double mass = 0.0;                                          ///< kg
  Eigen::Vector3d p_B_com = Eigen::Vector3d::Zero();          ///< centre of mass in B
  Eigen::Vector3d p_B_contact_mid = Eigen::Vector3d::Zero();  ///< midpoint of the contacts
  Eigen::Vector3d closing_axis_B = Eigen::Vector3d::UnitY();  ///< unit, in B
  double grip_force = 0.0;                                    ///< N per jaw
  double friction = 0.45;                                     ///< Coulomb coefficient
  double patch_radius = 0.0;                                  ///< m (ContactResult.patch_radius)
  /// Extra acceleration the grip must hold besides gravity during transfer, m/s² (config).
  double transfer_acceleration = 2.0;
};

struct SlipResult {
  double torque = 0.0;                     ///< N·m, weight (plus transfer) about the closing axis
  double torque_limit = 0.0;               ///< N·m, torsional friction of both pads
  double force = 0.0;                      ///< N, load along the pads
  double force_limit = 0.0;                ///< N, 2 μ F
  double margin = 0.0;                     ///< [0, 1]: 1 - max(torque/limit, force/limit), clamped
  Rejection rejection = Rejection::kNone;  ///< SLIP_TORQUE when either exceeds its limit
  std::string detail;                      ///< "slip torque 1.9 N·m > 1.2 N·m"
};

/// Gravity and, in the worst direction, the transfer acceleration against the pads' friction
/// (model above). A zero limit with a non-zero load is a ratio of infinity (SLIP_TORQUE).
/// detail names the failing ratio: "slip torque 1.90 N·m > 1.20 N·m" or
/// "slip force 30.1 N > 21.6 N".
SlipResult CheckSlip(const SlipInput& in);

/// CheckSlip over the carry: the part held as at the grasp (hand orientation R_B_T_grasp) and
/// turned with the hand towards the carry posture's orientation R_B_T_carry (the transfer's
/// goal): gravity keeps pointing down while the lever and the closing axis turn, so a grasp that
/// hangs its weight straight below the jaws at the grasp may twist in them once carried.
/// `samples` orientations along the rotation from the grasp's to the carry's (both ends
/// included); the worst one is returned, its detail saying how far the hand had turned. Without
/// a carry orientation: CheckSlip(at_grasp).
SlipResult CheckSlipCarried(const SlipInput& at_grasp, const Eigen::Matrix3d& R_B_T_grasp,
                            const std::optional<Eigen::Matrix3d>& R_B_T_carry, int samples = 5);

constexpr double kGravity = 9.81;  ///< m/s², along -z of B

}  // namespace cell::grasp
