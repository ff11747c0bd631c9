// The geometric segmenter: region growing over the pixel grid of the foreground.
//
// Dark, oily cast iron returns depth on a small fraction of its pixels (often 15 %), spread as
// speckle, so grid neighbours are rarely both valid and the cloud's own normals (differences
// of neighbours) are mostly unknown on parts. The segmenter therefore works on windows:
//  1. local planes: over the valid foreground pixels within a (2R+1)² window (R = hole bridge
//     + 1), running box sums of the points and their products give a plane fit per pixel
//     (normal by inverse iteration, rms residual), O(1) per pixel;
//  2. core pixels: windows that are planar (rms within 1.5 sigma of the depth noise) and face
//     the camera; windows straddling a depth edge or crease (or holding flying pixels) are
//     not, which opens a gap of non-core pixels along every edge;
//  3. core pixels within R pixels of each other join (union-find) when each lies on the
//     other's plane (distance scaled with range), they are no farther apart than the pixel
//     footprint allows and their normals agree: faces;
//  4. faces that meet across a gap of at most 2R + 3 pixels join when their junction is convex
//     or flat and continuous in 3D (the faces of one part), not when it is concave (a part
//     lying on or against another; Stein et al., "Object partitioning using local convexity",
//     CVPR 2014, on the pixel grid);
//  5. the other foreground pixels take the segment of the nearest core pixel in their window
//     whose plane they lie on; segments under min_segment_pixels are dropped; labels by size.
#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <numeric>
#include <vector>

#include "absl/strings/str_cat.h"
#include "services/perception/core/segmenter.h"

namespace cell::perception {
namespace {

constexpr int kMinWindowPoints = 5;
constexpr float kMinViewCos = 0.3f;     // core planes face the camera within ~72 deg
constexpr float kConcave = -0.15f;      // (n_p - n_q)·(p - q)/|p - q| below this: concave
constexpr int kMinJunctionVotes = 3;    // samples of a junction before faces join
constexpr float kJoinFraction = 0.75f;  // convex-or-flat share of a junction's samples

struct UnionFind {
  std::vector<int> parent;
  explicit UnionFind(int n) : parent(n) { std::iota(parent.begin(), parent.end(), 0); }
  int Find(int a) {
    while (parent[a] != a) {
      parent[a] = parent[parent[a]];
      a = parent[a];
    }
    return a;
  }
  void Union(int a, int b) {
    a = Find(a);
    b = Find(b);
    if (a != b) parent[std::max(a, b)] = std::min(a, b);
  }
};

// Per-pixel plane of the window: unit normal (toward the camera) and rms residual (infinite
// where the window has fewer than kMinWindowPoints points).
struct LocalPlanes {
  std::vector<Eigen::Vector3f> normal;
  std::vector<float> rms;
};

LocalPlanes FitLocalPlanes(const OrganizedCloud& cloud, const std::vector<uint8_t>& mask, int r) {
  const int w = cloud.width, h = cloud.height;
  const size_t n = static_cast<size_t>(w) * h;
  LocalPlanes out;
  out.normal.assign(n, Eigen::Vector3f::Zero());
  out.rms.assign(n, std::numeric_limits<float>::infinity());
  // Moments of the points relative to the camera: 1, x, y, z, xx, xy, xz, yy, yz, zz.
  using Moments = Eigen::Matrix<double, 10, 1>;
  auto moments = [&](size_t i) {
    const Eigen::Vector3d p = (cloud.points[i] - cloud.camera_B).cast<double>();
    Moments m;
    m << 1, p.x(), p.y(), p.z(), p.x() * p.x(), p.x() * p.y(), p.x() * p.z(), p.y() * p.y(),
        p.y() * p.z(), p.z() * p.z();
    return m;
  };
  // Column sums over the rows [v - r, v + r], updated row by row; a running sum along u.
  std::vector<Moments> column(w, Moments::Zero());
  auto add_row = [&](int v, double sign) {
    if (v < 0 || v >= h) return;
    for (int u = 0; u < w; ++u) {
      const size_t i = static_cast<size_t>(v) * w + u;
      if (mask[i]) column[u] += sign * moments(i);
    }
  };
  for (int v = 0; v < r && v < h; ++v) add_row(v, 1.0);
  for (int v = 0; v < h; ++v) {
    add_row(v + r, 1.0);
    add_row(v - r - 1, -1.0);
    Moments s = Moments::Zero();
    for (int u = 0; u < r && u < w; ++u) s += column[u];
    for (int u = 0; u < w; ++u) {
      if (u + r < w) s += column[u + r];
      if (u - r - 1 >= 0) s -= column[u - r - 1];
      const size_t i = static_cast<size_t>(v) * w + u;
      if (!mask[i] || s[0] < kMinWindowPoints - 0.5) continue;
      const double k = 1.0 / s[0];
      const Eigen::Vector3d m = s.segment<3>(1) * k;
      const double c00 = s[4] * k - m.x() * m.x(), c01 = s[5] * k - m.x() * m.y();
      const double c02 = s[6] * k - m.x() * m.z(), c11 = s[7] * k - m.y() * m.y();
      const double c12 = s[8] * k - m.y() * m.z(), c22 = s[9] * k - m.z() * m.z();
      // Normal: two steps of inverse iteration (the adjugate) from the viewing ray; the
      // smallest eigenvalue is far below the others on a plane, so it converges at once.
      Eigen::Matrix3d C, A;
      C << c00, c01, c02, c01, c11, c12, c02, c12, c22;
      A << c11 * c22 - c12 * c12, c02 * c12 - c01 * c22, c01 * c12 - c02 * c11,  //
          c02 * c12 - c01 * c22, c00 * c22 - c02 * c02, c01 * c02 - c00 * c12,   //
          c01 * c12 - c02 * c11, c01 * c02 - c00 * c12, c00 * c11 - c01 * c01;
      Eigen::Vector3d nrm = (cloud.points[i] - cloud.camera_B).cast<double>();
      bool ok = true;
      for (int it = 0; it < 2 && ok; ++it) {
        nrm = A * nrm;
        const double len = nrm.norm();
        ok = len > 1e-300;
        if (ok) nrm /= len;
      }
      if (!ok) continue;
      if (nrm.dot(m) > 0) nrm = -nrm;  // toward the camera (the origin of these coordinates)
      out.normal[i] = nrm.cast<float>();
      out.rms[i] = static_cast<float>(std::sqrt(std::max(nrm.dot(C * nrm), 0.0)));
    }
  }
  return out;
}

// Pixel offsets of a (2R+1)² window sorted by distance (nearest first).
std::vector<std::pair<int, int>> SortedOffsets(int R, bool forward_half) {
  std::vector<std::pair<int, int>> out;
  for (int dv = forward_half ? 0 : -R; dv <= R; ++dv) {
    for (int du = -R; du <= R; ++du) {
      if (du == 0 && dv == 0) continue;
      if (forward_half && dv == 0 && du < 0) continue;
      out.push_back({du, dv});
    }
  }
  std::stable_sort(out.begin(), out.end(), [](const auto& a, const auto& b) {
    return a.first * a.first + a.second * a.second < b.first * b.first + b.second * b.second;
  });
  return out;
}

class GeometricSegmenter final : public Segmenter {
 public:
  explicit GeometricSegmenter(const GeometricSegmenterParams& p) : p_(p) {}
  std::string name() const override { return "geometric"; }

