// Surface elements of shapes (two levels), the body's triangles and inner points.
#include "services/motion/core/surface_elements.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace cell::motion::internal {
namespace {

int Cuts(double length, double size) {
  return std::max(1, static_cast<int>(std::ceil(length / size - 1e-9)));
}

// Halves the longest edge until every edge is at most `size` (keeps the winding).
template <typename Emit>
void Bisect(const Eigen::Vector3d& a, const Eigen::Vector3d& b, const Eigen::Vector3d& c,
            double size, int depth, const Emit& emit) {
  const double ab = (b - a).squaredNorm(), bc = (c - b).squaredNorm(), ca = (a - c).squaredNorm();
  const double longest = std::max({ab, bc, ca});
  if (longest <= size * size || depth >= 30) {
    emit(a, b, c);
  } else if (longest == ab) {
    const Eigen::Vector3d m = (a + b) / 2;
    Bisect(a, m, c, size, depth + 1, emit);
    Bisect(m, b, c, size, depth + 1, emit);
  } else if (longest == bc) {
    const Eigen::Vector3d m = (b + c) / 2;
    Bisect(a, b, m, size, depth + 1, emit);
    Bisect(a, m, c, size, depth + 1, emit);
  } else {
    const Eigen::Vector3d m = (c + a) / 2;
    Bisect(a, b, m, size, depth + 1, emit);
    Bisect(m, b, c, size, depth + 1, emit);
  }
}

struct Sink {
  int shape;
  double coarse_size, fine_size;
  SurfaceElements* coarse;
  SurfaceElements* fine;
};

void AddTriangle(const Eigen::Vector3d& a, const Eigen::Vector3d& b, const Eigen::Vector3d& c,
                 const Sink& s) {
  const Eigen::Vector3d cross = (b - a).cross(c - a);
  const Eigen::Vector3d n = cross.norm() > 0 ? Eigen::Vector3d(cross.normalized()) : cross;
  Bisect(a, b, c, s.coarse_size, 0,
         [&](const Eigen::Vector3d& p, const Eigen::Vector3d& q, const Eigen::Vector3d& r) {
           const Eigen::Vector3d pts[3] = {p, q, r};
           s.coarse->Add(pts, 3, n, 0.5 * (q - p).cross(r - p).norm(), s.shape, -1);
           const int parent = s.coarse->size() - 1;
           Bisect(
               p, q, r, s.fine_size, 0,
               [&](const Eigen::Vector3d& x, const Eigen::Vector3d& y, const Eigen::Vector3d& z) {
                 const Eigen::Vector3d f[3] = {x, y, z};
                 s.fine->Add(f, 3, n, 0.5 * (y - x).cross(z - x).norm(), s.shape, parent);
               });
         });
}

// Rectangle o + [0, 1] u + [0, 1] v (body frame), outward normal n.
void AddRect(const Eigen::Vector3d& o, const Eigen::Vector3d& u, const Eigen::Vector3d& v,
             const Eigen::Vector3d& n, const Sink& s) {
  const int cu = Cuts(u.norm(), s.coarse_size), cv = Cuts(v.norm(), s.coarse_size);
  const Eigen::Vector3d du = u / cu, dv = v / cv;
  const int fu = Cuts(du.norm(), s.fine_size), fv = Cuts(dv.norm(), s.fine_size);
  for (int i = 0; i < cu; ++i) {
    for (int j = 0; j < cv; ++j) {
      const Eigen::Vector3d c0 = o + i * du + j * dv;
      const Eigen::Vector3d pts[4] = {c0, c0 + du, c0 + dv, c0 + du + dv};
      s.coarse->Add(pts, 4, n, du.norm() * dv.norm(), s.shape, -1);
      const int parent = s.coarse->size() - 1;
      const Eigen::Vector3d eu = du / fu, ev = dv / fv;
      for (int a = 0; a < fu; ++a) {
        for (int b = 0; b < fv; ++b) {
          const Eigen::Vector3d f0 = c0 + a * eu + b * ev;
          const Eigen::Vector3d f[4] = {f0, f0 + eu, f0 + ev, f0 + eu + ev};
          s.fine->Add(f, 4, n, eu.norm() * ev.norm(), s.shape, parent);
        }
      }
    }
  }
}

Eigen::Vector3d Polar(double rho, double t, double z) {
  return Eigen::Vector3d(rho * std::cos(t), rho * std::sin(t), z);
}

// Wall patch between angles t0..t1 and heights z0..z1: the arc lies in the triangle of its
// chord and the tangents' intersection at r / cos(dt / 2) on the bisector.
void WallPatch(double r, double t0, double t1, double z0, double z1, const Eigen::Isometry3d& X,
               Eigen::Vector3d* p) {
  const double tm = (t0 + t1) / 2, apex = r / std::cos((t1 - t0) / 2);
  p[0] = X * Polar(r, t0, z0);
  p[1] = X * Polar(r, t1, z0);
  p[2] = X * Polar(apex, tm, z0);
  p[3] = X * Polar(r, t0, z1);
  p[4] = X * Polar(r, t1, z1);
  p[5] = X * Polar(apex, tm, z1);
}

// Cap patch r0..r1, t0..t1 at height z: the outer arc lies in its tangent triangle.
void CapPatch(double r0, double r1, double t0, double t1, double z, const Eigen::Isometry3d& X,
              Eigen::Vector3d* p) {
  p[0] = X * Polar(r0, t0, z);
  p[1] = X * Polar(r0, t1, z);
  p[2] = X * Polar(r1, t0, z);
  p[3] = X * Polar(r1, t1, z);
  p[4] = X * Polar(r1 / std::cos((t1 - t0) / 2), (t0 + t1) / 2, z);
}

void AddCylinder(double r, double length, const Eigen::Isometry3d& X, const Sink& s) {
  const int nt = std::max(12, Cuts(2 * M_PI * r, s.coarse_size));
  const double dt = 2 * M_PI / nt, hz = length / 2;
  const int nz = Cuts(length, s.coarse_size), nr = Cuts(r, s.coarse_size);
  Eigen::Vector3d p[6];
  for (int i = 0; i < nt; ++i) {
    const double t0 = i * dt;
    const Eigen::Vector3d radial = X.linear() * Polar(1, t0 + dt / 2, 0);
    const int ft = Cuts(r * dt, s.fine_size);
    for (int j = 0; j < nz; ++j) {
      const double z0 = -hz + length * j / nz, dz = length / nz;
      WallPatch(r, t0, t0 + dt, z0, z0 + dz, X, p);
      s.coarse->Add(p, 6, radial, r * dt * dz, s.shape, -1);
      const int parent = s.coarse->size() - 1;
      const int fz = Cuts(dz, s.fine_size);
      for (int a = 0; a < ft; ++a) {
        for (int b = 0; b < fz; ++b) {
          const double u0 = t0 + dt * a / ft, w0 = z0 + dz * b / fz;
          WallPatch(r, u0, u0 + dt / ft, w0, w0 + dz / fz, X, p);
          s.fine->Add(p, 6, X.linear() * Polar(1, u0 + dt / ft / 2, 0), r * dt / ft * dz / fz,
                      s.shape, parent);
        }
      }
    }
    for (int k = 0; k < nr; ++k) {
      const double r0 = r * k / nr, r1 = r * (k + 1) / nr;
      for (double z : {-hz, hz}) {
        const Eigen::Vector3d n = X.linear() * Eigen::Vector3d(0, 0, z > 0 ? 1 : -1);
        CapPatch(r0, r1, t0, t0 + dt, z, X, p);
        s.coarse->Add(p, 5, n, 0.5 * (r1 * r1 - r0 * r0) * dt, s.shape, -1);
        const int parent = s.coarse->size() - 1;
        const int fr = Cuts(r1 - r0, s.fine_size), fa = Cuts(r1 * dt, s.fine_size);
        for (int a = 0; a < fr; ++a) {
          const double q0 = r0 + (r1 - r0) * a / fr, q1 = r0 + (r1 - r0) * (a + 1) / fr;
          for (int b = 0; b < fa; ++b) {
            const double u0 = t0 + dt * b / fa;
            CapPatch(q0, q1, u0, u0 + dt / fa, z, X, p);
            s.fine->Add(p, 5, n, 0.5 * (q1 * q1 - q0 * q0) * dt / fa, s.shape, parent);
          }
        }
      }
    }
  }
}

}  // namespace

