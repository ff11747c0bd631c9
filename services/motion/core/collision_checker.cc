// CollisionChecker's culled exact check (IsFree and its padded and sphere-only variants).
// Construction is in collision_checker_build.cc, MinClearance in collision_clearance.cc.
#include "services/motion/core/collision_checker.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "services/common/core/status_macros.h"

namespace cell::motion {
namespace {

using internal::CheckBody;
using internal::CheckPrim;
using internal::Collide;
using internal::Penetration;
using internal::PrimKind;
using internal::SignedDistance;

// Per-thread scratch: body poses and bounding-sphere centres, sphere and patch centres and
// patch boxes in the base frame (each computed when first needed in a check).
struct Scratch {
  std::vector<Eigen::Isometry3d> X_body;
  std::vector<Eigen::Vector3d> centre;
  std::vector<char> body_ready, sphere_ready, box_ready;
  std::vector<double> sx, sy, sz, px, py, pz;
  std::vector<Eigen::Matrix3d> box_R;
  std::vector<Eigen::Vector3d> box_c;
  std::vector<int> hits, patch_hits, near_a, near_b;

  void Prepare(int bodies, size_t spheres, size_t patches) {
    X_body.resize(bodies);
    centre.resize(bodies);
    body_ready.assign(bodies, 0);
    sphere_ready.assign(spheres, 0);
    box_ready.assign(patches, 0);
    if (sx.size() < spheres) {
      sx.resize(spheres);
      sy.resize(spheres);
      sz.resize(spheres);
    }
    if (px.size() < patches) {
      px.resize(patches);
      py.resize(patches);
      pz.resize(patches);
      box_R.resize(patches);
      box_c.resize(patches);
    }
    const size_t most = std::max(spheres, patches);
    if (hits.size() < most) {
      hits.resize(most);
      patch_hits.resize(most);
      near_a.resize(most);
      near_b.resize(most);
    }
  }
};

// Centres [begin, end) moved by X into (ox, oy, oz).
void Transform(const Eigen::Isometry3d& X, const std::vector<double>& x,
               const std::vector<double>& y, const std::vector<double>& z, int begin, int end,
               std::vector<double>* ox, std::vector<double>* oy, std::vector<double>* oz) {
  const Eigen::Matrix3d& R = X.linear();
  const Eigen::Vector3d& t = X.translation();
  for (int k = begin; k < end; ++k) {
    (*ox)[k] = R(0, 0) * x[k] + R(0, 1) * y[k] + R(0, 2) * z[k] + t[0];
    (*oy)[k] = R(1, 0) * x[k] + R(1, 1) * y[k] + R(1, 2) * z[k] + t[1];
    (*oz)[k] = R(2, 0) * x[k] + R(2, 1) * y[k] + R(2, 2) * z[k] + t[2];
  }
}

inline bool Overlap(double ax, double ay, double az, double ar, double bx, double by, double bz,
                    double br) {
  const double dx = ax - bx, dy = ay - by, dz = az - bz, r = ar + br;
  return dx * dx + dy * dy + dz * dz <= r * r;
}

Scratch& ThreadScratch() {
  thread_local Scratch scratch;
  return scratch;
}

bool HasShape(uint64_t mask, int i) { return (mask >> std::min(i, 63)) & 1; }

// Writes the spheres of [begin, end) that come within `pad` of the primitive to `hits`;
// returns their count.
template <PrimKind kKind>
int SphereHits(const CheckPrim& p, const double* wx, const double* wy, const double* wz,
               const double* r, int begin, int end, double pad, int* hits) {
  int n = 0;
  const Eigen::Matrix3d& R = p.R_base_cull;
  for (int k = begin; k < end; ++k) {
    const double dx = wx[k] - p.p_base_cull[0], dy = wy[k] - p.p_base_cull[1],
                 dz = wz[k] - p.p_base_cull[2];
    const double reach = r[k] + pad;
    double d2;
    if constexpr (kKind == PrimKind::kSphere) {
      const double d = std::sqrt(dx * dx + dy * dy + dz * dz) - p.half[0];
      d2 = d > 0 ? d * d : 0.0;
    } else {
      const double lx = R(0, 0) * dx + R(1, 0) * dy + R(2, 0) * dz;
      const double ly = R(0, 1) * dx + R(1, 1) * dy + R(2, 1) * dz;
      const double lz = R(0, 2) * dx + R(1, 2) * dy + R(2, 2) * dz;
      if constexpr (kKind == PrimKind::kBox) {
        const double qx = std::max(std::abs(lx) - p.half[0], 0.0);
        const double qy = std::max(std::abs(ly) - p.half[1], 0.0);
        const double qz = std::max(std::abs(lz) - p.half[2], 0.0);
        d2 = qx * qx + qy * qy + qz * qz;
      } else {
        const double qr = std::max(std::sqrt(lx * lx + ly * ly) - p.half[0], 0.0);
        const double qz = std::max(std::abs(lz) - p.half[2], 0.0);
        d2 = qr * qr + qz * qz;
      }
    }
    hits[n] = k;
    n += d2 <= reach * reach;
  }
  return n;
}

int Hits(const CheckPrim& p, const double* x, const double* y, const double* z, const double* r,
         int begin, int end, double pad, int* hits) {
  switch (p.kind) {
    case PrimKind::kBox:
      return SphereHits<PrimKind::kBox>(p, x, y, z, r, begin, end, pad, hits);
    case PrimKind::kCylinder:
      return SphereHits<PrimKind::kCylinder>(p, x, y, z, r, begin, end, pad, hits);
    case PrimKind::kSphere:
      return SphereHits<PrimKind::kSphere>(p, x, y, z, r, begin, end, pad, hits);
  }
  return 0;
}

}  // namespace

bool CollisionChecker::Check(const std::vector<Eigen::Isometry3d>& X, Mode mode,
                             Contact* contact) const {
  CELL_DEMAND(static_cast<int>(X.size()) == model_->num_links());
  const double pad = mode == Mode::kExact ? 0.0 : padding_;
  const int nb = static_cast<int>(bodies_.size());
  Scratch& s = ThreadScratch();
  s.Prepare(nb, sr_.size(), pr_.size());
  for (int b = 0; b < nb; ++b) {
    const CheckBody& body = bodies_[b];
    s.X_body[b] = body.offset ? X[body.link] * body.X_link_body : X[body.link];
    s.centre[b] = s.X_body[b] * body.geometry->bound_centre;
  }
  // Lazily: a body's spheres, a sphere's patches, a patch's box, in the base frame.
  auto spheres = [&](int b) {
    if (s.body_ready[b]) return;
    s.body_ready[b] = 1;
    Transform(s.X_body[b], sx_, sy_, sz_, bodies_[b].sphere_begin, bodies_[b].sphere_end, &s.sx,
              &s.sy, &s.sz);
  };
  auto patches = [&](int b, int k) {
    if (s.sphere_ready[k]) return;
    s.sphere_ready[k] = 1;
    Transform(s.X_body[b], px_, py_, pz_, first_patch_[k], end_patch_[k], &s.px, &s.py, &s.pz);
  };
  auto box = [&](int b, int k) {
    if (s.box_ready[k]) return;
    s.box_ready[k] = 1;
    s.box_R[k] = s.X_body[b].linear() * box_axes_[k];
    s.box_c[k] = s.X_body[b] * box_centre_[k];
  };
  // A patch box wholly inside a solid primitive: its surface, hence the body, is in contact.
  auto box_inside = [&](int q, const CheckPrim& p) {
    if (p.mesh) return false;
    const Eigen::Matrix3d R = p.R_base_cull.transpose() * s.box_R[q];
    const Eigen::Vector3d c = p.R_base_cull.transpose() * (s.box_c[q] - p.p_base_cull);
    if (p.kind == PrimKind::kBox) {
      return ((c.cwiseAbs() + R.cwiseAbs() * box_half_[q]).array() <= (p.half.array() + pad - 1e-9))
          .all();
    }
    for (int corner = 0; corner < 8; ++corner) {
      const Eigen::Vector3d sign((corner & 1) ? 1 : -1, (corner & 2) ? 1 : -1,
                                 (corner & 4) ? 1 : -1);
      const Eigen::Vector3d v = c + R * sign.cwiseProduct(box_half_[q]);
      const double r = p.half[0] + pad - 1e-9;
      if (p.kind == PrimKind::kSphere
              ? v.squaredNorm() > r * r
              : (v.head<2>().squaredNorm() > r * r || std::abs(v.z()) > p.half[2] + pad - 1e-9)) {
        return false;
      }
    }
    return true;
  };
  // Shapes of body b whose patches come within `pad` of primitive p (sphere, then box);
  // *certain when a patch box lies inside p.
  auto near_prim = [&](int b, const CheckPrim& p, bool* certain) {
    spheres(b);
    const int n = Hits(p, s.sx.data(), s.sy.data(), s.sz.data(), sr_.data(),
                       bodies_[b].sphere_begin, bodies_[b].sphere_end, pad, s.hits.data());
    uint64_t mask = 0;
    for (int h = 0; h < n; ++h) {
      const int k = s.hits[h];
      patches(b, k);
      const int m = Hits(p, s.px.data(), s.py.data(), s.pz.data(), pr_.data(), first_patch_[k],
                         end_patch_[k], pad, s.patch_hits.data());
      for (int j = 0; j < m; ++j) {
        const int q = s.patch_hits[j];
        if ((mask | pmask_[q]) == mask) continue;
        box(b, q);
        bool overlap;
        if (p.kind == PrimKind::kSphere) {
          const Eigen::Vector3d l = s.box_R[q].transpose() * (p.p_base_cull - s.box_c[q]);
          const double reach = p.half[0] + pad;
          overlap = (l.cwiseAbs() - box_half_[q]).cwiseMax(0.0).squaredNorm() <= reach * reach;
        } else {
          // Cylinders by their box: conservative.
          overlap = internal::BoxesOverlap(s.box_R[q], s.box_c[q], box_half_[q], p.R_base_cull,
                                           p.p_base_cull, p.half + Eigen::Vector3d::Constant(pad));
        }
        if (!overlap) continue;
        mask |= pmask_[q];
        if (box_inside(q, p)) {
          *certain = true;
          return pmask_[q];
        }
      }
    }
    return mask;
  };
  // Patches of body a's sphere k near body b's sphere l, as (shape masks of a, of b).
  auto near_pair = [&](int a, int k, int b, int l, uint64_t* amask, uint64_t* bmask) {
    patches(a, k);
    patches(b, l);
    int na = 0, nl = 0;
    for (int q = first_patch_[k]; q < end_patch_[k]; ++q) {
      s.hits[na] = q;
      na += Overlap(s.px[q], s.py[q], s.pz[q], pr_[q], s.sx[l], s.sy[l], s.sz[l], sr_[l]);
    }
    for (int q = first_patch_[l]; q < end_patch_[l]; ++q) {
      s.patch_hits[nl] = q;
      nl += Overlap(s.px[q], s.py[q], s.pz[q], pr_[q], s.sx[k], s.sy[k], s.sz[k], sr_[k]);
    }
    for (int i = 0; i < na; ++i) {
      const int q = s.hits[i];
      for (int j = 0; j < nl; ++j) {
        const int r = s.patch_hits[j];
        if ((*amask | pmask_[q]) == *amask && (*bmask | pmask_[r]) == *bmask) continue;
        if (!Overlap(s.px[q], s.py[q], s.pz[q], pr_[q], s.px[r], s.py[r], s.pz[r], pr_[r])) {
          continue;
        }
        box(a, q);
        box(b, r);
        if (!internal::BoxesOverlap(s.box_R[q], s.box_c[q], box_half_[q], s.box_R[r], s.box_c[r],
                                    box_half_[r])) {
          continue;
        }
        *amask |= pmask_[q];
        *bmask |= pmask_[r];
      }
    }
  };
  auto shape_pose = [&](int b, int i) {
    return s.X_body[b] * bodies_[b].geometry->shapes[i].X_body_shape;
  };
  // Shapes of body b that contain point p_base (solid primitives only).
  auto containing = [&](int b, const Eigen::Vector3d& p_base) {
    uint64_t mask = 0;
    const auto& shapes = bodies_[b].geometry->shapes;
    for (size_t i = 0; i < shapes.size(); ++i) {
      if (shapes[i].shape.type == model::ShapeType::kMesh) continue;
      const Eigen::Vector3d p = shape_pose(b, static_cast<int>(i)).inverse() * p_base;
      if (internal::InsidePrimitive(shapes[i].shape, p)) {
        mask |= uint64_t{1} << std::min<int>(i, 63);
      }
    }
    return mask;
  };

  // Shapes of bodies a and b whose patches come close (sphere pairs, patch spheres, boxes).
  auto self_masks = [&](int a, int b, uint64_t* amask, uint64_t* bmask) {
    const double ra = bodies_[a].geometry->bound_radius, rb = bodies_[b].geometry->bound_radius;
    spheres(a);
    spheres(b);
    int na = 0, nbs = 0;
    for (int k = bodies_[a].sphere_begin; k < bodies_[a].sphere_end; ++k) {
      s.near_a[na] = k;
      na += Overlap(s.sx[k], s.sy[k], s.sz[k], sr_[k], s.centre[b].x(), s.centre[b].y(),
                    s.centre[b].z(), rb);
    }
    for (int l = bodies_[b].sphere_begin; l < bodies_[b].sphere_end; ++l) {
      s.near_b[nbs] = l;
      nbs += Overlap(s.sx[l], s.sy[l], s.sz[l], sr_[l], s.centre[a].x(), s.centre[a].y(),
                     s.centre[a].z(), ra);
    }
    for (int i = 0; i < na; ++i) {
      const int k = s.near_a[i];
      for (int j = 0; j < nbs; ++j) {
        const int l = s.near_b[j];
        if (Overlap(s.sx[k], s.sy[k], s.sz[k], sr_[k], s.sx[l], s.sy[l], s.sz[l], sr_[l])) {
          near_pair(a, k, b, l, amask, bmask);
        }
      }
    }
    if (*amask == 0) {
      // One body inside a solid primitive of the other without surface contact.
      uint64_t in_a = 0, in_b = 0;
      for (const Eigen::Vector3d& p : bodies_[b].ref_points) in_a |= containing(a, s.X_body[b] * p);
      for (const Eigen::Vector3d& p : bodies_[a].ref_points) in_b |= containing(b, s.X_body[a] * p);
      if (in_a != 0) *amask = in_a, *bmask = ~uint64_t{0};
      if (in_b != 0) *amask = ~uint64_t{0}, *bmask = ~uint64_t{0};
    }
  };

  // Robot and attached bodies against obstacles and voxels.
  for (int b = 0; b < nb; ++b) {
    const CheckBody& body = bodies_[b];
    const double reach = body.geometry->bound_radius + pad;
    const bool hit = tree_.Query(s.centre[b], reach, [&](int pi) {
      const CheckPrim& p = prims_[pi];
      if (Allowed(b, p.obstacle)) return false;
      const Eigen::Vector3d& c = s.centre[b];
      if (internal::Distance2(p, c.x(), c.y(), c.z()) > reach * reach) return false;
      // Bodies of primitives only: FCL's primitive tests are cheaper than the patches; cull
      // by each shape's bounding sphere.
      const bool direct = body.primitive_only && mode != Mode::kSpheres;
      bool certain = false;
      uint64_t mask = 0;
      if (direct) {
        for (size_t i = 0; i < body.shape_centre.size(); ++i) {
          const Eigen::Vector3d w = s.X_body[b] * body.shape_centre[i];
          const double r = body.shape_radius[i] + pad;
          if (internal::Distance2(p, w.x(), w.y(), w.z()) <= r * r) {
            mask |= uint64_t{1} << std::min<int>(i, 63);
          }
        }
      } else {
        mask = near_prim(b, p, &certain);
        if (mask == 0 && body.has_solid) mask = containing(b, p.ref_point);
      }
      if (mask == 0) return false;
      const auto& shapes = body.geometry->shapes;
      for (int i = 0; i < static_cast<int>(shapes.size()); ++i) {
        if (!HasShape(mask, i)) continue;
        // Spheres only, or a patch certainly inside: no narrow phase needed.
        bool touching = mode == Mode::kSpheres || certain;
        const Eigen::Isometry3d Xs =
            touching && contact == nullptr ? Eigen::Isometry3d::Identity() : shape_pose(b, i);
        if (!touching && (mode == Mode::kExact || pad == 0)) {
          touching = Collide(shapes[i].fcl.get(), Xs, p.fcl, p.X_base_shape);
        } else if (!touching) {
          touching = p.fcl_padded != nullptr
                         ? Collide(shapes[i].fcl.get(), Xs, p.fcl_padded, p.X_base_shape)
                         : SignedDistance(shapes[i].fcl.get(), Xs, p.fcl, p.X_base_shape) < pad;
        }
        if (!touching) continue;
        if (contact != nullptr) {
          contact->link = body.name;
          contact->obstacle = obstacle_names_[p.obstacle];
          contact->penetration = mode == Mode::kExact
                                     ? Penetration(shapes[i].fcl.get(), Xs, p.fcl, p.X_base_shape)
                                     : 0.0;
        }
        return true;
      }
      return false;
    });
    if (hit) return false;
  }

  // Self-collision: robot link pairs that are not disabled, attached bodies.
  for (const auto& [a, b] : self_pairs_) {
    const double ra = bodies_[a].geometry->bound_radius, rb = bodies_[b].geometry->bound_radius;
    if ((s.centre[a] - s.centre[b]).squaredNorm() > (ra + rb) * (ra + rb)) continue;
    uint64_t amask = 0, bmask = 0;
    if (bodies_[a].primitive_only && bodies_[b].primitive_only && mode != Mode::kSpheres) {
      // Primitives against primitives: shape bounding spheres, then FCL.
      const CheckBody& A = bodies_[a];
      const CheckBody& B = bodies_[b];
      for (size_t i = 0; i < A.shape_centre.size(); ++i) {
        const Eigen::Vector3d ca = s.X_body[a] * A.shape_centre[i];
        for (size_t j = 0; j < B.shape_centre.size(); ++j) {
          const Eigen::Vector3d cb = s.X_body[b] * B.shape_centre[j];
          const double r = A.shape_radius[i] + B.shape_radius[j];
          if ((ca - cb).squaredNorm() > r * r) continue;
          amask |= uint64_t{1} << std::min<size_t>(i, 63);
          bmask |= uint64_t{1} << std::min<size_t>(j, 63);
        }
      }
    } else {
      self_masks(a, b, &amask, &bmask);
    }
    if (amask == 0 || bmask == 0) continue;
    const auto& sa = bodies_[a].geometry->shapes;
    const auto& sb = bodies_[b].geometry->shapes;
    for (int i = 0; i < static_cast<int>(sa.size()); ++i) {
      if (!HasShape(amask, i)) continue;
      for (int j = 0; j < static_cast<int>(sb.size()); ++j) {
        if (!HasShape(bmask, j)) continue;
        if (mode != Mode::kSpheres &&
            !Collide(sa[i].fcl.get(), shape_pose(a, i), sb[j].fcl.get(), shape_pose(b, j))) {
          continue;
        }
        if (contact != nullptr) {
          contact->link = bodies_[a].name;
          contact->obstacle = bodies_[b].name;
          contact->penetration = mode == Mode::kSpheres
                                     ? 0.0
                                     : Penetration(sa[i].fcl.get(), shape_pose(a, i),
                                                   sb[j].fcl.get(), shape_pose(b, j));
        }
        return false;
      }
    }
  }
  return true;
}

bool CollisionChecker::IsFree(const std::vector<Eigen::Isometry3d>& X_base_link,
                              Contact* contact) const {
  return Check(X_base_link, Mode::kExact, contact);
}

bool CollisionChecker::IsFreePadded(const std::vector<Eigen::Isometry3d>& X_base_link) const {
  return Check(X_base_link, Mode::kPadded, nullptr);
}

bool CollisionChecker::IsFreeSpheres(const std::vector<Eigen::Isometry3d>& X_base_link) const {
  return Check(X_base_link, Mode::kSpheres, nullptr);
}

}  // namespace cell::motion
