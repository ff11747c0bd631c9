// Minimum enclosing balls (Welzl), surface areas and point-to-surface distances.
#include <algorithm>
#include <cmath>
#include <limits>
#include <random>

#include "services/motion/core/surface_elements.h"

namespace cell::motion::internal {
namespace {

Ball BallOf(const Eigen::Vector3d* s, int n);

Ball FarthestPairBall(const Eigen::Vector3d* s, int n) {
  Ball best;
  best.radius = -1;
  for (int i = 0; i < n; ++i) {
    for (int j = i + 1; j < n; ++j) {
      const double r = 0.5 * (s[i] - s[j]).norm();
      if (r > best.radius) best = {0.5 * (s[i] + s[j]), r};
    }
  }
  return best;
}

Ball BallOf(const Eigen::Vector3d* s, int n) {
  if (n == 0) return {Eigen::Vector3d::Zero(), -1.0};
  if (n == 1) return {s[0], 0.0};
  if (n == 2) return FarthestPairBall(s, 2);
  if (n == 3) {
    const Eigen::Vector3d a = s[1] - s[0], b = s[2] - s[0];
    const Eigen::Vector3d axb = a.cross(b);
    const double d = 2 * axb.squaredNorm();
    if (d < 1e-24 * std::max(1e-30, a.squaredNorm() * b.squaredNorm())) {
      return FarthestPairBall(s, 3);
    }
    const Eigen::Vector3d o = (a.squaredNorm() * b.cross(axb) + b.squaredNorm() * axb.cross(a)) / d;
    return {s[0] + o, o.norm()};
  }
  Eigen::Matrix3d A;
  Eigen::Vector3d rhs;
  for (int i = 0; i < 3; ++i) {
    const Eigen::Vector3d e = s[i + 1] - s[0];
    A.row(i) = 2 * e.transpose();
    rhs[i] = e.squaredNorm();
  }
  const double scale = A.cwiseAbs().maxCoeff();
  if (std::abs(A.determinant()) < 1e-12 * scale * scale * scale) {
    // Coplanar support: the smallest 3-point ball that holds the fourth point.
    Ball best{Eigen::Vector3d::Zero(), std::numeric_limits<double>::infinity()};
    for (int skip = 0; skip < 4; ++skip) {
      Eigen::Vector3d t[3];
      for (int i = 0, k = 0; i < 4; ++i) {
        if (i != skip) t[k++] = s[i];
      }
      const Ball b = BallOf(t, 3);
      const double far = (s[skip] - b.centre).norm();
      const double r = std::max(b.radius, far);
      if (r < best.radius) best = {b.centre, r};
    }
    return best;
  }
  const Eigen::Vector3d o = A.partialPivLu().solve(rhs);
  return {s[0] + o, o.norm()};
}

bool Contains(const Ball& b, const Eigen::Vector3d& p) {
  return b.radius >= 0 && (p - b.centre).squaredNorm() <= b.radius * b.radius * (1 + 1e-10) + 1e-18;
}

// Welzl's algorithm in its iterative-prefix form: the ball of points[0, n) with `support` on
// its boundary. Expected linear time for shuffled points.
Ball Welzl(const std::vector<Eigen::Vector3d>& points, int n, Eigen::Vector3d* support, int ns) {
  Ball b = BallOf(support, ns);
  if (ns == 4) return b;
  for (int i = 0; i < n; ++i) {
    if (!Contains(b, points[i])) {
      support[ns] = points[i];
      b = Welzl(points, i, support, ns + 1);
    }
  }
  return b;
}

}  // namespace

double SurfaceArea(const model::Shape& s, const model::TriangleMesh& mesh) {
  switch (s.type) {
    case model::ShapeType::kBox:
      return 2 * (s.size.x() * s.size.y() + s.size.y() * s.size.z() + s.size.z() * s.size.x());
    case model::ShapeType::kCylinder:
      return 2 * M_PI * s.radius * (s.radius + s.length);
    case model::ShapeType::kSphere:
      return 4 * M_PI * s.radius * s.radius;
    case model::ShapeType::kMesh: {
      double area = 0;
      for (const Eigen::Vector3i& t : mesh.triangles) {
        const Eigen::Vector3d a = mesh.vertices[t[0]].cast<double>();
        area += 0.5 * (mesh.vertices[t[1]].cast<double>() - a)
                          .cross(mesh.vertices[t[2]].cast<double>() - a)
                          .norm();
      }
      return area;
    }
  }
  return 0;
}

Eigen::Vector3d ClosestPointOnTriangle(const Eigen::Vector3d& p, const Eigen::Vector3d& a,
                                       const Eigen::Vector3d& b, const Eigen::Vector3d& c) {
  const Eigen::Vector3d ab = b - a, ac = c - a, ap = p - a;
  const double d1 = ab.dot(ap), d2 = ac.dot(ap);
  if (d1 <= 0 && d2 <= 0) return a;
  const Eigen::Vector3d bp = p - b;
  const double d3 = ab.dot(bp), d4 = ac.dot(bp);
  if (d3 >= 0 && d4 <= d3) return b;
  const double vc = d1 * d4 - d3 * d2;
  if (vc <= 0 && d1 >= 0 && d3 <= 0) return a + ab * (d1 / (d1 - d3));
  const Eigen::Vector3d cp = p - c;
  const double d5 = ab.dot(cp), d6 = ac.dot(cp);
  if (d6 >= 0 && d5 <= d6) return c;
  const double vb = d5 * d2 - d1 * d6;
  if (vb <= 0 && d2 >= 0 && d6 <= 0) return a + ac * (d2 / (d2 - d6));
  const double va = d3 * d6 - d5 * d4;
  if (va <= 0 && (d4 - d3) >= 0 && (d5 - d6) >= 0) {
    return b + (c - b) * ((d4 - d3) / ((d4 - d3) + (d5 - d6)));
  }
  const double denom = va + vb + vc;
  if (!(std::abs(denom) > 0)) return a;  // degenerate triangle
  return a + ab * (vb / denom) + ac * (vc / denom);
}

double DistanceToSurface(const model::PlacedShape& placed, const model::TriangleMesh& mesh,
                         const Eigen::Vector3d& p_body) {
  const model::Shape& s = placed.shape;
  const Eigen::Vector3d p = placed.X_parent_shape.inverse() * p_body;
  switch (s.type) {
    case model::ShapeType::kBox: {
      const Eigen::Vector3d q = p.cwiseAbs() - s.size / 2;
      if (q.maxCoeff() > 0) return q.cwiseMax(0.0).norm();
      return -q.maxCoeff();
    }
    case model::ShapeType::kCylinder: {
      const double qr = std::hypot(p.x(), p.y()) - s.radius;
      const double qz = std::abs(p.z()) - s.length / 2;
      if (qr > 0 || qz > 0) return std::hypot(std::max(qr, 0.0), std::max(qz, 0.0));
      return -std::max(qr, qz);
    }
    case model::ShapeType::kSphere:
      return std::abs(p.norm() - s.radius);
    case model::ShapeType::kMesh: {
      double best = std::numeric_limits<double>::infinity();
      for (const Eigen::Vector3i& t : mesh.triangles) {
        const Eigen::Vector3d c = ClosestPointOnTriangle(p, mesh.vertices[t[0]].cast<double>(),
                                                         mesh.vertices[t[1]].cast<double>(),
                                                         mesh.vertices[t[2]].cast<double>());
        best = std::min(best, (p - c).squaredNorm());
      }
      return std::sqrt(best);
    }
  }
  return std::numeric_limits<double>::infinity();
}

Ball MinimumBall(std::vector<Eigen::Vector3d> points, uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::shuffle(points.begin(), points.end(), rng);
  Eigen::Vector3d support[4];
  Ball b = Welzl(points, static_cast<int>(points.size()), support, 0);
  if (!b.centre.allFinite()) b.centre = points[0];
  double r2 = 0;
  for (const Eigen::Vector3d& p : points) r2 = std::max(r2, (p - b.centre).squaredNorm());
  b.radius = std::sqrt(r2);
  return b;
}

}  // namespace cell::motion::internal
