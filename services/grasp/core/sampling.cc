// SampleModelGrasps (sampling.h): antipodal grasps sampled offline on the CAD mesh.
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <vector>

#include "absl/strings/str_cat.h"
#include "services/grasp/core/geometry_internal.h"
#include "services/grasp/core/gripper.h"
#include "services/grasp/core/sampling.h"

namespace cell::grasp {
namespace {

// Near-duplicate grasps: TCP closer than this and orientations within kDuplicateAngle.
constexpr double kDuplicateDistance = 0.003;
constexpr double kDuplicateAngle = 0.2;
// Gripper shapes are shrunk by this before the clearance test so that touching is not
// colliding.
constexpr double kClearanceShrink = 2e-4;
// The contact midpoint is at most this fraction of the pad length towards the fingertip.
constexpr double kDepthSpan = 0.3;

struct SurfacePoint {
  Eigen::Vector3d p, n;
};

// Area-weighted sampling of the mesh surface.
class SurfaceSampler {
 public:
  explicit SurfaceSampler(const model::TriangleMesh& mesh) : mesh_(mesh) {
    const int nv = static_cast<int>(mesh.vertices.size());
    double total = 0.0;
    for (size_t i = 0; i < mesh.triangles.size(); ++i) {
      const Eigen::Vector3i& f = mesh.triangles[i];
      if (f.minCoeff() < 0 || f.maxCoeff() >= nv) continue;
      const double area = 0.5 * (V(f[1]) - V(f[0])).cross(V(f[2]) - V(f[0])).norm();
      if (!(area > 1e-18)) continue;
      total += area;
      cdf_.push_back(total);
      tri_.push_back(static_cast<int>(i));
    }
  }
  bool empty() const { return tri_.empty(); }
  SurfacePoint Sample(internal::Rng& rng) const {
    const double u = rng.Uniform() * cdf_.back();
    const size_t k =
        std::min(cdf_.size() - 1,
                 static_cast<size_t>(std::upper_bound(cdf_.begin(), cdf_.end(), u) - cdf_.begin()));
    const Eigen::Vector3i& f = mesh_.triangles[tri_[k]];
    const Eigen::Vector3d a = V(f[0]), b = V(f[1]), c = V(f[2]);
    const double r1 = std::sqrt(rng.Uniform()), r2 = rng.Uniform();
    return {(1 - r1) * a + r1 * (1 - r2) * b + r1 * r2 * c, (b - a).cross(c - a).normalized()};
  }

