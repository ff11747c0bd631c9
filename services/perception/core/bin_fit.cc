// RefineBin: planar refinement (x, y, yaw about the bin's z, and z) of the bin pose by
// robust point-to-plane alignment of its inner surfaces (floor, four inner walls, rim tops) to
// the cloud. Points are matched only to a surface whose normal agrees with theirs and lie in
// its extent; Tukey weights with a scale that shrinks over the iterations ignore the parts,
// which cover much of the floor, and the dented wall segment. Translations start at the mode of
// each surface's offset histogram, so that a prior off by centimetres is not pulled by parts.
#include <algorithm>
#include <array>
#include <cmath>
#include <string>
#include <vector>

#include "Eigen/Dense"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "services/perception/core/scene.h"

namespace cell::perception {
namespace {

enum Surface { kFloor, kWallPx, kWallNx, kWallPy, kWallNy, kRimPx, kRimNx, kRimPy, kRimNy, kCount };
constexpr const char* kNames[kCount] = {"floor",  "+x wall", "-x wall", "+y wall", "-y wall",
                                        "+x rim", "-x rim",  "+y rim",  "-y rim"};

constexpr int kStride = 2;              // pixels used: every second row and column
constexpr double kSearch = 0.05;        // m, how far from the prior a surface is looked for
constexpr double kNormalCos = 0.8;      // normal agreement with the surface (37 deg)
constexpr int kMinSurfacePoints = 150;  // per direction (x walls, y walls, floor or rim)
constexpr int kExtraIterations = 60;
constexpr double kNoiseAt1m = 0.0012;  // m, depth sigma at 1 m (structured light, ~range²)
constexpr double kScales[] = {0.02,   0.012, 0.008, 0.006, 0.005, 0.004,
                              0.0035, 0.003, 0.003, 0.003, 0.003, 0.003};

struct Geometry {
  double a, b, h, t;  // half inner sizes, wall height, wall thickness
};

struct Sample {
  Eigen::Vector3d p, n;  // in the current bin frame
};

Eigen::Isometry3d Planar(double dx, double dy, double dz, double yaw) {
  Eigen::Isometry3d d = Eigen::Isometry3d::Identity();
  d.linear() = Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()).matrix();
  d.translation() = Eigen::Vector3d(dx, dy, dz);
  return d;
}

// The surface a point belongs to within `margin` (m) of the surfaces' extents, with its signed
// residual, or -1: the one with the smallest |residual| among those whose normal agrees.
int Match(const Sample& s, const Geometry& g, double margin, double gate, double* residual) {
  const Eigen::Vector3d& p = s.p;
  const Eigen::Vector3d& n = s.n;
  int best = -1;
  double best_r = gate;
  auto consider = [&](int surface, double r) {
    if (std::abs(r) < std::abs(best_r)) {
      best = surface;
      best_r = r;
    }
  };
  const bool in_x = std::abs(p.x()) < g.a + margin, in_y = std::abs(p.y()) < g.b + margin;
  if (n.z() > kNormalCos) {
    if (in_x && in_y) consider(kFloor, p.z());
    const double rz = p.z() - g.h;
    if (in_y && std::abs(p.x()) > g.a - margin && std::abs(p.x()) < g.a + g.t + margin) {
      consider(p.x() > 0 ? kRimPx : kRimNx, rz);
    }
    if (in_x && std::abs(p.y()) > g.b - margin && std::abs(p.y()) < g.b + g.t + margin) {
      consider(p.y() > 0 ? kRimPy : kRimNy, rz);
    }
  }
  const bool in_z = p.z() > -margin && p.z() < g.h + margin;
  if (in_z && in_y && -n.x() > kNormalCos) consider(kWallPx, p.x() - g.a);
  if (in_z && in_y && n.x() > kNormalCos) consider(kWallNx, p.x() + g.a);
  if (in_z && in_x && -n.y() > kNormalCos) consider(kWallPy, p.y() - g.b);
  if (in_z && in_x && n.y() > kNormalCos) consider(kWallNy, p.y() + g.b);
  *residual = best_r;
  return best;
}

// Mode of `values` in [-range, range] with bins of `bin` m (smoothed 1-2-1); NaN when empty.
double Mode(const std::vector<double>& values, double range, double bin) {
  const int nb = static_cast<int>(std::ceil(2 * range / bin));
  std::vector<double> hist(nb + 2, 0.0);
  for (double v : values) {
    const int k = static_cast<int>((v + range) / bin);
    if (k >= 0 && k < nb) hist[k + 1] += 1;
  }
  int best = -1;
  double best_v = 0;
  for (int k = 1; k <= nb; ++k) {
    const double s = hist[k - 1] + 2 * hist[k] + hist[k + 1];
    if (s > best_v) {
      best_v = s;
      best = k - 1;
    }
  }
  return best < 0 ? std::nan("") : -range + (best + 0.5) * bin;
}

// Peak height of the smoothed histogram (2 mm bins over +-kSearch) of the wall points' offsets
// from their walls after turning them by -yaw: x walls and y walls each, summed. Sharp peaks =
// walls straight.
double WallPeaks(const std::vector<Eigen::Vector3d>& wall_points, const std::vector<int>& walls,
                 const Geometry& g, double yaw) {
  constexpr double kBin = 0.002;
  constexpr int kBins = static_cast<int>(2 * kSearch / kBin) + 2;
  std::array<std::array<double, kBins>, 2> hist{};
  const double c = std::cos(yaw), s = std::sin(yaw);
  for (size_t i = 0; i < wall_points.size(); ++i) {
    const Eigen::Vector3d& p = wall_points[i];
    const int k = walls[i];
    const bool x_wall = k == kWallPx || k == kWallNx;
    const double coord = x_wall ? c * p.x() + s * p.y() : -s * p.x() + c * p.y();
    const double wall = k == kWallPx ? g.a : k == kWallNx ? -g.a : k == kWallPy ? g.b : -g.b;
    const int bin = static_cast<int>(std::floor((coord - wall + kSearch) / kBin)) + 1;
    if (bin >= 1 && bin < kBins - 1) hist[x_wall ? 0 : 1][bin] += 1;
  }
  double total = 0;
  for (const auto& h : hist) {
    double best = 0;
    for (int b = 1; b + 1 < kBins; ++b) best = std::max(best, h[b - 1] + 2 * h[b] + h[b + 1]);
    total += best;
  }
  return total;
}

// Initial pose change (dx, dy, dz, yaw): the yaw that makes the walls straightest (a search
// over +-5 deg, then finer), then x from the x walls, y from the y walls and z from the floor
// and rims, each the mode of the points' offsets (one histogram per direction).
Eigen::Vector4d InitialPose(std::vector<Sample>& samples, const Geometry& g) {
  std::vector<Eigen::Vector3d> wall_points;
  std::vector<int> walls;
  for (const Sample& s : samples) {
    double r;
    const int k = Match(s, g, kSearch, kSearch, &r);
    if (k < kWallPx || k > kWallNy || s.p.z() < 0.03 || s.p.z() > g.h - 0.005) continue;
    wall_points.push_back(s.p);
    walls.push_back(k);
  }
  double yaw = 0;
  if (static_cast<int>(wall_points.size()) >= kMinSurfacePoints) {
    double best = -1;
    for (double step : {0.25, 0.05, 0.01}) {  // degrees
      const double centre = yaw, span = step == 0.25 ? 5.0 : step * 5;
      for (double a = -span; a <= span + 1e-9; a += step) {
        const double candidate = centre + a * M_PI / 180;
        const double peaks = WallPeaks(wall_points, walls, g, candidate);
        if (peaks > best) {
          best = peaks;
          yaw = candidate;
        }
      }
    }
  }
  const Eigen::Matrix3d R = Eigen::AngleAxisd(-yaw, Eigen::Vector3d::UnitZ()).matrix();
  for (Sample& s : samples) {
    s.p = R * s.p;
    s.n = R * s.n;
  }
  std::array<std::vector<double>, 3> offsets;
  for (const Sample& s : samples) {
    double r;
    const int k = Match(s, g, kSearch, kSearch, &r);
    if (k < 0) continue;
    // Wall points well above the floor (parts lean on the walls' feet).
    const bool wall = k >= kWallPx && k <= kWallNy;
    if (wall && (s.p.z() < 0.03 || s.p.z() > g.h - 0.005)) continue;
    offsets[k == kWallPx || k == kWallNx ? 0 : k == kWallPy || k == kWallNy ? 1 : 2].push_back(r);
  }
  Eigen::Vector4d d(0, 0, 0, yaw);
  for (int axis = 0; axis < 3; ++axis) {
    if (static_cast<int>(offsets[axis].size()) >= kMinSurfacePoints) {
      d[axis] = Mode(offsets[axis], kSearch, 0.003);
    }
  }
  return d;
}

}  // namespace

