// AnalyzeContacts (contact.h): the pads' rays against the part mesh.
#include "services/grasp/core/contact.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

#include "absl/strings/str_format.h"
#include "services/grasp/core/geometry_internal.h"

namespace cell::grasp {
namespace {

// The open finger's rays start this far outside the stroke, so that a surface exactly at the
// full opening is still met from outside.
constexpr double kStartOutside = 1e-4;
// How far a ray is followed to tell whether it started inside the part, m.
constexpr double kInsideProbe = 10.0;
// Hits closer than this to the stopping plane are the same contact (ties of a flat face).
constexpr double kTie = 1e-6;

struct PadHit {
  double x = 0.0, z = 0.0;  // ray position on the pad, in T
  double y = 0.0;           // contact along T y
  double travel = 0.0;      // distance the finger moved
  bool inside = false;      // the surface was met from inside the part
  Eigen::Vector3d p, n;     // in P
};

struct Pad {
  bool touched = false;
  bool inside = false;
  Contact contact;
  double patch_radius = 0.0;
};

// Casts one pad's rays; `side` +1 for the left finger (at +y, closing along -y), -1 right.
Pad CastPad(const MeshRaycaster& part, const Gripper& g, const Eigen::Isometry3d& X_P_T,
            const ContactOptions& o, double side) {
  const int nx = std::max(1, o.rays_x), nz = std::max(1, o.rays_z);
  const double y0 = side * (0.5 * g.width_max + kStartOutside);
  const double travel_max = g.width_max + 2.0 * kStartOutside;
  const Eigen::Vector3d dir_P = X_P_T.linear() * Eigen::Vector3d(0, -side, 0);
  std::vector<PadHit> hits;
  hits.reserve(static_cast<size_t>(nx * nz));
  for (int i = 0; i < nx; ++i) {
    const double x = nx == 1 ? 0.0 : g.pad_width * (static_cast<double>(i) / (nx - 1) - 0.5);
    for (int j = 0; j < nz; ++j) {
      const double z = g.pad_center_z +
                       (nz == 1 ? 0.0 : g.pad_length * (static_cast<double>(j) / (nz - 1) - 0.5));
      const Eigen::Vector3d origin_P = X_P_T * Eigen::Vector3d(x, y0, z);
      // Cast on beyond the stroke: a ray that starts inside the part leaves it somewhere.
      const MeshRaycaster::Hit h = part.Cast(origin_P, dir_P, kInsideProbe);
      if (!h.hit) continue;
      const bool inside = h.n.dot(dir_P) > 0;
      if (!inside && h.t > travel_max) continue;  // met only beyond the other finger
      hits.push_back({x, z, y0 - side * h.t, h.t, inside, h.p, h.n});
    }
  }
  Pad pad;
  if (hits.empty()) return pad;
  pad.touched = true;
  double stop = std::numeric_limits<double>::infinity();
  for (const PadHit& h : hits) stop = std::min(stop, h.travel);
  // A ray whose first surface is seen from inside starts inside the part: the open finger is
  // in it.
  for (const PadHit& h : hits) pad.inside = pad.inside || h.inside;
  if (pad.inside) return pad;
  // The patch: hits near the stopping plane; the contact the tie nearest its centre.
  double x_lo = 1e9, x_hi = -1e9, z_lo = 1e9, z_hi = -1e9;
  for (const PadHit& h : hits) {
    if (h.travel > stop + o.patch_tolerance) continue;
    x_lo = std::min(x_lo, h.x);
    x_hi = std::max(x_hi, h.x);
    z_lo = std::min(z_lo, h.z);
    z_hi = std::max(z_hi, h.z);
  }
  const double xc = 0.5 * (x_lo + x_hi), zc = 0.5 * (z_lo + z_hi);
  double best = std::numeric_limits<double>::infinity();
  for (const PadHit& h : hits) {
    if (h.travel > stop + kTie) continue;
    const double d = std::hypot(h.x - xc, h.z - zc);
    if (d < best) {
      best = d;
      pad.contact = {h.p, h.n};
    }
  }
  pad.patch_radius = internal::EquivalentPatchRadius(0.5 * (x_hi - x_lo), 0.5 * (z_hi - z_lo));
  return pad;
}

}  // namespace

ContactResult AnalyzeContacts(const MeshRaycaster& part, const Gripper& g,
                              const Eigen::Isometry3d& X_P_T, const ContactOptions& o) {
  ContactResult r;
  const Pad left = CastPad(part, g, X_P_T, o, +1.0);
  const Pad right = CastPad(part, g, X_P_T, o, -1.0);
  r.rejection = Rejection::kWidthOutOfStroke;
  if (!left.touched || !right.touched) {
    r.detail = absl::StrFormat("no contact: the %s pad meets nothing",
                               !left.touched && !right.touched ? "left and the right"
                               : !left.touched                 ? "left"
                                                               : "right");
    return r;
  }
  if (left.inside || right.inside) {
    r.detail = absl::StrFormat(
        "the part is wider than the stroke %.4f m there: the %s pad starts inside it", g.width_max,
        left.inside ? "left" : "right");
    return r;
  }
  r.found = true;
  r.left = left.contact;
  r.right = right.contact;
  const Eigen::Matrix3d R_P_T = X_P_T.linear();
  const Eigen::Vector3d y_P = R_P_T.col(1);
  const Eigen::Isometry3d X_T_P = X_P_T.inverse();
  r.width = (X_T_P * r.left.p).y() - (X_T_P * r.right.p).y();
  r.patch_radius = 0.5 * (left.patch_radius + right.patch_radius);
  const double cos_left = std::clamp(r.left.n.dot(y_P), -1.0, 1.0);
  const double cos_right = std::clamp(-r.right.n.dot(y_P), -1.0, 1.0);
  r.antipodality = std::clamp(std::min(cos_left, cos_right), 0.0, 1.0);
  const double mu = g.friction_coefficient > 0 ? g.friction_coefficient : o.friction_coefficient;
  const double cone = std::atan(std::max(0.0, mu));
  const double worst = std::acos(std::min(cos_left, cos_right));
  r.friction_margin = cone > 0 ? std::clamp(1.0 - worst / cone, 0.0, 1.0) : 0.0;
  if (r.width < g.width_min - 1e-9 || r.width > g.width_max + 1e-9) {
    r.detail = absl::StrFormat("width at contact %.4f m outside the stroke [%.4f, %.4f] m", r.width,
                               g.width_min, g.width_max);
    return r;
  }
  // The jaws close together (one drive, the right finger mimics the left): contacts off their
  // centre mean the first jaw pushes the part, or the arm, by the offset before the second
  // one touches.
  const double offset = CentreOffset(r, X_P_T);
  if (std::abs(offset) > o.max_centre_offset) {
    r.rejection = Rejection::kCollisionTarget;
    r.detail = absl::StrFormat(
        "contacts %.1f mm off the jaws' centre (limit %.1f mm): the first jaw would push the part",
        std::abs(offset) * 1e3, o.max_centre_offset * 1e3);
    return r;
  }
  if (worst > cone) {
    r.rejection = Rejection::kFrictionCone;
    r.detail = absl::StrFormat(
        "contact normal %.1f deg from the closing axis, outside the friction cone %.1f deg "
        "(mu %.2f)",
        worst * 180.0 / M_PI, cone * 180.0 / M_PI, mu);
    return r;
  }
  r.rejection = Rejection::kNone;
  return r;
}

double CentreOffset(const ContactResult& c, const Eigen::Isometry3d& X_P_T) {
  const Eigen::Isometry3d X_T_P = X_P_T.inverse();
  return 0.5 * ((X_T_P * c.left.p).y() + (X_T_P * c.right.p).y());
}

}  // namespace cell::grasp
