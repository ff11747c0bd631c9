// MeshRaycaster (contact.h): an AABB hierarchy over the part mesh, ray casts and oriented-box
// overlap queries.
#include <algorithm>
#include <array>
#include <cmath>
#include <numeric>

#include "services/grasp/core/contact.h"

namespace cell::grasp {
namespace {

constexpr int kLeafSize = 4;

struct Triangle {
  Eigen::Vector3d v0, e1, e2;  // v1 = v0 + e1, v2 = v0 + e2
  Eigen::Vector3d n;           // outward unit normal (CCW winding)
};

struct Node {
  Eigen::Vector3d lo, hi;
  int first = 0;  // leaf: first triangle; inner: index of the right child (left is next)
  int count = 0;  // > 0 for a leaf
};

// Slab test: the parameter interval of the ray inside the box intersected with [0, t_max].
bool RayBox(const Node& node, const Eigen::Vector3d& o, const Eigen::Vector3d& inv, double t_max) {
  double t0 = 0.0, t1 = t_max;
  for (int k = 0; k < 3; ++k) {
    double a = (node.lo[k] - o[k]) * inv[k];
    double b = (node.hi[k] - o[k]) * inv[k];
    if (a > b) std::swap(a, b);
    t0 = std::max(t0, a);
    t1 = std::min(t1, b);
    if (t0 > t1) return false;
  }
  return true;
}

// Separating-axis test of a triangle (vertices in the box frame) against the centred box of
// half extents h (Akenine-Möller 2001).
bool TriangleBox(const std::array<Eigen::Vector3d, 3>& v, const Eigen::Vector3d& h) {
  for (int k = 0; k < 3; ++k) {
    const double lo = std::min({v[0][k], v[1][k], v[2][k]});
    const double hi = std::max({v[0][k], v[1][k], v[2][k]});
    if (lo > h[k] || hi < -h[k]) return false;
  }
  const std::array<Eigen::Vector3d, 3> e = {v[1] - v[0], v[2] - v[1], v[0] - v[2]};
  auto separated = [&](const Eigen::Vector3d& axis) {
    if (axis.squaredNorm() < 1e-24) return false;
    const double p0 = axis.dot(v[0]), p1 = axis.dot(v[1]), p2 = axis.dot(v[2]);
    const double r = h.dot(axis.cwiseAbs());
    return std::min({p0, p1, p2}) > r || std::max({p0, p1, p2}) < -r;
  };
  if (separated(e[0].cross(e[1]))) return false;
  for (int i = 0; i < 3; ++i) {
    for (int k = 0; k < 3; ++k) {
      if (separated(Eigen::Vector3d::Unit(k).cross(e[i]))) return false;
    }
  }
  return true;
}

}  // namespace

struct MeshRaycaster::Impl {
  model::TriangleMesh mesh;
  std::vector<Triangle> tris;  // in hierarchy order
  std::vector<Node> nodes;