void SurfaceElements::Add(const Eigen::Vector3d* points, int n, const Eigen::Vector3d& outward,
                          double element_area, int shape_index, int parent_index) {
  Eigen::Vector3d c = Eigen::Vector3d::Zero();
  for (int i = 0; i < n; ++i) {
    hull.push_back(points[i]);
    c += points[i];
  }
  begin.push_back(static_cast<int>(hull.size()));
  centroid.push_back(c / n);
  normal.push_back(outward);
  area.push_back(element_area);
  shape.push_back(shape_index);
  parent.push_back(parent_index);
}

void AppendElements(const model::PlacedShape& placed, const model::TriangleMesh& mesh,
                    int shape_index, double coarse_size, double fine_size, SurfaceElements* coarse,
                    SurfaceElements* fine) {
  const model::Shape& shape = placed.shape;
  const Eigen::Isometry3d& X = placed.X_parent_shape;
  const Sink sink{shape_index, coarse_size, fine_size, coarse, fine};
  switch (shape.type) {
    case model::ShapeType::kBox: {
      const Eigen::Vector3d h = shape.size / 2;
      for (int k = 0; k < 3; ++k) {
        const int a = (k + 1) % 3, b = (k + 2) % 3;
        for (double side : {-1.0, 1.0}) {
          Eigen::Vector3d o = -h;
          o[k] = side * h[k];
          const Eigen::Vector3d u = 2 * h[a] * Eigen::Vector3d::Unit(a);
          const Eigen::Vector3d v = 2 * h[b] * Eigen::Vector3d::Unit(b);
          AddRect(X * o, X.linear() * u, X.linear() * v,
                  X.linear() * (side * Eigen::Vector3d::Unit(k)), sink);
        }
      }
      return;
    }
    case model::ShapeType::kCylinder:
      AddCylinder(shape.radius, shape.length, X, sink);
      return;
    case model::ShapeType::kSphere:
      return;
    case model::ShapeType::kMesh:
      for (const Eigen::Vector3i& t : mesh.triangles) {
        AddTriangle(X * mesh.vertices[t[0]].cast<double>(), X * mesh.vertices[t[1]].cast<double>(),
                    X * mesh.vertices[t[2]].cast<double>(), sink);
      }
      return;
  }
}

