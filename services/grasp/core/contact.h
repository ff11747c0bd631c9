#pragma once
// What the fingers of a parallel gripper touch when they close on a part: ray casting of the
// pad areas against the part mesh along the closing axis, contact points and normals, the
// width at contact, antipodality and the friction cone. Pure geometry; pose-independent, so
// model grasps are analysed once when the part library loads.
//
// Thread safety: a MeshRaycaster is immutable after construction (concurrent Cast / Intersects
// are safe); AnalyzeContacts is a pure function.
#include <memory>

#include "Eigen/Geometry"
#include "services/common/model/shapes.h"
#include "services/grasp/core/grasp_types.h"

namespace cell::grasp {

/// A triangle mesh prepared for ray casting and box overlap queries: a bounding-volume
/// hierarchy of axis-aligned boxes (median split on the longest axis of the triangle
/// centroids, up to 4 triangles a leaf) and Möller–Trumbore ray-triangle tests in double
/// precision (Möller & Trumbore 1997). The mesh is copied; triangles are two-sided for the
/// ray test and the reported normal is the face's outward one from its counter-clockwise
/// winding (a hit with n·dir > 0 is a triangle seen from inside the part). Degenerate
/// triangles are skipped. Our own instead of Embree (style §16): the part meshes have a few
/// thousand triangles, the queries are single rays and oriented boxes in double precision,
/// and an Embree device per part type buys nothing at that size.
class MeshRaycaster {
 public:
  explicit MeshRaycaster(const model::TriangleMesh& mesh);
  ~MeshRaycaster();
  MeshRaycaster(MeshRaycaster&&) noexcept;
  MeshRaycaster& operator=(MeshRaycaster&&) noexcept;

  struct Hit {
    bool hit = false;
    double t = 0.0;  ///< distance along the unit direction
    Eigen::Vector3d p = Eigen::Vector3d::Zero();
    Eigen::Vector3d n = Eigen::Vector3d::Zero();  ///< outward face normal
  };
  /// First hit of the ray origin + t·dir, t in (0, t_max]; dir unit.
  Hit Cast(const Eigen::Vector3d& origin, const Eigen::Vector3d& dir, double t_max) const;
  /// True when the box (centred at X_M_box, full extents `size` along its axes, in the mesh
  /// frame M) touches a triangle or lies inside the closed mesh (separating-axis test against
  /// each triangle the hierarchy does not cull; inside by the first hit of a ray being seen
  /// from inside).
  bool Intersects(const Eigen::Isometry3d& X_M_box, const Eigen::Vector3d& size) const;
  const model::TriangleMesh& mesh() const;
  int triangle_count() const;  ///< non-degenerate triangles

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

struct ContactOptions {
  int rays_x = 5;   ///< rays across the pad width (T x), edges included; >= 1
  int rays_z = 11;  ///< rays along the pad length (T z), edges included; >= 1
  /// Normal tilt beyond which a contact is outside the cone: atan(mu). The gripper's
  /// friction_coefficient is used when it is > 0, else this one (the part material's).
  double friction_coefficient = 0.45;
  /// Hits within this distance of a finger's stopping plane form its contact patch (the pad's
  /// compliance), m.
  double patch_tolerance = 0.001;
  /// Largest distance of the contacts' midpoint from the jaws' centre along the closing axis,
  /// m: the jaws close together, so the first one to touch pushes the part by the offset.
  double max_centre_offset = 0.002;
};

/// Closes the gripper at X_P_T (TCP pose in the part frame, the mesh in P) from its full
/// opening: rays_x × rays_z rays over each pad (pad_width along T x, pad_length along T z
/// around pad_center_z) are cast from just outside the open finger (±width_max/2 along T y)
/// along the closing direction; each finger stops at the first surface any of its rays meets,
/// and its contact is that hit (among equal hits the one nearest the patch centre). The patch
/// is the hits within patch_tolerance of the stopping plane; its radius is that of the disc
/// with the torsional friction of a uniformly pressed rectangle of the hits' extent along T x
/// and z (1.5 × the rectangle's mean distance from its centre; a line of half length b gives
/// 0.75 b, a single point 1 mm), and patch_radius is the mean over the two pads, so that the
/// pads' torsional friction is 2 · (2/3) μ F patch_radius (slip.h). Antipodality is the
/// smaller of n_left·y_T and -n_right·y_T (the cosine of the worst normal-to-axis angle);
/// friction_margin is 1 - worst angle / atan(μ).
/// Outcomes: found=false, WIDTH_OUT_OF_STROKE, detail "no contact: ..." when a pad meets
/// nothing; found=false, WIDTH_OUT_OF_STROKE, detail "... wider than the stroke ..." when a pad
/// starts inside the part; WIDTH_OUT_OF_STROKE when the width at contact is outside
/// [width_min, width_max]; COLLISION_TARGET when the contacts' midpoint is farther than
/// max_centre_offset from the jaws' centre along T y (the first jaw would push the part);
/// FRICTION_CONE when a contact normal leaves the cone. Contacts in P.
ContactResult AnalyzeContacts(const MeshRaycaster& part, const Gripper& gripper,
                              const Eigen::Isometry3d& X_P_T, const ContactOptions& options);

/// How far the contacts' midpoint lies from the jaws' centre along the closing axis (T y), m,
/// signed: AnalyzeContacts refuses more than max_centre_offset; the sampler re-centres by it.
double CentreOffset(const ContactResult& contact, const Eigen::Isometry3d& X_P_T);

}  // namespace cell::grasp
