// SampleSceneGrasps (sampling.h): model-free antipodal grasps on one region of the scene cloud.
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <limits>
#include <numeric>
#include <vector>

#include "Eigen/Eigenvalues"
#include "absl/strings/str_cat.h"
#include "services/grasp/core/geometry_internal.h"
#include "services/grasp/core/sampling.h"

namespace cell::grasp {
namespace {

constexpr double kLineRadius = 0.003;      // partner search: distance from the line along -n
constexpr double kTipClearance = 0.002;    // fingertip above the region's lowest point (z)
constexpr double kPadCoverMargin = 0.003;  // the midpoint stays this far inside the pad
constexpr double kPatchTolerance = 0.001;  // points this close to a pad's plane touch it
constexpr double kDuplicateDistance = 0.003;
constexpr double kDuplicateAngle = 0.2;

using Key = std::array<int64_t, 3>;

Key KeyOf(const Eigen::Vector3d& p, double cell) {
  return {static_cast<int64_t>(std::floor(p.x() / cell)),
          static_cast<int64_t>(std::floor(p.y() / cell)),
          static_cast<int64_t>(std::floor(p.z() / cell))};
}

// A uniform grid over points: cells sorted by key, each a range of point indices.
class Grid {
 public:
  Grid(const std::vector<Eigen::Vector3d>& points, double cell) : points_(points), cell_(cell) {
    order_.resize(points.size());
    std::iota(order_.begin(), order_.end(), 0);
    keys_.resize(points.size());
    for (size_t i = 0; i < points.size(); ++i) keys_[i] = KeyOf(points[i], cell);
    std::stable_sort(order_.begin(), order_.end(),
                     [&](int a, int b) { return keys_[a] < keys_[b]; });
  }
  // Points within `radius` (<= cell) of p.
  void Near(const Eigen::Vector3d& p, double radius, std::vector<int>* out) const {
    out->clear();
    const Key k = KeyOf(p, cell_);
    for (int64_t dx = -1; dx <= 1; ++dx) {
      for (int64_t dy = -1; dy <= 1; ++dy) {
        for (int64_t dz = -1; dz <= 1; ++dz) {
          const Key q = {k[0] + dx, k[1] + dy, k[2] + dz};
          auto lo = std::lower_bound(order_.begin(), order_.end(), q,
                                     [&](int i, const Key& key) { return keys_[i] < key; });
          for (auto it = lo; it != order_.end() && keys_[*it] == q; ++it) {
            if ((points_[*it] - p).squaredNorm() <= radius * radius) out->push_back(*it);
          }
        }
      }
    }
  }