void AppendTriangles(const model::PlacedShape& placed, const model::TriangleMesh& mesh,
                     std::vector<Triangle>* out) {
  model::TriangleMesh tessellated;
  const model::TriangleMesh* m = &mesh;
  if (placed.shape.type != model::ShapeType::kMesh) {
    absl::StatusOr<model::TriangleMesh> t = model::Tessellate(placed.shape, 24);
    if (!t.ok()) return;
    tessellated = std::move(*t);
    m = &tessellated;
  }
  for (const Eigen::Vector3i& t : m->triangles) {
    out->push_back({placed.X_parent_shape * m->vertices[t[0]].cast<double>(),
                    placed.X_parent_shape * m->vertices[t[1]].cast<double>(),
                    placed.X_parent_shape * m->vertices[t[2]].cast<double>()});
  }
}

std::vector<Eigen::Vector3d> InnerPoints(const SurfaceElements& e,
                                         const std::vector<Triangle>& triangles) {
  // Depth of the body behind each element along its inward normal (0: the ray leaves nowhere).
  std::vector<double> depth(e.size(), 0.0);
  for (int i = 0; i < e.size(); ++i) {
    const Eigen::Vector3d o = e.centroid[i], d = -e.normal[i];
    double exit = std::numeric_limits<double>::infinity();
    double any = exit;
    for (const Triangle& t : triangles) {
      // Möller–Trumbore.
      const Eigen::Vector3d e1 = t[1] - t[0], e2 = t[2] - t[0];
      const Eigen::Vector3d p = d.cross(e2);
      const double det = e1.dot(p);
      if (std::abs(det) < 1e-18) continue;
      const Eigen::Vector3d s = o - t[0];
      const double u = s.dot(p) / det;
      if (u < 0 || u > 1) continue;
      const Eigen::Vector3d q = s.cross(e1);
      const double v = d.dot(q) / det;
      if (v < 0 || u + v > 1) continue;
      const double hit = e2.dot(q) / det;
      if (hit <= 1e-4) continue;
      // Leaving the body: the triangle faces along the ray (outward winding).
      if (e1.cross(e2).dot(d) > 0) exit = std::min(exit, hit);
      any = std::min(any, hit);
    }
    const double t = std::isfinite(exit) ? exit : any;
    depth[i] = std::isfinite(t) ? t / 2 : 0.0;
  }
  // Half the body's typical thickness: the area-weighted median of the half depths. Elements
  // looking down a long body (the end caps of a tube) go no deeper than that, so they join
  // the ring nearest them instead of the tube's middle.
  std::vector<int> order(e.size());
  for (int i = 0; i < e.size(); ++i) order[i] = i;
  std::sort(order.begin(), order.end(), [&](int a, int b) { return depth[a] < depth[b]; });
  double total = 0, run = 0, median = 0;
  for (double a : e.area) total += a;
  for (int i : order) {
    run += e.area[i];
    median = depth[i];
    if (run >= total / 2) break;
  }
  std::vector<Eigen::Vector3d> out(e.size());
  for (int i = 0; i < e.size(); ++i) {
    out[i] = e.centroid[i] - e.normal[i] * std::min(depth[i], median);
  }
  return out;
}

}  // namespace cell::motion::internal
