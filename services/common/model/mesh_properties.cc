#include "services/common/model/mesh_properties.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <map>
#include <numeric>
#include <utility>

namespace cell::model {
namespace {

void Subexpressions(double w0, double w1, double w2, double& f1, double& f2, double& f3, double& g0,
                    double& g1, double& g2) {
  const double temp0 = w0 + w1;
  f1 = temp0 + w2;
  const double temp1 = w0 * w0;
  const double temp2 = temp1 + w1 * temp0;
  f2 = temp2 + w2 * f1;
  f3 = w0 * temp1 + w1 * temp2 + w2 * f2;
  g0 = f2 + w0 * (f1 + w0);
  g1 = f2 + w1 * (f1 + w1);
  g2 = f2 + w2 * (f1 + w2);
}

Eigen::Matrix3d PointMassShift(double mass, const Eigen::Vector3d& d) {
  return mass * (d.squaredNorm() * Eigen::Matrix3d::Identity() - d * d.transpose());
}

int Find(std::vector<int>& parent, int i) {
  while (parent[i] != i) {
    parent[i] = parent[parent[i]];
    i = parent[i];
  }
  return i;
}

}  // namespace

MassProperties ComputeMassProperties(const TriangleMesh& mesh, double density) {
  MassProperties out;
  if (mesh.vertices.empty() || mesh.triangles.empty()) return out;
  // Integrate about the bounding-box centre to keep the sums well conditioned.
  const BoundingBox box = ComputeBoundingBox(mesh);
  const Eigen::Vector3d o = 0.5 * (box.min + box.max);
  std::array<double, 10> intg{};
  for (const Eigen::Vector3i& t : mesh.triangles) {
    const Eigen::Vector3d p0 = mesh.vertices[t[0]].cast<double>() - o;
    const Eigen::Vector3d p1 = mesh.vertices[t[1]].cast<double>() - o;
    const Eigen::Vector3d p2 = mesh.vertices[t[2]].cast<double>() - o;
    const Eigen::Vector3d d = (p1 - p0).cross(p2 - p0);
    double f1x, f2x, f3x, g0x, g1x, g2x;
    double f1y, f2y, f3y, g0y, g1y, g2y;
    double f1z, f2z, f3z, g0z, g1z, g2z;
    Subexpressions(p0.x(), p1.x(), p2.x(), f1x, f2x, f3x, g0x, g1x, g2x);
    Subexpressions(p0.y(), p1.y(), p2.y(), f1y, f2y, f3y, g0y, g1y, g2y);
    Subexpressions(p0.z(), p1.z(), p2.z(), f1z, f2z, f3z, g0z, g1z, g2z);
    intg[0] += d.x() * f1x;
    intg[1] += d.x() * f2x;
    intg[2] += d.y() * f2y;
    intg[3] += d.z() * f2z;
    intg[4] += d.x() * f3x;
    intg[5] += d.y() * f3y;
    intg[6] += d.z() * f3z;
    intg[7] += d.x() * (p0.y() * g0x + p1.y() * g1x + p2.y() * g2x);
    intg[8] += d.y() * (p0.z() * g0y + p1.z() * g1y + p2.z() * g2y);
    intg[9] += d.z() * (p0.x() * g0z + p1.x() * g1z + p2.x() * g2z);
  }
  constexpr std::array<double, 10> kMult = {1.0 / 6,  1.0 / 24, 1.0 / 24,  1.0 / 24,  1.0 / 60,
                                            1.0 / 60, 1.0 / 60, 1.0 / 120, 1.0 / 120, 1.0 / 120};
  for (size_t i = 0; i < intg.size(); ++i) intg[i] *= kMult[i];
  const double volume = intg[0];
  out.volume = volume;
  out.mass = volume * density;
  if (volume == 0.0) return out;
  const Eigen::Vector3d c(intg[1] / volume, intg[2] / volume, intg[3] / volume);
  Eigen::Matrix3d I;
  I(0, 0) = intg[5] + intg[6] - volume * (c.y() * c.y() + c.z() * c.z());
  I(1, 1) = intg[4] + intg[6] - volume * (c.z() * c.z() + c.x() * c.x());
  I(2, 2) = intg[4] + intg[5] - volume * (c.x() * c.x() + c.y() * c.y());
  I(0, 1) = I(1, 0) = -(intg[7] - volume * c.x() * c.y());
  I(1, 2) = I(2, 1) = -(intg[8] - volume * c.y() * c.z());
  I(0, 2) = I(2, 0) = -(intg[9] - volume * c.z() * c.x());
  out.com = c + o;
  out.inertia_com = density * I;
  return out;
}

MassProperties PrimitiveMassProperties(const Shape& shape, double density) {
  MassProperties p;
  switch (shape.type) {
    case ShapeType::kBox: {
      const Eigen::Vector3d s = shape.size;
      p.volume = s.x() * s.y() * s.z();
      p.mass = density * p.volume;
      p.inertia_com.diagonal() << s.y() * s.y() + s.z() * s.z(), s.x() * s.x() + s.z() * s.z(),
          s.x() * s.x() + s.y() * s.y();
      p.inertia_com *= p.mass / 12.0;
      break;
    }
    case ShapeType::kCylinder: {
      const double r = shape.radius, l = shape.length;
      p.volume = M_PI * r * r * l;
      p.mass = density * p.volume;
      const double ixx = p.mass * (3.0 * r * r + l * l) / 12.0;
      p.inertia_com.diagonal() << ixx, ixx, 0.5 * p.mass * r * r;
      break;
    }
    case ShapeType::kSphere: {
      const double r = shape.radius;
      p.volume = 4.0 / 3.0 * M_PI * r * r * r;
      p.mass = density * p.volume;
      p.inertia_com = Eigen::Matrix3d::Identity() * 0.4 * p.mass * r * r;
      break;
    }
    case ShapeType::kMesh:
      break;
  }
  return p;
}

MassProperties CombinedMassProperties(const std::vector<PlacedShape>& shapes, double density) {
  MassProperties total;
  std::vector<MassProperties> parts;
  for (const PlacedShape& s : shapes) {
    MassProperties p = PrimitiveMassProperties(s.shape, density);
    const Eigen::Matrix3d R = s.X_parent_shape.linear();
    p.com = s.X_parent_shape * p.com;
    p.inertia_com = R * p.inertia_com * R.transpose();
    total.volume += p.volume;
    total.mass += p.mass;
    total.com += p.mass * p.com;
    parts.push_back(p);
  }
  if (total.mass <= 0.0) return total;
  total.com /= total.mass;
  for (const MassProperties& p : parts) {
    total.inertia_com += p.inertia_com + PointMassShift(p.mass, p.com - total.com);
  }
  return total;
}

MassProperties ScaledToMass(const MassProperties& p, double mass) {
  MassProperties out = p;
  if (p.mass > 0.0) out.inertia_com *= mass / p.mass;
  out.mass = mass;
  return out;
}

BoundingBox ComputeBoundingBox(const TriangleMesh& mesh) {
  BoundingBox box;
  if (mesh.vertices.empty()) return box;
  box.min = box.max = mesh.vertices.front().cast<double>();
  for (const Eigen::Vector3f& v : mesh.vertices) {
    box.min = box.min.cwiseMin(v.cast<double>());
    box.max = box.max.cwiseMax(v.cast<double>());
  }
  return box;
}

TriangleMesh WeldVertices(const TriangleMesh& mesh, double tolerance) {
  using Key = std::array<int64_t, 3>;
  std::map<Key, std::vector<int>> grid;
  TriangleMesh out;
  std::vector<int> remap(mesh.vertices.size(), -1);
  const double cell = std::max(tolerance, 1e-12) * 2.0;
  for (size_t i = 0; i < mesh.vertices.size(); ++i) {
    const Eigen::Vector3d p = mesh.vertices[i].cast<double>();
    const Key key = {static_cast<int64_t>(std::floor(p.x() / cell)),
                     static_cast<int64_t>(std::floor(p.y() / cell)),
                     static_cast<int64_t>(std::floor(p.z() / cell))};
    int found = -1;
    for (int dx = -1; dx <= 1 && found < 0; ++dx) {
      for (int dy = -1; dy <= 1 && found < 0; ++dy) {
        for (int dz = -1; dz <= 1 && found < 0; ++dz) {
          auto it = grid.find({key[0] + dx, key[1] + dy, key[2] + dz});
          if (it == grid.end()) continue;
          for (int j : it->second) {
            if ((out.vertices[j].cast<double>() - p).norm() <= tolerance) {
              found = j;
              break;
            }
          }
        }
      }
    }
    if (found < 0) {
      found = static_cast<int>(out.vertices.size());
      out.vertices.push_back(mesh.vertices[i]);
      grid[key].push_back(found);
    }
    remap[i] = found;
  }
  for (const Eigen::Vector3i& t : mesh.triangles) {
    const Eigen::Vector3i r(remap[t[0]], remap[t[1]], remap[t[2]]);
    if (r[0] == r[1] || r[1] == r[2] || r[0] == r[2]) continue;
    out.triangles.push_back(r);
  }
  return out;
}

TopologyReport CheckTopology(const TriangleMesh& mesh) {
  TopologyReport report;
  // Edge (a < b) -> (uses, directed a->b minus b->a).
  std::map<std::pair<int, int>, std::pair<int, int>> edges;
  std::vector<int> parent(mesh.vertices.size());
  std::iota(parent.begin(), parent.end(), 0);
  std::vector<bool> used(mesh.vertices.size(), false);
  for (const Eigen::Vector3i& t : mesh.triangles) {
    for (int k = 0; k < 3; ++k) {
      const int a = t[k], b = t[(k + 1) % 3];
      used[a] = true;
      auto& e = edges[{std::min(a, b), std::max(a, b)}];
      e.first += 1;
      e.second += a < b ? 1 : -1;
      parent[Find(parent, a)] = Find(parent, b);
    }
  }
  bool oriented = true;
  for (const auto& [edge, use] : edges) {
    if (use.first == 1) ++report.boundary_edges;
    if (use.first > 2) ++report.non_manifold_edges;
    if (use.first != 2 || use.second != 0) oriented = false;
  }
  int vertices = 0;
  for (size_t i = 0; i < used.size(); ++i) {
    if (!used[i]) continue;
    ++vertices;
    if (Find(parent, static_cast<int>(i)) == static_cast<int>(i)) ++report.components;
  }
  report.watertight =
      !mesh.triangles.empty() && report.boundary_edges == 0 && report.non_manifold_edges == 0;
  report.oriented = report.watertight && oriented;
  report.euler_characteristic =
      vertices - static_cast<int>(edges.size()) + static_cast<int>(mesh.triangles.size());
  return report;
}

std::optional<RayHit> CastRay(const TriangleMesh& mesh, const Eigen::Vector3d& origin,
                              const Eigen::Vector3d& direction, double max_t) {
  std::optional<RayHit> best;
  for (size_t i = 0; i < mesh.triangles.size(); ++i) {
    const Eigen::Vector3i& t = mesh.triangles[i];
    const Eigen::Vector3d v0 = mesh.vertices[t[0]].cast<double>();
    const Eigen::Vector3d e1 = mesh.vertices[t[1]].cast<double>() - v0;
    const Eigen::Vector3d e2 = mesh.vertices[t[2]].cast<double>() - v0;
    const Eigen::Vector3d p = direction.cross(e2);
    const double det = e1.dot(p);
    if (std::abs(det) < 1e-18) continue;
    const double inv = 1.0 / det;
    const Eigen::Vector3d s = origin - v0;
    const double u = s.dot(p) * inv;
    if (u < 0.0 || u > 1.0) continue;
    const Eigen::Vector3d q = s.cross(e1);
    const double v = direction.dot(q) * inv;
    if (v < 0.0 || u + v > 1.0) continue;
    const double dist = e2.dot(q) * inv;
    if (dist <= 1e-12 || dist > max_t) continue;
    if (best && best->t <= dist) continue;
    RayHit hit;
    hit.t = dist;
    hit.triangle = static_cast<int>(i);
    hit.point = origin + dist * direction;
    hit.normal = e1.cross(e2).normalized();
    best = hit;
  }
  return best;
}

}  // namespace cell::model