  absl::StatusOr<Segmentation> Segment(const SegmentationInput& input) const override {
    if (input.cloud == nullptr) return absl::InvalidArgumentError("cloud is required");
    const OrganizedCloud& cloud = *input.cloud;
    const int w = cloud.width, h = cloud.height;
    const size_t n = static_cast<size_t>(std::max(w, 0)) * std::max(h, 0);
    if (w < 1 || h < 1 || cloud.points.size() != n || cloud.valid.size() != n) {
      return absl::InvalidArgumentError(
          absl::StrCat("cloud ", w, "x", h, " has ", cloud.points.size(), " points and ",
                       cloud.valid.size(), " valid flags; expected width x height of each"));
    }
    if (input.foreground != nullptr && input.foreground->size() != n) {
      return absl::InvalidArgumentError(
          absl::StrCat("foreground has ", input.foreground->size(), " values; expected ", n));
    }
    if (input.image != nullptr && (input.image->width != w || input.image->height != h)) {
      return absl::InvalidArgumentError(absl::StrCat("image ", input.image->width, "x",
                                                     input.image->height,
                                                     " differs from the cloud ", w, "x", h));
    }
    std::vector<uint8_t> mask(n, 0);
    for (size_t i = 0; i < n; ++i) {
      mask[i] = cloud.valid[i] && (input.foreground == nullptr || (*input.foreground)[i]) &&
                cloud.points[i].allFinite();
    }
    const int R = std::clamp(p_.hole_bridge_pixels + 1, 1, 16);
    const LocalPlanes planes = FitLocalPlanes(cloud, mask, R);
    const float focal = cloud.focal_px > 0 ? cloud.focal_px : EstimateFocal(cloud);

    // Core pixels.
    std::vector<int> core_index(n, -1), cores;
    for (size_t i = 0; i < n; ++i) {
      if (!mask[i] || !(planes.rms[i] < PlanarLimit(Range(cloud, i)))) continue;
      const Eigen::Vector3f ray = (cloud.points[i] - cloud.camera_B).normalized();
      if (!(std::abs(planes.normal[i].dot(ray)) >= kMinViewCos)) continue;
      core_index[i] = static_cast<int>(cores.size());
      cores.push_back(static_cast<int>(i));
    }
    UnionFind faces = LinkFaces(cloud, planes, cores, core_index, R, focal);
    JoinConvexFaces(cloud, planes, cores, core_index, R, focal, faces);

    // Segment (root core) per pixel: cores by union-find, the others by their nearest core
    // whose plane they lie on.
    std::vector<int> root(n, -1);
    for (size_t c = 0; c < cores.size(); ++c) root[cores[c]] = faces.Find(static_cast<int>(c));
    const std::vector<std::pair<int, int>> window = SortedOffsets(R, false);
    for (size_t i = 0; i < n; ++i) {
      if (!mask[i] || core_index[i] >= 0) continue;
      const int u = static_cast<int>(i % w), v = static_cast<int>(i / w);
      const float tol = JumpLimit(Range(cloud, i));
      for (const auto& [du, dv] : window) {
        const int uu = u + du, vv = v + dv;
        if (uu < 0 || vv < 0 || uu >= w || vv >= h) continue;
        const int j = vv * w + uu;
        if (core_index[j] < 0) continue;
        if (std::abs(planes.normal[j].dot(cloud.points[i] - cloud.points[j])) > tol) continue;
        root[i] = root[j];
        break;
      }
    }
    return Label(root, w, h, cores.size());
  }

