#include "tools/partgen/grasp_check.h"

#include <cmath>

#include "services/common/model/mesh_properties.h"

namespace cell::partgen {

bool InsideMesh(const model::TriangleMesh& mesh, const Eigen::Vector3d& p) {
  const Eigen::Vector3d dir = Eigen::Vector3d(0.5372, 0.3111, 0.7841).normalized();
  int crossings = 0;
  Eigen::Vector3d origin = p;
  double travelled = 0;
  while (travelled < 10.0) {
    const auto hit = model::CastRay(mesh, origin, dir, 10.0);
    if (!hit) break;
    ++crossings;
    origin = hit->point + 1e-7 * dir;
    travelled += hit->t + 1e-7;
  }
  return crossings % 2 == 1;
}

GraspEvaluation EvaluateGrasp(const model::TriangleMesh& mesh, const Eigen::Vector3d& com_P,
                              const Eigen::Isometry3d& X_P_tcp, const GripperSpec& g) {
  GraspEvaluation e;
  const Eigen::Vector3d x = X_P_tcp.linear().col(0);
  const Eigen::Vector3d c = X_P_tcp.linear().col(1);  // closing direction
  const Eigen::Vector3d a = X_P_tcp.linear().col(2);  // approach
  const Eigen::Vector3d o = X_P_tcp.translation();
  const double cos_cone = std::cos(std::atan(g.friction));
  const int nu = 5, ns = 8;
  int samples = 0, good = 0;
  double cos_sum = 0, width_sum = 0;
  for (int i = 0; i < nu; ++i) {
    for (int k = 0; k < ns; ++k) {
      const double u = -g.pad_half_width + 2 * g.pad_half_width * (i + 0.5) / nu;
      const double s = g.pad_tip - g.pad_length * (k + 0.5) / ns;
      const Eigen::Vector3d p = o + u * x + s * a;
      const Eigen::Vector3d left = p + g.open_half * c, right = p - g.open_half * c;
      ++samples;
      if (InsideMesh(mesh, left) || InsideMesh(mesh, right)) {
        e.reason = "a jaw starts inside the part";
        return e;
      }
      const auto hl = model::CastRay(mesh, left, -c, 2 * g.open_half);
      const auto hr = model::CastRay(mesh, right, c, 2 * g.open_half);
      if (!hl || !hr) continue;
      const double width = (hl->point - hr->point).dot(c);
      if (width <= 0) continue;
      // Outward normals face the jaws: +c at the left contact, -c at the right one.
      const double cl = hl->normal.dot(c), cr = -hr->normal.dot(c);
      if (cl >= cos_cone && cr >= cos_cone) {
        ++good;
        cos_sum += 0.5 * (cl + cr);
        width_sum += width;
      }
    }
  }
  if (good == 0) {
    e.reason = "no antipodal contact";
    return e;
  }
  e.antipodal = static_cast<double>(good) / samples;
  e.width = width_sum / good;
  if (e.width > g.max_width) {
    e.reason = "wider than the gripper";
    return e;
  }
  const Eigen::Vector3d axis_point = o;
  const Eigen::Vector3d r = com_P - axis_point;
  const double d_com = (r - r.dot(c) * c).norm();
  e.quality = e.antipodal * (cos_sum / good) * std::max(0.0, 1.0 - d_com / 0.1);
  e.valid = e.quality > 0;
  if (!e.valid) e.reason = "centre of mass too far from the grasp";
  return e;
}

}  // namespace cell::partgen
