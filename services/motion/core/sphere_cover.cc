#include "services/motion/core/sphere_cover.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <memory>
#include <utility>

#include "Eigen/Eigenvalues"
#include "absl/status/status.h"
#include "absl/strings/str_cat.h"
#include "services/common/core/status_macros.h"
#include "services/motion/core/surface_elements.h"

namespace cell::motion {
namespace {

using internal::Ball;
using internal::SurfaceElements;

uint64_t ShapeBit(int shape) { return uint64_t{1} << std::min(shape, 63); }

// Coarse elements (this many times the fine size) are clustered; balls and boxes hold the
// hull points of their fine elements.
constexpr double kCoarseFactor = 2.5;
constexpr int kLloydIterations = 20;

struct Body {
  const std::vector<model::PlacedShape>* shapes;
  const std::vector<const model::TriangleMesh*>* meshes;

  double Distance(const Eigen::Vector3d& p) const {
    double best = std::numeric_limits<double>::infinity();
    static const model::TriangleMesh kNoMesh;
    for (size_t i = 0; i < shapes->size(); ++i) {
      const model::TriangleMesh* m = (*meshes)[i] != nullptr ? (*meshes)[i] : &kNoMesh;
      best = std::min(best, internal::DistanceToSurface((*shapes)[i], *m, p));
    }
    return best;
  }
};

// Weighted k-means (Lloyd) of points, farthest-point initialisation from the point nearest the
// weighted mean. Returns each point's cluster in [0, k).
std::vector<int> KMeans(const std::vector<Eigen::Vector3d>& x, const std::vector<double>& w,
                        int k) {
  const int n = static_cast<int>(x.size());
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  double total = 0;
  for (int i = 0; i < n; ++i) {
    mean += w[i] * x[i];
    total += w[i];
  }
  mean /= std::max(total, 1e-300);
  std::vector<Eigen::Vector3d> centres;
  std::vector<double> d2(n, std::numeric_limits<double>::infinity());
  int pick = 0;
  for (int i = 1; i < n; ++i) {
    if ((x[i] - mean).squaredNorm() < (x[pick] - mean).squaredNorm()) pick = i;
  }
  for (int c = 0; c < k; ++c) {
    centres.push_back(x[pick]);
    for (int i = 0; i < n; ++i) d2[i] = std::min(d2[i], (x[i] - centres.back()).squaredNorm());
    pick = static_cast<int>(std::max_element(d2.begin(), d2.end()) - d2.begin());
  }
  std::vector<int> label(n, -1);
  for (int it = 0; it < kLloydIterations; ++it) {
    bool changed = false;
    for (int i = 0; i < n; ++i) {
      int best = 0;
      double bd = std::numeric_limits<double>::infinity();
      for (int c = 0; c < k; ++c) {
        const double d = (x[i] - centres[c]).squaredNorm();
        if (d < bd) bd = d, best = c;
      }
      changed = changed || best != label[i];
      label[i] = best;
    }
    if (!changed) break;
    std::vector<Eigen::Vector3d> sum(k, Eigen::Vector3d::Zero());
    std::vector<double> weight(k, 0.0);
    for (int i = 0; i < n; ++i) {
      sum[label[i]] += w[i] * x[i];
      weight[label[i]] += w[i];
    }
    for (int c = 0; c < k; ++c) {
      if (weight[c] > 0) centres[c] = sum[c] / weight[c];
    }
  }
  return label;
}

// k slabs of equal width along the principal axis of the points.
std::vector<int> Slabs(const std::vector<Eigen::Vector3d>& x, const std::vector<double>& w, int k) {
  const int n = static_cast<int>(x.size());
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  double total = 0;
  for (int i = 0; i < n; ++i) {
    mean += w[i] * x[i];
    total += w[i];
  }
  mean /= std::max(total, 1e-300);
  Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
  for (int i = 0; i < n; ++i) cov += w[i] * (x[i] - mean) * (x[i] - mean).transpose();
  const Eigen::Vector3d axis =
      Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d>(cov).eigenvectors().col(2);
  double lo = std::numeric_limits<double>::infinity(), hi = -lo;
  for (const Eigen::Vector3d& p : x) {
    lo = std::min(lo, axis.dot(p));
    hi = std::max(hi, axis.dot(p));
  }
  const double width = std::max((hi - lo) / k, 1e-12);
  std::vector<int> label(n);
  for (int i = 0; i < n; ++i) {
    label[i] = std::clamp(static_cast<int>((axis.dot(x[i]) - lo) / width), 0, k - 1);
  }
  return label;
}

// The box around points: axes from their covariance, extents from the points themselves.
void FitBox(const std::vector<Eigen::Vector3d>& p, CoverSphere* s) {
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  for (const Eigen::Vector3d& x : p) mean += x;
  mean /= static_cast<double>(p.size());
  Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
  for (const Eigen::Vector3d& x : p) cov += (x - mean) * (x - mean).transpose();
  Eigen::Matrix3d R = Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d>(cov).eigenvectors();
  if (!R.allFinite()) R = Eigen::Matrix3d::Identity();
  Eigen::Vector3d lo = Eigen::Vector3d::Constant(std::numeric_limits<double>::infinity());
  Eigen::Vector3d hi = -lo;
  for (const Eigen::Vector3d& x : p) {
    const Eigen::Vector3d l = R.transpose() * x;
    lo = lo.cwiseMin(l);
    hi = hi.cwiseMax(l);
  }
  s->box_axes = R;
  s->box_centre = R * ((lo + hi) / 2);
  // The same hair as the radius.
  s->box_half = (hi - lo) / 2 + Eigen::Vector3d::Constant(1e-9);
}

// The minimum ball of points as a cover sphere (no box).
CoverSphere BallAround(std::vector<Eigen::Vector3d> points, uint64_t mask, const Body& body,
                       uint64_t seed) {
  const Ball b = internal::MinimumBall(std::move(points), seed);
  CoverSphere s;
  s.centre = b.centre;
  // A hair more than the exact largest distance, so that rounding in the checkers' transforms
  // cannot put a covered point outside.
  s.radius = b.radius + 1e-9;
  s.shape_mask = mask;
  s.excess = s.radius - body.Distance(s.centre);
  return s;
}

// Per coarse element: the distinct hull points of its fine elements.
std::vector<std::vector<Eigen::Vector3d>> ElementPoints(const SurfaceElements& coarse,
                                                        const SurfaceElements& fine) {
  std::vector<std::vector<Eigen::Vector3d>> out(coarse.size());
  for (int i = 0; i < fine.size(); ++i) {
    auto& p = out[fine.parent[i]];
    p.insert(p.end(), fine.hull.begin() + fine.begin[i], fine.hull.begin() + fine.begin[i + 1]);
  }
  auto less = [](const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
    return std::lexicographical_compare(a.data(), a.data() + 3, b.data(), b.data() + 3);
  };
  for (auto& p : out) {
    std::sort(p.begin(), p.end(), less);
    p.erase(std::unique(p.begin(), p.end()), p.end());
  }
  return out;
}

double Volume(const std::vector<CoverSphere>& s) {
  double v = 0;
  for (const CoverSphere& x : s) v += x.radius * x.radius * x.radius;
  return v;
}

// Over the non-empty spheres (an empty k-means group has radius 0).
double MeanExcess(const std::vector<CoverSphere>& s) {
  double sum = 0;
  int n = 0;
  for (const CoverSphere& x : s) {
    if (x.radius <= 0) continue;
    sum += x.excess;
    ++n;
  }
  return n == 0 ? 0.0 : sum / n;
}

absl::Status Validate(const model::Shape& s, const model::TriangleMesh* mesh, int i) {
  const bool ok = s.type == model::ShapeType::kBox        ? s.size.minCoeff() > 0
                  : s.type == model::ShapeType::kCylinder ? s.radius > 0 && s.length > 0
                  : s.type == model::ShapeType::kSphere
                      ? s.radius > 0
                      : mesh != nullptr && !mesh->triangles.empty();
  if (!ok) {
    return absl::InvalidArgumentError(absl::StrCat(
        "sphere cover: shape ", i, " has a non-positive size or a mesh without triangles"));
  }
  return absl::OkStatus();
}

}  // namespace

absl::StatusOr<SphereCover> ComputeSphereCover(
    const std::vector<model::PlacedShape>& shapes,
    const std::vector<const model::TriangleMesh*>& meshes, const SphereCoverOptions& options) {
  if (meshes.size() != shapes.size()) {
    return absl::InvalidArgumentError(
        absl::StrCat("sphere cover: ", meshes.size(), " meshes for ", shapes.size(), " shapes"));
  }
  static const model::TriangleMesh kNoMesh;
  SphereCover cover;
  double area = 0;
  for (size_t i = 0; i < shapes.size(); ++i) {
    const model::Shape& s = shapes[i].shape;
    CELL_RETURN_IF_ERROR(Validate(s, meshes[i], static_cast<int>(i)));
    if (s.type == model::ShapeType::kSphere) {
      // The sphere is its own cover: one sphere, one patch with the sphere's cube as its box.
      CoverSphere c;
      c.centre = c.box_centre = shapes[i].X_parent_shape.translation();
      c.radius = s.radius + 1e-9;
      c.box_half = Eigen::Vector3d::Constant(c.radius);
      c.shape_mask = ShapeBit(static_cast<int>(i));
      c.excess = 1e-9;
      c.first_patch = static_cast<int>(cover.patches.size());
      c.end_patch = c.first_patch + 1;
      cover.patches.push_back(c);
      cover.spheres.push_back(c);
    } else {
      area += internal::SurfaceArea(s, meshes[i] ? *meshes[i] : kNoMesh);
    }
  }
  const double size =
      std::max(options.element_size, std::sqrt(2.0 * area / std::max(1, options.max_elements)));
  SurfaceElements coarse, fine;
  std::vector<internal::Triangle> triangles;
  for (size_t i = 0; i < shapes.size(); ++i) {
    const model::TriangleMesh& m = meshes[i] ? *meshes[i] : kNoMesh;
    internal::AppendElements(shapes[i], m, static_cast<int>(i), kCoarseFactor * size, size, &coarse,
                             &fine);
    internal::AppendTriangles(shapes[i], m, &triangles);
  }
  if (coarse.size() > 0) {
    const Body body{&shapes, &meshes};
    const std::vector<std::vector<Eigen::Vector3d>> element_points = ElementPoints(coarse, fine);
    const std::vector<Eigen::Vector3d> inner = internal::InnerPoints(coarse, triangles);

    // Patches: compact pieces of surface.
    const double patch_area = options.patch_size * options.patch_size;
    const int np = std::clamp(static_cast<int>(std::ceil(area / patch_area)), 1,
                              std::min(std::max(1, options.max_patches), coarse.size()));
    const std::vector<int> patch_of = KMeans(coarse.centroid, coarse.area, np);
    std::vector<std::vector<Eigen::Vector3d>> patch_points(np);
    std::vector<uint64_t> patch_mask(np, 0);
    std::vector<Eigen::Vector3d> patch_inner(np, Eigen::Vector3d::Zero());
    std::vector<double> patch_area_sum(np, 0.0);
    for (int e = 0; e < coarse.size(); ++e) {
      const int p = patch_of[e];
      patch_points[p].insert(patch_points[p].end(), element_points[e].begin(),
                             element_points[e].end());
      patch_mask[p] |= ShapeBit(coarse.shape[e]);
      patch_inner[p] += coarse.area[e] * inner[e];
      patch_area_sum[p] += coarse.area[e];
    }
    std::vector<int> used;  // non-empty patches
    std::vector<Eigen::Vector3d> used_inner;
    std::vector<double> used_area;
    for (int p = 0; p < np; ++p) {
      if (patch_points[p].empty()) continue;
      used.push_back(p);
      used_inner.push_back(patch_inner[p] / std::max(patch_area_sum[p], 1e-300));
      used_area.push_back(patch_area_sum[p]);
    }

    // The patches themselves, and the corners of their boxes as a small stand-in for their
    // points while sphere counts and groupings are compared.
    std::vector<CoverSphere> patch(used.size());
    std::vector<std::vector<Eigen::Vector3d>> corners(used.size());
    for (size_t u = 0; u < used.size(); ++u) {
      const std::vector<Eigen::Vector3d>& pp = patch_points[used[u]];
      patch[u] = BallAround(pp, patch_mask[used[u]], body, options.seed + u);
      FitBox(pp, &patch[u]);
      for (int c = 0; c < 8; ++c) {
        const Eigen::Vector3d s((c & 1) ? 1 : -1, (c & 2) ? 1 : -1, (c & 4) ? 1 : -1);
        corners[u].push_back(patch[u].box_centre +
                             patch[u].box_axes * s.cwiseProduct(patch[u].box_half));
      }
    }
    // Spheres: groups of patches, around the given points of their patches.
    auto group_spheres = [&](const std::vector<int>& label, int k,
                             const std::vector<std::vector<Eigen::Vector3d>>& of_patch) {
      std::vector<std::vector<Eigen::Vector3d>> points(k);
      std::vector<uint64_t> mask(k, 0);
      for (size_t u = 0; u < used.size(); ++u) {
        points[label[u]].insert(points[label[u]].end(), of_patch[u].begin(), of_patch[u].end());
        mask[label[u]] |= patch_mask[used[u]];
      }
      std::vector<CoverSphere> out(k);
      for (int c = 0; c < k; ++c) {
        if (!points[c].empty()) {
          out[c] = BallAround(std::move(points[c]), mask[c], body, options.seed + c);
        }
      }
      return out;
    };
    std::vector<int> best_label;
    int best_k = 0;
    double best_excess = std::numeric_limits<double>::infinity();
    const int n_used = static_cast<int>(used.size());
    for (int k = 1; k <= std::min(std::max(1, options.max_spheres), n_used);
         k = std::max(k + 1, static_cast<int>(std::lround(k * 1.3)))) {
      std::vector<int> la = KMeans(used_inner, used_area, k);
      std::vector<int> lb = Slabs(used_inner, used_area, k);
      const std::vector<CoverSphere> a = group_spheres(la, k, corners);
      const std::vector<CoverSphere> b = group_spheres(lb, k, corners);
      const bool take_b = Volume(b) < Volume(a);
      const double excess = MeanExcess(take_b ? b : a);
      if (excess < best_excess) {
        best_excess = excess;
        best_label = take_b ? lb : la;
        best_k = k;
      }
      if (excess <= options.target_excess) break;
    }
    std::vector<std::vector<Eigen::Vector3d>> exact(used.size());
    for (size_t u = 0; u < used.size(); ++u) exact[u] = patch_points[used[u]];
    const std::vector<CoverSphere> best = group_spheres(best_label, best_k, exact);
    for (size_t c = 0; c < best.size(); ++c) {
      if (best[c].radius <= 0) continue;  // an empty group
      CoverSphere sphere = best[c];
      sphere.first_patch = static_cast<int>(cover.patches.size());
      for (size_t u = 0; u < used.size(); ++u) {
        if (best_label[u] == static_cast<int>(c)) cover.patches.push_back(patch[u]);
      }
      sphere.end_patch = static_cast<int>(cover.patches.size());
      cover.spheres.push_back(sphere);
    }
  }
  cover.mean_excess = MeanExcess(cover.spheres);
  cover.patch_mean_excess = MeanExcess(cover.patches);
  for (const CoverSphere& s : cover.spheres)
    cover.max_excess = std::max(cover.max_excess, s.excess);
  return cover;
}

absl::StatusOr<SphereCover> ComputeSphereCover(const std::vector<model::PlacedShape>& shapes,
                                               const SphereCoverOptions& options) {
  std::vector<std::unique_ptr<model::TriangleMesh>> owned;
  std::vector<const model::TriangleMesh*> meshes;
  for (const model::PlacedShape& p : shapes) {
    if (p.shape.type != model::ShapeType::kMesh) {
      meshes.push_back(nullptr);
      continue;
    }
    CELL_ASSIGN_OR_RETURN(model::TriangleMesh m, model::Tessellate(p.shape));
    owned.push_back(std::make_unique<model::TriangleMesh>(std::move(m)));
    meshes.push_back(owned.back().get());
  }
  return ComputeSphereCover(shapes, meshes, options);
}

}  // namespace cell::motion
