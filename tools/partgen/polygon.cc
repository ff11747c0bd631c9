#include "tools/partgen/polygon.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "absl/strings/str_cat.h"

namespace cell::partgen {
namespace {

double Cross(const Eigen::Vector2d& o, const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
  return (a.x() - o.x()) * (b.y() - o.y()) - (a.y() - o.y()) * (b.x() - o.x());
}

// Closed triangle test (points on an edge count as inside).
bool InTriangle(const Eigen::Vector2d& p, const Eigen::Vector2d& a, const Eigen::Vector2d& b,
                const Eigen::Vector2d& c) {
  const double eps = 1e-15;
  return Cross(a, b, p) >= -eps && Cross(b, c, p) >= -eps && Cross(c, a, p) >= -eps;
}

double MinAngle(const Eigen::Vector2d& a, const Eigen::Vector2d& b, const Eigen::Vector2d& c) {
  auto angle = [](const Eigen::Vector2d& p, const Eigen::Vector2d& q, const Eigen::Vector2d& r) {
    const Eigen::Vector2d u = (q - p).normalized(), v = (r - p).normalized();
    return std::acos(std::clamp(u.dot(v), -1.0, 1.0));
  };
  return std::min({angle(a, b, c), angle(b, c, a), angle(c, a, b)});
}

}  // namespace

Loop2 Circle(const Eigen::Vector2d& centre, double radius, int segments, double phase) {
  Loop2 out;
  for (int i = 0; i < segments; ++i) {
    const double a = phase + 2.0 * M_PI * i / segments;
    out.emplace_back(centre.x() + radius * std::cos(a), centre.y() + radius * std::sin(a));
  }
  return out;
}

Loop2 ConvexHull(std::vector<Eigen::Vector2d> p) {
  std::sort(p.begin(), p.end(), [](const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
    return a.x() < b.x() || (a.x() == b.x() && a.y() < b.y());
  });
  Loop2 hull(2 * p.size());
  size_t k = 0;
  for (size_t i = 0; i < p.size(); ++i) {
    while (k >= 2 && Cross(hull[k - 2], hull[k - 1], p[i]) <= 1e-14) --k;
    hull[k++] = p[i];
  }
  for (size_t i = p.size() - 1, t = k + 1; i > 0; --i) {
    while (k >= t && Cross(hull[k - 2], hull[k - 1], p[i - 1]) <= 1e-14) --k;
    hull[k++] = p[i - 1];
  }
  hull.resize(k - 1);
  return hull;
}

double SignedArea2(const Loop2& loop) {
  double a = 0;
  for (size_t i = 0; i < loop.size(); ++i) {
    const Eigen::Vector2d& p = loop[i];
    const Eigen::Vector2d& q = loop[(i + 1) % loop.size()];
    a += p.x() * q.y() - q.x() * p.y();
  }
  return a;
}

Loop2 Reversed(const Loop2& loop) { return Loop2(loop.rbegin(), loop.rend()); }

absl::StatusOr<std::vector<std::array<int, 3>>> TriangulateWithHoles(
    const Loop2& outer, const std::vector<Loop2>& holes) {
  if (outer.size() < 3 || SignedArea2(outer) <= 0) {
    return absl::InvalidArgumentError("outer loop must be counter-clockwise with >= 3 points");
  }
  std::vector<Eigen::Vector2d> pts(outer.begin(), outer.end());
  std::vector<int> poly(outer.size());
  for (size_t i = 0; i < outer.size(); ++i) poly[i] = static_cast<int>(i);
  // Holes, rightmost first, each bridged from its rightmost vertex to a visible outer vertex.
  struct Hole {
    int first;
    int size;
    int rightmost;
  };
  std::vector<Hole> hs;
  for (const Loop2& h : holes) {
    if (h.size() < 3 || SignedArea2(h) >= 0) {
      return absl::InvalidArgumentError("hole loops must be clockwise with >= 3 points");
    }
    Hole hole{static_cast<int>(pts.size()), static_cast<int>(h.size()), 0};
    for (size_t i = 0; i < h.size(); ++i) {
      if (h[i].x() > h[hole.rightmost].x()) hole.rightmost = static_cast<int>(i);
    }
    pts.insert(pts.end(), h.begin(), h.end());
    hs.push_back(hole);
  }
  std::sort(hs.begin(), hs.end(), [&](const Hole& a, const Hole& b) {
    return pts[a.first + a.rightmost].x() > pts[b.first + b.rightmost].x();
  });
  for (const Hole& h : hs) {
    const Eigen::Vector2d M = pts[h.first + h.rightmost];
    // Nearest edge crossing of the ray M + t (1, 0).
    double best_t = std::numeric_limits<double>::infinity();
    int best_edge = -1;
    for (size_t i = 0; i < poly.size(); ++i) {
      const Eigen::Vector2d& a = pts[poly[i]];
      const Eigen::Vector2d& b = pts[poly[(i + 1) % poly.size()]];
      if ((a.y() > M.y()) == (b.y() > M.y())) continue;
      const double x = a.x() + (M.y() - a.y()) * (b.x() - a.x()) / (b.y() - a.y());
      if (x > M.x() && x - M.x() < best_t) {
        best_t = x - M.x();
        best_edge = static_cast<int>(i);
      }
    }
    if (best_edge < 0) return absl::InvalidArgumentError("hole is not inside the outer loop");
    const int ia = best_edge, ib = (best_edge + 1) % static_cast<int>(poly.size());
    int bridge = pts[poly[ia]].x() > pts[poly[ib]].x() ? ia : ib;
    const Eigen::Vector2d I(M.x() + best_t, M.y());
    const Eigen::Vector2d P = pts[poly[bridge]];
    // A reflex vertex inside triangle (M, I, P) would block the view: take the one closest in
    // angle to the ray.
    double best_angle = std::numeric_limits<double>::infinity();
    for (size_t i = 0; i < poly.size(); ++i) {
      const Eigen::Vector2d& prev = pts[poly[(i + poly.size() - 1) % poly.size()]];
      const Eigen::Vector2d& cur = pts[poly[i]];
      const Eigen::Vector2d& next = pts[poly[(i + 1) % poly.size()]];
      if (Cross(prev, cur, next) > 0 || static_cast<int>(i) == bridge) continue;  // convex
      const bool inside = (I.y() >= P.y()) ? InTriangle(cur, M, P, I) : InTriangle(cur, M, I, P);
      if (!inside) continue;
      const Eigen::Vector2d d = cur - M;
      const double angle = std::atan2(std::abs(d.y()), d.x());
      if (angle < best_angle) {
        best_angle = angle;
        bridge = static_cast<int>(i);
      }
    }
    // Splice: ..., P, M, hole..., M, P, ...
    std::vector<int> spliced;
    for (int i = 0; i <= bridge; ++i) spliced.push_back(poly[i]);
    for (int k = 0; k <= h.size; ++k) spliced.push_back(h.first + (h.rightmost + k) % h.size);
    spliced.push_back(poly[bridge]);
    for (size_t i = bridge + 1; i < poly.size(); ++i) spliced.push_back(poly[i]);
    poly = std::move(spliced);
  }

  // Ear clipping, best (largest minimum angle) ear first.
  std::vector<std::array<int, 3>> tris;
  while (poly.size() > 3) {
    const size_t n = poly.size();
    int best = -1;
    double best_quality = -1;
    for (size_t i = 0; i < n; ++i) {
      const int ia = poly[(i + n - 1) % n], ib = poly[i], ic = poly[(i + 1) % n];
      const Eigen::Vector2d &a = pts[ia], &b = pts[ib], &c = pts[ic];
      if (Cross(a, b, c) <= 1e-18) continue;  // reflex or degenerate
      bool empty = true;
      for (size_t k = 0; k < n && empty; ++k) {
        const int ik = poly[k];
        if (ik == ia || ik == ib || ik == ic) continue;
        const Eigen::Vector2d& p = pts[ik];
        if (p == a || p == b || p == c) continue;  // bridge duplicates
        if (InTriangle(p, a, b, c)) empty = false;
      }
      if (!empty) continue;
      const double q = MinAngle(a, b, c);
      if (q > best_quality) {
        best_quality = q;
        best = static_cast<int>(i);
      }
    }
    if (best < 0) {
      return absl::InvalidArgumentError(
          absl::StrCat("ear clipping stuck with ", n, " vertices left (self-intersecting input?)"));
    }
    tris.push_back({poly[(best + n - 1) % n], poly[best], poly[(best + 1) % n]});
    poly.erase(poly.begin() + best);
  }
  tris.push_back({poly[0], poly[1], poly[2]});
  return tris;
}

}  // namespace cell::partgen