 private:
  // Step 3: faces from core pixels on each other's planes.
  UnionFind LinkFaces(const OrganizedCloud& cloud, const LocalPlanes& planes,
                      const std::vector<int>& cores, const std::vector<int>& core_index, int R,
                      float focal) const {
    const int w = cloud.width, h = cloud.height;
    const float cos_max = std::cos(p_.max_normal_angle);
    const std::vector<std::pair<int, int>> forward = SortedOffsets(R, true);
    constexpr int kEnoughLinks = 4;  // nearest links first; more add nothing to connectivity
    UnionFind uf(static_cast<int>(cores.size()));
    for (size_t c = 0; c < cores.size(); ++c) {
      const int i = cores[c];
      const int u = i % w, v = i / w;
      const Eigen::Vector3f& p = cloud.points[i];
      const Eigen::Vector3f& np = planes.normal[i];
      const float range = Range(cloud, i), tol = JumpLimit(range);
      // Points k pixels apart are at most k footprints apart on a surface tilted up to ~72 deg
      // from the view (1 / kMinViewCos pixel widths per pixel), plus the tolerance.
      const float footprint = range / (focal * kMinViewCos) + tol;
      int links = 0;
      for (const auto& [du, dv] : forward) {
        const int uu = u + du, vv = v + dv;
        if (uu < 0 || uu >= w || vv >= h) continue;
        const int j = vv * w + uu;
        const int cj = core_index[j];
        if (cj < 0) continue;
        const Eigen::Vector3f d = cloud.points[j] - p;
        const Eigen::Vector3f& nq = planes.normal[j];
        const float reach = footprint * static_cast<float>(std::max(std::abs(du), dv));
        if (d.squaredNorm() > reach * reach || std::abs(np.dot(d)) > tol ||
            std::abs(nq.dot(d)) > tol || np.dot(nq) < cos_max) {
          continue;
        }
        uf.Union(static_cast<int>(c), cj);
        if (++links >= kEnoughLinks) break;
      }
    }
    return uf;
  }