 private:
  Eigen::Vector3d V(int i) const { return mesh_.vertices[i].cast<double>(); }
  const model::TriangleMesh& mesh_;
  std::vector<double> cdf_;
  std::vector<int> tri_;
};

// The box a shape fits in, for the clearance test.
Eigen::Vector3d BoundingSize(const model::Shape& s) {
  switch (s.type) {
    case model::ShapeType::kBox:
      return s.size;
    case model::ShapeType::kCylinder:
      return Eigen::Vector3d(2 * s.radius, 2 * s.radius, s.length);
    case model::ShapeType::kSphere:
      return Eigen::Vector3d::Constant(2 * s.radius);
    case model::ShapeType::kMesh:
      break;
  }
  return Eigen::Vector3d::Zero();
}

// True when a shape, grown by `grow` on every side (negative: shrunk), meets the part.
bool Touches(const MeshRaycaster& part, const std::vector<model::PlacedShape>& shapes,
             double grow = -0.5 * kClearanceShrink) {
  for (const model::PlacedShape& s : shapes) {
    const Eigen::Vector3d size =
        (BoundingSize(s.shape) + Eigen::Vector3d::Constant(2.0 * grow)).cwiseMax(0.0);
    if (part.Intersects(s.X_parent_shape, size)) return true;
  }
  return false;
}

struct Scored {
  ModelGrasp grasp;
  double axis_distance = 0.0;  // centre of mass to the closing axis, m
  int round = 0;               // place among its pair's grasps (shuffled)
  int pair = 0;                // sampling order of its pair
};

// Ranking keys are compared to 1e-3 (finer differences are facets of the tessellation). Ties
// go round-robin over the pairs (each pair's grasps in a shuffled order), so that the kept
// grasps spread over the part and over the approach directions.
int64_t Rank(double v) { return std::llround(v * 1000.0); }

bool Better(const Scored& a, const Scored& b) {
  const ContactResult& x = a.grasp.contact;
  const ContactResult& y = b.grasp.contact;
  if (Rank(x.antipodality) != Rank(y.antipodality)) {
    return Rank(x.antipodality) > Rank(y.antipodality);
  }
  // The weight's lever about the closing axis in the worst orientation, in 5 mm steps: a grasp
  // whose axis passes near the centre of mass holds a heavy part however it lies.
  const int64_t da = std::llround(a.axis_distance / 0.005);
  const int64_t db = std::llround(b.axis_distance / 0.005);
  if (da != db) return da < db;
  if (Rank(x.friction_margin) != Rank(y.friction_margin)) {
    return Rank(x.friction_margin) > Rank(y.friction_margin);
  }
  if (a.round != b.round) return a.round < b.round;
  return a.pair < b.pair;
}

bool Duplicate(const Eigen::Isometry3d& a, const Eigen::Isometry3d& b) {
  if ((a.translation() - b.translation()).norm() > kDuplicateDistance) return false;
  const Eigen::Matrix3d flip = Eigen::Vector3d(-1, -1, 1).asDiagonal();  // Rz(π): fingers swap
  for (const Eigen::Matrix3d& R :
       {Eigen::Matrix3d(b.linear()), Eigen::Matrix3d(b.linear() * flip)}) {
    const Eigen::AngleAxisd d(a.linear().transpose() * R);
    if (std::abs(d.angle()) < kDuplicateAngle) return true;
  }
  return false;
}

}  // namespace

bool GripperClearOfPart(const MeshRaycaster& part, const Gripper& g, const Eigen::Isometry3d& X_P_T,
                        double width) {
  const PlacedGripper placed = PlaceGripper(g, X_P_T, width > 0 ? width : g.width_max);
  return !Touches(part, placed.palm) && !Touches(part, placed.left) && !Touches(part, placed.right);
}

bool PalmClearOfPart(const MeshRaycaster& part, const Gripper& g, const Eigen::Isometry3d& X_P_T,
                     double margin) {
  return !Touches(part, PlaceGripper(g, X_P_T, g.width_max).palm, margin);
}

std::vector<ModelGrasp> SampleModelGrasps(const MeshRaycaster& part, const Gripper& g,
                                          const ModelSamplingOptions& o) {
  const SurfaceSampler sampler(part.mesh());
  if (sampler.empty() || o.max_grasps <= 0) return {};
  internal::Rng rng(o.seed);
  internal::Rng shuffle(o.seed ^ 0x5bd1e995ull);
  const int angles = std::max(1, o.approach_angles);
  const int depths = std::max(1, o.depths);
  std::vector<Scored> found, pair;
  for (int s = 0; s < o.surface_samples; ++s) {
    const SurfacePoint first = sampler.Sample(rng);
    // Through the part along -n, starting just under the surface.
    constexpr double kUnder = 1e-6;
    const MeshRaycaster::Hit exit =
        part.Cast(first.p - kUnder * first.n, -first.n, g.width_max + 1e-3);
    if (!exit.hit || exit.n.dot(-first.n) <= 0) continue;  // not an exit: a bad surface
    const double width = exit.t + kUnder;
    if (width < g.width_min || width > g.width_max) continue;
    if (-exit.n.dot(first.n) < o.min_antipodality) continue;
    const Eigen::Vector3d y = (first.n - exit.n).normalized();
    const Eigen::Vector3d mid = 0.5 * (first.p + exit.p);
    const Eigen::Vector3d e1 = internal::Perpendicular(y), e2 = y.cross(e1);
    pair.clear();
    for (int k = 0; k < angles; ++k) {
      const double theta = 2.0 * M_PI * k / angles;
      const Eigen::Vector3d z = std::cos(theta) * e1 + std::sin(theta) * e2;
      Eigen::Isometry3d X_P_T = Eigen::Isometry3d::Identity();
      X_P_T.linear() << y.cross(z), y, z;
      for (int d = 0; d < depths; ++d) {
        const double offset =
            depths == 1 ? 0.0 : kDepthSpan * g.pad_length * d / static_cast<double>(depths - 1);
        X_P_T.translation() = mid - z * (g.pad_center_z + offset);
        if (!GripperClearOfPart(part, g, X_P_T)) continue;
        ContactResult contact = AnalyzeContacts(part, g, X_P_T, o.contact);
        // Centred on what the pads touch: the ray pair may lie across a wall of the part (a
        // boss around its bore) while the pads close on its outside.
        if (contact.found) {
          const double off = CentreOffset(contact, X_P_T);
          if (std::abs(off) > 1e-5) {
            X_P_T.translation() += off * y;
            if (!GripperClearOfPart(part, g, X_P_T)) continue;
            contact = AnalyzeContacts(part, g, X_P_T, o.contact);
          }
        }
        if (contact.rejection != Rejection::kNone || contact.antipodality < o.min_antipodality) {
          continue;
        }
        const Eigen::Vector3d r = o.p_P_com - 0.5 * (contact.left.p + contact.right.p);
        pair.push_back({{"", Source::kModelSampled, X_P_T, std::move(contact)},
                        (r - r.dot(y) * y).norm(),
                        0,
                        s});
      }
    }
    for (size_t i = 0; i < pair.size(); ++i) {
      std::swap(pair[i], pair[i + shuffle.Index(pair.size() - i)]);
      pair[i].round = static_cast<int>(i);
      found.push_back(std::move(pair[i]));
    }
  }
  std::sort(found.begin(), found.end(), Better);
  std::vector<ModelGrasp> kept;
  for (Scored& s : found) {
    if (static_cast<int>(kept.size()) >= o.max_grasps) break;
    const bool dup = std::any_of(kept.begin(), kept.end(), [&](const ModelGrasp& k) {
      return Duplicate(k.X_P_T, s.grasp.X_P_T);
    });
    if (dup) continue;
    s.grasp.name = absl::StrCat("s", kept.size());
    kept.push_back(std::move(s.grasp));
  }
  return kept;
}

}  // namespace cell::grasp
