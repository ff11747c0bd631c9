// CheckSlip (slip.h): the load on the grasp against the pads' linear and torsional friction.
#include "services/grasp/core/slip.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "Eigen/Geometry"
#include "absl/strings/str_format.h"

namespace cell::grasp {
namespace {

double Ratio(double load, double limit) {
  if (limit > 0) return load / limit;
  return load > 0 ? std::numeric_limits<double>::infinity() : 0.0;
}

// The larger of the two load ratios (unclamped, unlike the margin).
double LoadRatio(const SlipResult& r) {
  return std::max(Ratio(r.torque, r.torque_limit), Ratio(r.force, r.force_limit));
}

}  // namespace

SlipResult CheckSlip(const SlipInput& in) {
  SlipResult out;
  const double norm = in.closing_axis_B.norm();
  const Eigen::Vector3d u =
      norm > 1e-12 ? Eigen::Vector3d(in.closing_axis_B / norm) : Eigen::Vector3d::UnitY();
  const Eigen::Vector3d g(0, 0, -kGravity);
  const Eigen::Vector3d r = in.p_B_com - in.p_B_contact_mid;
  const double m = std::max(0.0, in.mass);
  const double a = std::max(0.0, in.transfer_acceleration);
  out.torque = m * (std::abs(r.cross(g).dot(u)) + a * u.cross(r).norm());
  out.force = m * ((g - g.dot(u) * u).norm() + a);
  const double mu = std::max(0.0, in.friction);
  const double f = std::max(0.0, in.grip_force);
  out.torque_limit = 2.0 * (2.0 / 3.0) * mu * f * std::max(0.0, in.patch_radius);
  out.force_limit = 2.0 * mu * f;
  const double torque_ratio = Ratio(out.torque, out.torque_limit);
  const double force_ratio = Ratio(out.force, out.force_limit);
  const double worst = std::max(torque_ratio, force_ratio);
  out.margin = std::clamp(1.0 - worst, 0.0, 1.0);
  if (worst > 1.0) {
    out.rejection = Rejection::kSlipTorque;
    out.detail =
        torque_ratio >= force_ratio
            ? absl::StrFormat("slip torque %.2f N·m > %.2f N·m", out.torque, out.torque_limit)
            : absl::StrFormat("slip force %.1f N > %.1f N", out.force, out.force_limit);
  }
  return out;
}

SlipResult CheckSlipCarried(const SlipInput& at_grasp, const Eigen::Matrix3d& R_B_T_grasp,
                            const std::optional<Eigen::Matrix3d>& R_B_T_carry, int samples) {
  SlipResult worst = CheckSlip(at_grasp);
  if (!R_B_T_carry.has_value() || samples < 2) return worst;
  const Eigen::Quaterniond q0(R_B_T_grasp);
  const Eigen::Quaterniond q1(*R_B_T_carry);
  const Eigen::Vector3d r = at_grasp.p_B_com - at_grasp.p_B_contact_mid;
  for (int k = 1; k < samples; ++k) {
    const double t = static_cast<double>(k) / (samples - 1);
    // The hand's turn from the grasp's orientation; part and jaws turn with it.
    const Eigen::Matrix3d turn = (q0.slerp(t, q1) * q0.inverse()).toRotationMatrix();
    SlipInput s = at_grasp;
    s.p_B_com = at_grasp.p_B_contact_mid + turn * r;
    s.closing_axis_B = turn * at_grasp.closing_axis_B;
    SlipResult here = CheckSlip(s);
    if (LoadRatio(here) > LoadRatio(worst)) {
      if (!here.detail.empty()) {
        here.detail += absl::StrFormat(" with the hand turned %.0f° towards the carry posture",
                                       Eigen::AngleAxisd(turn).angle() * 180.0 / M_PI);
      }
      worst = here;
    }
  }
  return worst;
}

}  // namespace cell::grasp