  // Step 4: faces meeting across the gap of non-core pixels along an edge join when the
  // junction is convex or flat (and continuous), not when it is concave.
  void JoinConvexFaces(const OrganizedCloud& cloud, const LocalPlanes& planes,
                       const std::vector<int>& cores, const std::vector<int>& core_index, int R,
                       float focal, UnionFind& faces) const {
    const int w = cloud.width, h = cloud.height;
    const int reach_px = 2 * R + 3;
    constexpr int kDirs[4][2] = {{1, 0}, {0, 1}, {1, 1}, {-1, 1}};
    struct Votes {
      int join = 0, total = 0;
    };
    std::map<std::pair<int, int>, Votes> junctions;
    for (size_t c = 0; c < cores.size(); ++c) {
      const int i = cores[c];
      const int u = i % w, v = i / w;
      if ((u + v) % 2 != 0) continue;  // every other pixel samples enough
      const int fi = faces.Find(static_cast<int>(c));
      const Eigen::Vector3f& p = cloud.points[i];
      const float range = Range(cloud, i), tol = JumpLimit(range);
      for (const auto& dir : kDirs) {
        // The first core pixel along the direction; a junction sample when it is another face.
        for (int k = 1; k <= reach_px; ++k) {
          const int uu = u + k * dir[0], vv = v + k * dir[1];
          if (uu < 0 || uu >= w || vv >= h) break;
          const int j = vv * w + uu;
          const int cj = core_index[j];
          if (cj < 0) continue;
          const int fj = faces.Find(cj);
          if (fj == fi) break;
          const Eigen::Vector3f d = p - cloud.points[j];
          const float dist = d.norm();
          const float pixels = static_cast<float>(std::max(std::abs(k * dir[0]), k * dir[1]));
          if (!(dist <= pixels * (range / (focal * kMinViewCos)) + tol)) break;  // a step
          const float convexity = (planes.normal[i] - planes.normal[j]).dot(d) / dist;
          Votes& votes = junctions[{std::min(fi, fj), std::max(fi, fj)}];
          ++votes.total;
          if (convexity > kConcave) ++votes.join;
          break;
        }
      }
    }
    for (const auto& [pair, votes] : junctions) {
      if (votes.join >= kMinJunctionVotes &&
          static_cast<float>(votes.join) >= kJoinFraction * static_cast<float>(votes.total)) {
        faces.Union(pair.first, pair.second);
      }
    }
  }

  // Step 5: sizes, the small dropped, labels 1.. by size (ties by first pixel).
  Segmentation Label(const std::vector<int>& root, int w, int h, size_t roots) const {
    const size_t n = root.size();
    std::vector<int> size(roots, 0), first(roots, -1);
    for (size_t i = 0; i < n; ++i) {
      if (root[i] < 0) continue;
      if (size[root[i]]++ == 0) first[root[i]] = static_cast<int>(i);
    }
    std::vector<int> order;
    for (size_t c = 0; c < roots; ++c) {
      if (size[c] >= std::max(p_.min_segment_pixels, 1)) order.push_back(static_cast<int>(c));
    }
    std::sort(order.begin(), order.end(), [&](int a, int b) {
      return size[a] != size[b] ? size[a] > size[b] : first[a] < first[b];
    });
    std::vector<int> label(roots, 0);
    for (size_t k = 0; k < order.size(); ++k) label[order[k]] = static_cast<int>(k) + 1;
    Segmentation out;
    out.width = w;
    out.height = h;
    out.count = static_cast<int>(order.size());
    out.labels.assign(n, 0);
    for (size_t i = 0; i < n; ++i) {
      if (root[i] >= 0) out.labels[i] = label[root[i]];
    }
    return out;
  }

  // Focal length (px) from the angles between the rays of horizontally adjacent valid points.
  static float EstimateFocal(const OrganizedCloud& cloud) {
    std::vector<float> f;
    const size_t n = cloud.points.size();
    for (size_t i = 0; i + 1 < n && f.size() < 2000; i += 97) {
      if (!cloud.valid[i] || !cloud.valid[i + 1] || (i + 1) % cloud.width == 0) continue;
      const Eigen::Vector3f a = (cloud.points[i] - cloud.camera_B).normalized();
      const Eigen::Vector3f b = (cloud.points[i + 1] - cloud.camera_B).normalized();
      const float angle = std::acos(std::clamp(a.dot(b), -1.0f, 1.0f));
      if (angle > 1e-5f) f.push_back(1.0f / angle);
    }
    if (f.empty()) return 500.0f;
    std::nth_element(f.begin(), f.begin() + f.size() / 2, f.end());
    return f[f.size() / 2];
  }
  static float Range(const OrganizedCloud& cloud, size_t i) {
    return std::max((cloud.points[i] - cloud.camera_B).norm(), 0.2f);
  }
  // Plane distance allowed between joined pixels: max_depth_jump at 1 m, scaled with range.
  float JumpLimit(float range) const { return p_.max_depth_jump * range; }
  // A window is planar when its rms residual is within 1.5 sigma of the depth noise
  // (structured-light noise grows with range²: ~1.2 mm at 1 m) plus 0.1 mm.
  static float PlanarLimit(float range) { return 0.0001f + 1.5f * 0.0012f * range * range; }

  GeometricSegmenterParams p_;
};

}  // namespace

std::unique_ptr<Segmenter> MakeGeometricSegmenter(const GeometricSegmenterParams& params) {
  return std::make_unique<GeometricSegmenter>(params);
}

}  // namespace cell::perception