 private:
  const std::vector<Eigen::Vector3d>& points_;
  double cell_;
  std::vector<int> order_;
  std::vector<Key> keys_;
};

// The region thinned to one point (the mean) per voxel, in voxel order.
std::vector<Eigen::Vector3d> Thin(const std::vector<Eigen::Vector3d>& points, double voxel) {
  std::vector<std::pair<Key, int>> keyed;
  keyed.reserve(points.size());
  for (size_t i = 0; i < points.size(); ++i) {
    keyed.push_back({KeyOf(points[i], voxel), static_cast<int>(i)});
  }
  std::sort(keyed.begin(), keyed.end());
  std::vector<Eigen::Vector3d> out;
  for (size_t i = 0; i < keyed.size();) {
    size_t j = i;
    Eigen::Vector3d sum = Eigen::Vector3d::Zero();
    for (; j < keyed.size() && keyed[j].first == keyed[i].first; ++j)
      sum += points[keyed[j].second];
    out.push_back(sum / static_cast<double>(j - i));
    i = j;
  }
  return out;
}

// PCA normals (zero when too few neighbours), oriented up, steep ones away from the centroid.
std::vector<Eigen::Vector3d> Normals(const std::vector<Eigen::Vector3d>& pts, double radius) {
  const Grid grid(pts, radius);
  Eigen::Vector3d centroid = Eigen::Vector3d::Zero();
  for (const Eigen::Vector3d& p : pts) centroid += p;
  centroid /= std::max<size_t>(1, pts.size());
  std::vector<Eigen::Vector3d> normals(pts.size(), Eigen::Vector3d::Zero());
  std::vector<int> near;
  for (size_t i = 0; i < pts.size(); ++i) {
    grid.Near(pts[i], radius, &near);
    if (near.size() < 5) continue;
    Eigen::Vector3d mean = Eigen::Vector3d::Zero();
    for (int j : near) mean += pts[j];
    mean /= static_cast<double>(near.size());
    Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
    for (int j : near) cov += (pts[j] - mean) * (pts[j] - mean).transpose();
    const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(cov);
    Eigen::Vector3d n = eig.eigenvectors().col(0);
    const Eigen::Vector3d out = pts[i] - centroid;
    const bool flip = std::abs(n.z()) >= 0.5 ? n.z() < 0 : n.head<2>().dot(out.head<2>()) < 0;
    normals[i] = flip ? -n : n;
  }
  return normals;
}

struct Patch {
  bool touched = false;
  Contact contact;
  double radius = 0.0;
};

// The points of `side` (+1 left, -1 right) within kPatchTolerance of y_stop, in T: mean normal,
// the point nearest the patch centre, the equivalent radius of their x/z extent.
Patch MakePatch(const std::vector<Eigen::Vector3d>& pts_T, const std::vector<int>& sweep,
                const std::vector<Eigen::Vector3d>& pts_B,
                const std::vector<Eigen::Vector3d>& normals_B, double y_stop, double side) {
  Patch patch;
  Eigen::Vector3d n = Eigen::Vector3d::Zero();
  Eigen::AlignedBox2d box;
  std::vector<int> members;
  for (int i : sweep) {
    if (side * (y_stop - pts_T[i].y()) > kPatchTolerance) continue;
    members.push_back(i);
    n += normals_B[i];
    box.extend(Eigen::Vector2d(pts_T[i].x(), pts_T[i].z()));
  }
  if (members.empty() || n.norm() < 1e-9) return patch;
  const Eigen::Vector2d centre = box.center();
  int best = members.front();
  for (int i : members) {
    if ((Eigen::Vector2d(pts_T[i].x(), pts_T[i].z()) - centre).norm() <
        (Eigen::Vector2d(pts_T[best].x(), pts_T[best].z()) - centre).norm()) {
      best = i;
    }
  }
  patch.touched = true;
  patch.contact = {pts_B[best], n.normalized()};
  patch.radius = internal::EquivalentPatchRadius(0.5 * box.sizes().x(), 0.5 * box.sizes().y());
  return patch;
}

bool Duplicate(const Candidate& a, const Candidate& b) {
  const Eigen::Isometry3d& X = a.X_B_T_grasp;
  const Eigen::Isometry3d& Y = b.X_B_T_grasp;
  if ((X.translation() - Y.translation()).norm() > kDuplicateDistance) return false;
  const Eigen::Matrix3d flip = Eigen::Vector3d(-1, -1, 1).asDiagonal();
  for (const Eigen::Matrix3d& R :
       {Eigen::Matrix3d(Y.linear()), Eigen::Matrix3d(Y.linear() * flip)}) {
    if (std::abs(Eigen::AngleAxisd(X.linear().transpose() * R).angle()) < kDuplicateAngle) {
      return true;
    }
  }
  return false;
}

}  // namespace

std::vector<Candidate> SampleSceneGrasps(const SceneCloud& cloud, uint32_t label, const Gripper& g,
                                         const SceneSamplingOptions& o) {
  if (!cloud.labels.empty() && cloud.labels.size() != cloud.points.size()) return {};
  if (cloud.labels.empty() && label != 0) return {};
  if (!(o.normal_radius > 0) || o.max_candidates <= 0) return {};
  std::vector<Eigen::Vector3d> region;
  for (size_t i = 0; i < cloud.points.size(); ++i) {
    if ((label == 0 || cloud.labels[i] == label) && cloud.points[i].allFinite()) {
      region.push_back(cloud.points[i].cast<double>());
    }
  }
  const std::vector<Eigen::Vector3d> pts = Thin(region, o.normal_radius / 3.0);
  const std::vector<Eigen::Vector3d> normals = Normals(pts, o.normal_radius);
  const double mu = g.friction_coefficient > 0 ? g.friction_coefficient : o.friction_coefficient;
  const double cone = std::atan(std::max(0.0, mu));
  const double sin_tilt = std::sin(std::clamp(o.max_approach_tilt, 0.0, M_PI / 2));
  const double seed_limit =
      std::sin(std::min(M_PI / 2, std::clamp(o.max_approach_tilt, 0.0, M_PI / 2) +
                                      std::acos(std::clamp(o.min_antipodality, -1.0, 1.0))));
  std::vector<int> eligible;
  for (size_t i = 0; i < pts.size(); ++i) {
    if (normals[i].squaredNorm() > 0 && std::abs(normals[i].z()) <= seed_limit) {
      eligible.push_back(static_cast<int>(i));
    }
  }
  // Seeds without replacement (a partial Fisher-Yates shuffle with the fixed seed).
  internal::Rng rng(o.seed);
  const size_t seeds = std::min(eligible.size(), static_cast<size_t>(std::max(0, o.samples)));
  for (size_t i = 0; i < seeds; ++i) {
    std::swap(eligible[i], eligible[i + rng.Index(eligible.size() - i)]);
  }
  const int angles = std::max(1, o.approach_angles);
  double lowest_z = std::numeric_limits<double>::infinity();
  for (const Eigen::Vector3d& p : pts) lowest_z = std::min(lowest_z, p.z());
  struct Scored {
    Candidate c;
    int order;
  };
  std::vector<Scored> found;
  std::vector<Eigen::Vector3d> pts_T(pts.size());
  std::vector<int> sweep;
  int order = 0;
  for (size_t s = 0; s < seeds; ++s) {
    const int i = eligible[s];
    const Eigen::Vector3d& p = pts[i];
    const Eigen::Vector3d& n = normals[i];
    int partner = -1;
    double partner_s = 0.0;
    for (size_t j = 0; j < pts.size(); ++j) {
      if (normals[j].squaredNorm() == 0 || -normals[j].dot(n) < o.min_antipodality) continue;
      const Eigen::Vector3d d = p - pts[j];
      const double along = d.dot(n);
      if (along < g.width_min || along > g.width_max || along <= partner_s) continue;
      if ((d - along * n).norm() > kLineRadius) continue;
      partner = static_cast<int>(j);
      partner_s = along;
    }
    if (partner < 0) continue;
    const Eigen::Vector3d y = (n - normals[partner]).normalized();
    if (std::abs(y.z()) > sin_tilt) continue;
    const Eigen::Vector3d mid = 0.5 * (p + pts[partner]);
    // Approaches perpendicular to y: straight down d0 first, then ±δ, ±2δ, ... up to the tilt.
    const Eigen::Vector3d d0 = (Eigen::Vector3d(0, 0, -1) + y.z() * y).normalized();
    const double reach = std::sqrt(std::max(0.0, 1.0 - y.z() * y.z()));
    const double phi_max = std::acos(std::min(1.0, std::cos(o.max_approach_tilt) / reach));
    const double step = angles > 1 ? phi_max / std::ceil((angles - 1) / 2.0) : 0.0;
    for (int k = 0; k < angles; ++k) {
      const double phi = step * ((k + 1) / 2) * (k % 2 == 1 ? 1.0 : -1.0);
      const Eigen::Vector3d z = std::cos(phi) * d0 + std::sin(phi) * y.cross(d0);
      Eigen::Isometry3d X_B_T = Eigen::Isometry3d::Identity();
      X_B_T.linear() << y.cross(z), y, z;
      // The pad centre at the midpoint, raised along the approach so that the fingertip's
      // lowest corner stays kTipClearance above the region's lowest point (what it lies on).
      const Eigen::Vector3d x = y.cross(z);
      const double slack =
          0.5 * g.pad_width * std::abs(x.z()) + 0.5 * g.width_max * std::abs(y.z());
      const double room = (mid.z() - lowest_z - kTipClearance - slack) / std::max(1e-6, -z.z());
      const double raise = std::max(0.0, 0.5 * g.pad_length - room);
      if (raise > 0.5 * g.pad_length - kPadCoverMargin) continue;
      X_B_T.translation() = mid - z * (g.pad_center_z + raise);
      const int this_order = order++;
      // The points the closing pads sweep; the fingers stop at the extreme ones.
      const Eigen::Isometry3d X_T_B = X_B_T.inverse();
      sweep.clear();
      double y_left = -1e9, y_right = 1e9;
      for (size_t j = 0; j < pts.size(); ++j) {
        pts_T[j] = X_T_B * pts[j];
        const Eigen::Vector3d& q = pts_T[j];
        if (std::abs(q.x()) > 0.5 * g.pad_width ||
            std::abs(q.z() - g.pad_center_z) > 0.5 * g.pad_length) {
          continue;
        }
        sweep.push_back(static_cast<int>(j));
        y_left = std::max(y_left, q.y());
        y_right = std::min(y_right, q.y());
      }
      if (sweep.empty() || y_left > 0.5 * g.width_max || y_right < -0.5 * g.width_max) continue;
      const double width = y_left - y_right;
      if (width < g.width_min || width > g.width_max) continue;
      const Patch left = MakePatch(pts_T, sweep, pts, normals, y_left, +1.0);
      const Patch right = MakePatch(pts_T, sweep, pts, normals, y_right, -1.0);
      if (!left.touched || !right.touched) continue;
      const double cos_worst = std::min(left.contact.n.dot(y), -right.contact.n.dot(y));
      const double worst = std::acos(std::clamp(cos_worst, -1.0, 1.0));
      if (cos_worst < o.min_antipodality || worst > cone) continue;
      Candidate c;
      c.cloud_label = label;
      c.source = Source::kModelFree;
      c.X_B_T_pregrasp = c.X_B_T_grasp = c.X_B_T_lift = X_B_T;
      c.open_width = g.width_max;
      c.grasp_width = width;
      ContactResult& r = c.contact;
      r.found = true;
      r.width = width;
      r.left = left.contact;
      r.right = right.contact;
      r.antipodality = std::clamp(cos_worst, 0.0, 1.0);
      r.friction_margin = cone > 0 ? std::clamp(1.0 - worst / cone, 0.0, 1.0) : 0.0;
      r.patch_radius = 0.5 * (left.radius + right.radius);
      found.push_back({std::move(c), this_order});
    }
  }
  std::sort(found.begin(), found.end(), [](const Scored& a, const Scored& b) {
    const ContactResult& x = a.c.contact;
    const ContactResult& y = b.c.contact;
    if (x.antipodality != y.antipodality) return x.antipodality > y.antipodality;
    if (x.friction_margin != y.friction_margin) return x.friction_margin > y.friction_margin;
    return a.order < b.order;
  });
  std::vector<Candidate> out;
  for (Scored& s : found) {
    if (static_cast<int>(out.size()) >= o.max_candidates) break;
    if (std::any_of(out.begin(), out.end(),
                    [&](const Candidate& k) { return Duplicate(k, s.c); })) {
      continue;
    }
    s.c.name = absl::StrCat("f", out.size());
    out.push_back(std::move(s.c));
  }
  return out;
}

}  // namespace cell::grasp