BinFit RefineBin(const OrganizedCloud& cloud, const BinRegion& prior) {
  BinFit fit;
  fit.X_B_bin = prior.X_B_bin;
  const Geometry g{prior.inner_size.x() / 2, prior.inner_size.y() / 2, prior.inner_size.z(),
                   std::max(prior.wall_thickness, 0.0)};
  if (!(g.a > 0 && g.b > 0 && g.h > 0) || !prior.X_B_bin.matrix().allFinite()) {
    fit.message =
        absl::StrCat("bin inner_size (", prior.inner_size.x(), ", ", prior.inner_size.y(), ", ",
                     prior.inner_size.z(), ") must be positive and its pose finite: prior kept");
    return fit;
  }
  const size_t n = static_cast<size_t>(cloud.width) * cloud.height;
  if (cloud.points.size() != n || cloud.normals.size() != n || cloud.valid.size() != n || n == 0) {
    fit.message = "empty or inconsistent cloud: prior kept";
    return fit;
  }
  // Samples in the prior bin frame, inside the bin's volume grown by the search distance.
  const Eigen::Isometry3d X_bin_B = prior.X_B_bin.inverse();
  std::vector<Sample> samples;
  double range_sum = 0;
  samples.reserve(n / (kStride * kStride));
  for (int v = 0; v < cloud.height; v += kStride) {
    for (int u = 0; u < cloud.width; u += kStride) {
      const size_t i = static_cast<size_t>(v) * cloud.width + u;
      if (!cloud.valid[i] || !cloud.normals[i].allFinite()) continue;
      const Eigen::Vector3d p = X_bin_B * cloud.points[i].cast<double>();
      if (std::abs(p.x()) > g.a + g.t + kSearch || std::abs(p.y()) > g.b + g.t + kSearch ||
          p.z() < -kSearch || p.z() > g.h + kSearch) {
        continue;
      }
      samples.push_back({p, X_bin_B.linear() * cloud.normals[i].cast<double>()});
      range_sum += (cloud.points[i] - cloud.camera_B).norm();
    }
  }

  // Start: yaw and translation from modes (InitialPose turns the samples by the yaw).
  const Eigen::Vector4d d0 = InitialPose(samples, g);
  Eigen::Isometry3d X_prior_cur = Planar(0, 0, 0, d0[3]);
  auto move = [&](const Eigen::Isometry3d& step) {
    const Eigen::Isometry3d inv = step.inverse();
    for (Sample& s : samples) {
      s.p = inv * s.p;
      s.n = inv.linear() * s.n;
    }
  };
  const Eigen::Isometry3d shift = Planar(d0[0], d0[1], d0[2], 0.0);
  X_prior_cur = X_prior_cur * shift;
  move(shift);

  // Gauss-Newton on (dx, dy, dz, yaw) with Tukey weights, shrinking scale.
  std::array<int, kCount> counts{};
  Eigen::Matrix4d H = Eigen::Matrix4d::Zero();
  double sum_r2 = 0;
  int inliers = 0;
  // The schedule, then more steps at the last scale until the steps are negligible (few wall
  // points converge slowly: x and yaw are coupled).
  constexpr int kSchedule = sizeof(kScales) / sizeof(kScales[0]);
  for (int iteration = 0; iteration < kSchedule + kExtraIterations; ++iteration) {
    const double c = kScales[std::min(iteration, kSchedule - 1)];
    H.setZero();
    Eigen::Vector4d rhs = Eigen::Vector4d::Zero();
    counts.fill(0);
    sum_r2 = 0;
    inliers = 0;
    const double margin = std::max(2 * c, 0.006);
    for (const Sample& s : samples) {
      double r;
      const int k = Match(s, g, margin, c, &r);
      if (k < 0) continue;
      const double u = r / c, w = (1 - u * u) * (1 - u * u);
      Eigen::Vector4d J;
      if (k == kFloor || k >= kRimPx) {
        J << 0, 0, -1, 0;
      } else if (k == kWallPx || k == kWallNx) {
        J << -1, 0, 0, s.p.y();
      } else {
        J << 0, -1, 0, -s.p.x();
      }
      H += w * J * J.transpose();
      rhs -= w * J * r;
      ++counts[k];
      sum_r2 += r * r;
      ++inliers;
    }
    const int x_walls = counts[kWallPx] + counts[kWallNx] + counts[kRimPx] + counts[kRimNx];
    const int y_walls = counts[kWallPy] + counts[kWallNy] + counts[kRimPy] + counts[kRimNy];
    // Unseen directions are held (a tiny damping keeps the system solvable).
    Eigen::Matrix4d A = H + 1e-9 * Eigen::Matrix4d::Identity();
    if (x_walls < kMinSurfacePoints) A(0, 0) += 1e6;
    if (y_walls < kMinSurfacePoints) A(1, 1) += 1e6;
    if (x_walls < kMinSurfacePoints && y_walls < kMinSurfacePoints) A(3, 3) += 1e6;
    const Eigen::Vector4d delta = A.ldlt().solve(rhs);
    if (!delta.allFinite()) break;
    const Eigen::Isometry3d step = Planar(delta[0], delta[1], delta[2], delta[3]);
    X_prior_cur = X_prior_cur * step;
    move(step);
    if (iteration >= kSchedule - 1 && delta.head<3>().norm() < 1e-6 && std::abs(delta[3]) < 2e-6) {
      break;
    }
  }

  const int x_walls = counts[kWallPx] + counts[kWallNx];
  const int y_walls = counts[kWallPy] + counts[kWallNy];
  const int rims = counts[kRimPx] + counts[kRimNx] + counts[kRimPy] + counts[kRimNy];
  std::string seen;
  for (int k = 0; k < kCount; ++k) {
    if (counts[k] > 0) absl::StrAppend(&seen, seen.empty() ? "" : ", ", kNames[k], " ", counts[k]);
  }
  if (seen.empty()) seen = "nothing";
  fit.inliers = inliers;
  fit.rmse = inliers > 0 ? std::sqrt(sum_r2 / inliers) : 0.0;
  fit.floor_seen = counts[kFloor] >= kMinSurfacePoints;
  const Eigen::Vector3d moved = X_prior_cur.translation();
  const double yaw = std::atan2(X_prior_cur.linear()(1, 0), X_prior_cur.linear()(0, 0));
  if (fit.floor_seen) fit.floor_offset = moved.z();
  fit.x_refined = x_walls + counts[kRimPx] + counts[kRimNx] >= kMinSurfacePoints;
  fit.y_refined = y_walls + counts[kRimPy] + counts[kRimNy] >= kMinSurfacePoints;
  std::string missing;
  if (!fit.x_refined && !fit.y_refined) missing = "no wall";
  if (counts[kFloor] + rims < kMinSurfacePoints) {
    absl::StrAppend(&missing, missing.empty() ? "" : " and ", "neither the floor nor a rim");
  }
  // Yaw needs lever arm: its standard deviation from the normal equations.
  const double sigma = std::max(fit.rmse, 0.0005);
  const double yaw_sd =
      sigma * std::sqrt(std::max((H + 1e-12 * Eigen::Matrix4d::Identity()).inverse()(3, 3), 0.0));
  if (missing.empty() && !(yaw_sd < 0.0005)) missing = "not enough wall length for the yaw";
  if (!missing.empty()) {
    fit.x_refined = fit.y_refined = false;
    fit.message = absl::StrCat("too little of the bin in view (", seen, " inliers: ", missing,
                               "): prior kept");
    return fit;
  }
  // A wrong fit (walls matched to a dent or to parts) leaves residuals above the depth noise
  // (sigma = 1.2 mm at 1 m, growing with range²).
  const double range = samples.empty() ? 0.0 : range_sum / samples.size();
  const double rmse_limit = 0.0001 + 1.1 * kNoiseAt1m * range * range;
  if (fit.rmse > rmse_limit) {
    fit.x_refined = fit.y_refined = false;
    fit.message = absl::StrFormat(
        "inconsistent fit (%s inliers; rmse %.2f mm above the %.2f mm the depth noise allows at "
        "%.2f m): prior kept",
        seen.c_str(), fit.rmse * 1e3, rmse_limit * 1e3, range);
    return fit;
  }
  if (moved.head<2>().norm() > 0.08 || std::abs(moved.z()) > 0.05 || std::abs(yaw) > 0.14) {
    fit.x_refined = fit.y_refined = false;
    fit.message = absl::StrFormat(
        "fit moved %.1f mm, %.2f deg from the prior, beyond what a prior allows: prior kept",
        moved.norm() * 1e3, yaw * 180 / M_PI);
    return fit;
  }
  fit.X_B_bin = prior.X_B_bin * X_prior_cur;
  fit.refined = true;
  fit.message =
      absl::StrFormat("%s; %d inliers, rmse %.2f mm; moved %.1f mm, %.2f deg%s", seen.c_str(),
                      inliers, fit.rmse * 1e3, moved.norm() * 1e3, yaw * 180 / M_PI,
                      fit.x_refined && fit.y_refined ? ""
                      : fit.x_refined                ? "; y held at the prior (no y wall in view)"
                                                     : "; x held at the prior (no x wall in view)");
  return fit;
}

}  // namespace cell::perception