  void Build(std::vector<int>& order, const std::vector<Triangle>& all,
             const std::vector<Eigen::Vector3d>& centroids, int begin, int end) {
    const int index = static_cast<int>(nodes.size());
    nodes.emplace_back();
    Eigen::AlignedBox3d box, cbox;
    for (int i = begin; i < end; ++i) {
      const Triangle& t = all[order[i]];
      box.extend(t.v0);
      box.extend(t.v0 + t.e1);
      box.extend(t.v0 + t.e2);
      cbox.extend(centroids[order[i]]);
    }
    nodes[index].lo = box.min();
    nodes[index].hi = box.max();
    if (end - begin <= kLeafSize) {
      nodes[index].first = begin;
      nodes[index].count = end - begin;
      return;
    }
    int axis = 0;
    cbox.sizes().maxCoeff(&axis);
    const int mid = begin + (end - begin) / 2;
    std::nth_element(order.begin() + begin, order.begin() + mid, order.begin() + end,
                     [&](int a, int b) {
                       const double ca = centroids[a][axis], cb = centroids[b][axis];
                       return ca < cb || (ca == cb && a < b);
                     });
    Build(order, all, centroids, begin, mid);
    nodes[index].first = static_cast<int>(nodes.size());
    Build(order, all, centroids, mid, end);
  }
};

MeshRaycaster::MeshRaycaster(const model::TriangleMesh& mesh) : impl_(std::make_unique<Impl>()) {
  impl_->mesh = mesh;
  std::vector<Triangle> all;
  std::vector<Eigen::Vector3d> centroids;
  const int nv = static_cast<int>(mesh.vertices.size());
  for (const Eigen::Vector3i& f : mesh.triangles) {
    if (f.minCoeff() < 0 || f.maxCoeff() >= nv) continue;
    const Eigen::Vector3d a = mesh.vertices[f[0]].cast<double>();
    const Eigen::Vector3d b = mesh.vertices[f[1]].cast<double>();
    const Eigen::Vector3d c = mesh.vertices[f[2]].cast<double>();
    const Eigen::Vector3d cross = (b - a).cross(c - a);
    const double norm = cross.norm();
    if (!(norm > 1e-18)) continue;
    all.push_back({a, b - a, c - a, cross / norm});
    centroids.push_back((a + b + c) / 3.0);
  }
  std::vector<int> order(all.size());
  std::iota(order.begin(), order.end(), 0);
  if (!all.empty()) impl_->Build(order, all, centroids, 0, static_cast<int>(all.size()));
  impl_->tris.reserve(all.size());
  for (int i : order) impl_->tris.push_back(all[i]);
}

MeshRaycaster::~MeshRaycaster() = default;
MeshRaycaster::MeshRaycaster(MeshRaycaster&&) noexcept = default;
MeshRaycaster& MeshRaycaster::operator=(MeshRaycaster&&) noexcept = default;

const model::TriangleMesh& MeshRaycaster::mesh() const { return impl_->mesh; }
int MeshRaycaster::triangle_count() const { return static_cast<int>(impl_->tris.size()); }

MeshRaycaster::Hit MeshRaycaster::Cast(const Eigen::Vector3d& origin, const Eigen::Vector3d& dir,
                                       double t_max) const {
  Hit hit;
  if (impl_->nodes.empty() || !(t_max > 0)) return hit;
  Eigen::Vector3d inv;
  for (int k = 0; k < 3; ++k) {
    const double d = std::abs(dir[k]) < 1e-30 ? std::copysign(1e-30, dir[k]) : dir[k];
    inv[k] = 1.0 / d;
  }
  double best = t_max;
  double best_facing = 2.0;  // n·dir of the best hit: ties go to the most front-facing
  int best_tri = -1;
  std::array<int, 64> stack;
  int top = 0;
  stack[top++] = 0;
  while (top > 0) {
    const Node& node = impl_->nodes[stack[--top]];
    if (!RayBox(node, origin, inv, best + 1e-12)) continue;
    if (node.count == 0) {
      stack[top++] = node.first;
      stack[top++] = static_cast<int>(&node - impl_->nodes.data()) + 1;
      continue;
    }
    for (int i = node.first; i < node.first + node.count; ++i) {
      const Triangle& tri = impl_->tris[i];
      // Möller–Trumbore, two-sided, edges inclusive so that no ray slips between triangles.
      const Eigen::Vector3d pvec = dir.cross(tri.e2);
      const double det = tri.e1.dot(pvec);
      if (std::abs(det) < 1e-300) continue;
      const double inv_det = 1.0 / det;
      const Eigen::Vector3d tvec = origin - tri.v0;
      const double u = tvec.dot(pvec) * inv_det;
      if (u < -1e-12 || u > 1.0 + 1e-12) continue;
      const Eigen::Vector3d qvec = tvec.cross(tri.e1);
      const double v = dir.dot(qvec) * inv_det;
      if (v < -1e-12 || u + v > 1.0 + 1e-12) continue;
      const double t = tri.e2.dot(qvec) * inv_det;
      if (!(t > 0.0) || t > best + 1e-12) continue;
      const double facing = tri.n.dot(dir);
      if (t < best - 1e-12 || facing < best_facing) {
        best = std::min(best, t);
        best_facing = facing;
        best_tri = i;
      }
    }
  }
  if (best_tri < 0) return hit;
  hit.hit = true;
  hit.t = best;
  hit.p = origin + best * dir;
  hit.n = impl_->tris[best_tri].n;
  return hit;
}

bool MeshRaycaster::Intersects(const Eigen::Isometry3d& X_M_box,
                               const Eigen::Vector3d& size) const {
  if (impl_->nodes.empty()) return false;
  const Eigen::Vector3d h = 0.5 * size;
  const Eigen::Matrix3d R = X_M_box.linear();
  const Eigen::Vector3d c = X_M_box.translation();
  const Eigen::Vector3d extent = R.cwiseAbs() * h;  // the box's AABB in M
  const Eigen::Isometry3d X_box_M = X_M_box.inverse();
  std::array<int, 64> stack;
  int top = 0;
  stack[top++] = 0;
  while (top > 0) {
    const int index = stack[--top];
    const Node& node = impl_->nodes[index];
    if ((node.lo - (c + extent)).maxCoeff() > 0 || ((c - extent) - node.hi).maxCoeff() > 0) {
      continue;
    }
    if (node.count == 0) {
      stack[top++] = node.first;
      stack[top++] = index + 1;
      continue;
    }
    for (int i = node.first; i < node.first + node.count; ++i) {
      const Triangle& tri = impl_->tris[i];
      const std::array<Eigen::Vector3d, 3> v = {X_box_M * tri.v0, X_box_M * (tri.v0 + tri.e1),
                                                X_box_M * (tri.v0 + tri.e2)};
      if (TriangleBox(v, h)) return true;
    }
  }
  // No surface crosses the box: it is entirely inside or entirely outside the part.
  const Hit hit = Cast(c, R.col(2), 1e9);
  return hit.hit && hit.n.dot(R.col(2)) > 0;
}

}  // namespace cell::grasp
