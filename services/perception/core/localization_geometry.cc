// The geometry method: the fixture (plate, locating pins and the marker plates on it) sampled
// from the cell description's shapes, point-to-plane ICP (Chen & Medioni 1992, linearized as in
// Low 2004, with the model's exact normals) against the depth cloud cropped around the prior,
// from several starts; the bin from RefineBin. Self-contained (a voxel grid for the
// correspondences) so that it does not wait for the shared ICP of cloud.h / refine.h.
#include <algorithm>
#include <cmath>
#include <random>
#include <unordered_map>

#include "absl/strings/str_cat.h"
#include "services/common/core/status_macros.h"
#include "services/perception/core/localization_internal.h"

namespace cell::perception::internal {
namespace {

struct ModelCloud {
  std::vector<Eigen::Vector3d> points, normals;  // in the target frame
};

bool InsideShape(const model::Shape& s, const Eigen::Vector3d& p) {
  switch (s.type) {
    case model::ShapeType::kBox:
      return (p.cwiseAbs().array() < 0.5 * s.size.array()).all();
    case model::ShapeType::kCylinder:
      return std::abs(p.z()) < 0.5 * s.length && p.head<2>().norm() < s.radius;
    case model::ShapeType::kSphere:
      return p.norm() < s.radius;
    default:
      return false;
  }
}

// Area-uniform samples (fixed seed) of the shapes of `solids` (poses X_target_solid), leaving out
// surface that another shape covers (the point just outside it lies inside another shape).
absl::StatusOr<ModelCloud> SampleModel(
    const std::vector<std::pair<const model::Solid*, Eigen::Isometry3d>>& solids, double spacing) {
  struct Placed {
    const model::Shape* shape;
    Eigen::Isometry3d X_shape_target;
  };
  std::vector<Placed> placed;
  for (const auto& [solid, X_target_solid] : solids) {
    for (const model::PlacedShape& s : solid->shapes) {
      placed.push_back({&s.shape, (X_target_solid * s.X_parent_shape).inverse()});
    }
  }
  ModelCloud out;
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u01(0.0, 1.0);
  size_t shape_index = 0;
  for (const auto& [solid, X_target_solid] : solids) {
    for (const model::PlacedShape& s : solid->shapes) {
      const size_t self = shape_index++;
      CELL_ASSIGN_OR_RETURN(const model::TriangleMesh mesh, model::Tessellate(s.shape, 48));
      const Eigen::Isometry3d X = X_target_solid * s.X_parent_shape;
      for (const Eigen::Vector3i& tri : mesh.triangles) {
        const Eigen::Vector3d a = X * mesh.vertices[tri[0]].cast<double>();
        const Eigen::Vector3d b = X * mesh.vertices[tri[1]].cast<double>();
        const Eigen::Vector3d c = X * mesh.vertices[tri[2]].cast<double>();
        const Eigen::Vector3d cross = (b - a).cross(c - a);
        const double area = 0.5 * cross.norm();
        if (!(area > 0.0)) continue;
        const Eigen::Vector3d n = cross.normalized();
        const double expected = area / (spacing * spacing);
        int count = static_cast<int>(expected);
        if (u01(rng) < expected - count) ++count;
        for (int i = 0; i < count; ++i) {
          double r1 = u01(rng), r2 = u01(rng);
          if (r1 + r2 > 1.0) {
            r1 = 1.0 - r1;
            r2 = 1.0 - r2;
          }
          const Eigen::Vector3d p = a + r1 * (b - a) + r2 * (c - a);
          const Eigen::Vector3d outside = p + 0.0005 * n;
          bool covered = false;
          for (size_t k = 0; k < placed.size() && !covered; ++k) {
            covered =
                k != self && InsideShape(*placed[k].shape, placed[k].X_shape_target * outside);
          }
          if (covered) continue;
          out.points.push_back(p);
          out.normals.push_back(n);
        }
      }
    }
  }
  return out;
}

// Scene points and normals (B) in a voxel hash for radius queries.
class SceneGrid {
 public:
  SceneGrid(std::vector<Eigen::Vector3d> points, std::vector<Eigen::Vector3d> normals, double voxel)
      : points_(std::move(points)), normals_(std::move(normals)), inv_(1.0 / voxel) {
    for (size_t i = 0; i < points_.size(); ++i) cells_[Key(Cell(points_[i]))].push_back(i);
  }
  size_t size() const { return points_.size(); }
  const Eigen::Vector3d& point(size_t i) const { return points_[i]; }
  const Eigen::Vector3d& normal(size_t i) const { return normals_[i]; }

  // Nearest point within `radius` whose normal (when known) agrees with `n` (|cos| > min_cos);
  // -1 when none.
  int Nearest(const Eigen::Vector3d& p, const Eigen::Vector3d& n, double radius,
              double min_cos) const {
    // The 27 voxels around p: every point within one voxel edge (and some farther).
    const Eigen::Vector3i c = Cell(p);
    constexpr int reach = 1;
    double best = radius * radius;
    int out = -1;
    for (int dx = -reach; dx <= reach; ++dx) {
      for (int dy = -reach; dy <= reach; ++dy) {
        for (int dz = -reach; dz <= reach; ++dz) {
          auto it = cells_.find(Key(c + Eigen::Vector3i(dx, dy, dz)));
          if (it == cells_.end()) continue;
          for (size_t i : it->second) {
            const double d2 = (points_[i] - p).squaredNorm();
            if (d2 >= best) continue;
            const Eigen::Vector3d& m = normals_[i];
            if (m.allFinite() && std::abs(m.dot(n)) < min_cos) continue;
            best = d2;
            out = static_cast<int>(i);
          }
        }
      }
    }
    return out;
  }

 private:
  Eigen::Vector3i Cell(const Eigen::Vector3d& p) const {
    return (p * inv_).array().floor().cast<int>();
  }
  static int64_t Key(const Eigen::Vector3i& c) {
    return (static_cast<int64_t>(c.x() & 0x1FFFFF) << 42) |
           (static_cast<int64_t>(c.y() & 0x1FFFFF) << 21) | static_cast<int64_t>(c.z() & 0x1FFFFF);
  }
  std::vector<Eigen::Vector3d> points_, normals_;
  double inv_;
  std::unordered_map<int64_t, std::vector<size_t>> cells_;
};

struct IcpOutcome {
  Eigen::Isometry3d X_B_target = Eigen::Isometry3d::Identity();
  int inliers = 0;
  double rms = 0.0;
  Matrix6d information = Matrix6d::Zero();
};

// One point-to-plane step's normal equations at X_B_target; residual (p' - q) · n'.
IcpOutcome Linearize(const ModelCloud& model, const SceneGrid& scene,
                     const Eigen::Isometry3d& X_B_target, const Eigen::Vector3d& camera_B,
                     double radius, Eigen::Matrix<double, 6, 1>* g, int stride = 1) {
  constexpr double kMinCos = 0.7;  // 45° between model and scene normals
  IcpOutcome o;
  o.X_B_target = X_B_target;
  g->setZero();
  double sum2 = 0.0;
  for (size_t i = 0; i < model.points.size(); i += stride) {
    const Eigen::Vector3d p = X_B_target * model.points[i];
    const Eigen::Vector3d n = X_B_target.linear() * model.normals[i];
    const Eigen::Vector3d to_camera = camera_B - p;
    if (n.dot(to_camera) <= 0.1 * to_camera.norm()) continue;  // faces away or grazing
    const int j = scene.Nearest(p, n, radius, kMinCos);
    if (j < 0) continue;
    const Eigen::Vector3d& q = scene.point(j);
    const double r = (p - q).dot(n);
    // Tukey's biweight on the plane distance, scale = the correspondence radius.
    const double t = r / radius;
    const double w = t * t < 1.0 ? (1.0 - t * t) * (1.0 - t * t) : 0.0;
    Eigen::Matrix<double, 6, 1> J;
    J.head<3>() = q.cross(n);
    J.tail<3>() = n;
    o.information += w * J * J.transpose();
    *g += w * J * r;
    sum2 += r * r;
    ++o.inliers;
  }
  o.rms = o.inliers > 0 ? std::sqrt(sum2 / o.inliers) : 0.0;
  return o;
}

// Point-to-plane ICP along `basis` from X, the correspondence radius shrinking geometrically
// from `start_radius` to `end_radius` over the first half of the iterations; every `stride`-th
// model point.
IcpOutcome RunIcp(const ModelCloud& model, const SceneGrid& scene, Eigen::Isometry3d X,
                  const Eigen::Vector3d& camera_B, const TwistBasis& basis, int iterations,
                  double start_radius, double end_radius, int stride) {
  Eigen::Matrix<double, 6, 1> g;
  for (int it = 0; it < iterations; ++it) {
    const double s = std::min(1.0, it / (0.5 * iterations));
    const double radius = start_radius * std::pow(end_radius / start_radius, s);
    const IcpOutcome o = Linearize(model, scene, X, camera_B, radius, &g, stride);
    if (o.inliers < 6) return o;
    const Eigen::MatrixXd H = basis.transpose() * o.information * basis;
    const Eigen::Matrix<double, 6, 1> xi =
        -basis * (H + 1e-9 * Eigen::MatrixXd::Identity(H.rows(), H.cols()))
                     .ldlt()
                     .solve(basis.transpose() * g);
    if (!xi.allFinite()) return o;
    X = TwistToPose(xi) * X;
    if (s >= 1.0 && xi.head<3>().norm() < 1e-6 && xi.tail<3>().norm() < 1e-6) break;
  }
  return Linearize(model, scene, X, camera_B, end_radius, &g, stride);
}

Eigen::Isometry3d InPlane(const Eigen::Isometry3d& X_B_target, double dx, double dy, double yaw) {
  Eigen::Isometry3d d = Eigen::Isometry3d::Identity();
  d.translation() = Eigen::Vector3d(dx, dy, 0.0);
  d.linear() = Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()).matrix();
  return X_B_target * d;
}

}  // namespace

absl::StatusOr<TargetMeasurement> MeasureFixtureGeometry(const LocalizationRequest& request,
                                                         const model::CellDescription& cell,
                                                         const LocalizerConfig& config) {
  TargetMeasurement m;
  const Eigen::Isometry3d X_W_F = cell.fixture.X_W_fixture;
  std::vector<std::pair<const model::Solid*, Eigen::Isometry3d>> solids;
  const std::vector<int> tags = FixtureFiducialIds(cell);
  for (const model::Solid& s : cell.solids) {
    bool part = s.category == "fixture" || s.category == "pin";
    for (int id : tags)
      part = part || (s.category == "marker" && s.name == absl::StrCat("tag_", id));
    if (part) solids.emplace_back(&s, X_W_F.inverse() * s.X_W_solid);
  }
  if (solids.empty()) return absl::FailedPreconditionError("the cell has no fixture solids");
  CELL_ASSIGN_OR_RETURN(const ModelCloud model, SampleModel(solids, config.model_spacing));
  Eigen::Vector3d lo = Eigen::Vector3d::Constant(1e9), hi = -lo;
  for (const Eigen::Vector3d& p : model.points) {
    lo = lo.cwiseMin(p);
    hi = hi.cwiseMax(p);
  }
  lo.array() -= config.crop_margin;
  hi.array() += config.crop_margin;

  CELL_ASSIGN_OR_RETURN(const OrganizedCloud cloud,
                        DepthToCloud(request.image, request.intrinsics, request.X_BC,
                                     request.depth_min, request.depth_max));
  const Eigen::Isometry3d X_B_F_prior = request.X_W_base_prior.inverse() * X_W_F;
  const Eigen::Isometry3d X_F_B = X_B_F_prior.inverse();
  // The crop, one point per 2 mm voxel (the first in pixel order).
  std::vector<Eigen::Vector3d> points, normals;
  std::unordered_map<int64_t, int> taken;
  for (size_t i = 0; i < cloud.points.size(); ++i) {
    if (!cloud.valid[i]) continue;
    const Eigen::Vector3d p = cloud.points[i].cast<double>();
    const Eigen::Vector3d q = X_F_B * p;
    if ((q.array() < lo.array()).any() || (q.array() > hi.array()).any()) continue;
    const Eigen::Vector3i v = (q / 0.002).array().floor().cast<int>();
    const int64_t key = (static_cast<int64_t>(v.x() & 0x1FFFFF) << 42) |
                        (static_cast<int64_t>(v.y() & 0x1FFFFF) << 21) | (v.z() & 0x1FFFFF);
    if (!taken.emplace(key, 1).second) continue;
    points.push_back(p);
    normals.push_back(cloud.normals[i].cast<double>());
  }
  if (static_cast<int>(points.size()) < config.min_scene_points) {
    m.message = absl::StrCat(points.size(), " depth points around the prior fixture pose (need ",
                             config.min_scene_points, ")");
    return m;
  }
  const SceneGrid scene(std::move(points), std::move(normals), 0.01);
  const Eigen::Vector3d camera_B = request.X_BC.translation();
  const TwistBasis basis = MakeTwistBasis(
      config.upright_base, request.X_W_base_prior.linear().transpose() * Eigen::Vector3d::UnitZ());
  // Coarse: every start with a quarter of the model; fine: the two best with all of it.
  std::vector<IcpOutcome> runs;
  for (double dx : {0.0, -1.0, 1.0}) {
    for (double dy : {0.0, -1.0, 1.0}) {
      if (dx != 0.0 && dy != 0.0) continue;
      for (double yaw : {0.0, -1.0, 1.0}) {
        runs.push_back(RunIcp(model, scene,
                              InPlane(X_B_F_prior, dx * config.start_offset,
                                      dy * config.start_offset, yaw * config.start_yaw),
                              camera_B, basis, 16, 0.02, 0.004, 4));
      }
    }
  }
  auto better = [](const IcpOutcome& a, const IcpOutcome& b) {
    // More inliers first; about as many (2 %): the lower RMS.
    if (std::abs(a.inliers - b.inliers) > 0.02 * std::max(a.inliers, b.inliers)) {
      return a.inliers > b.inliers;
    }
    return a.rms < b.rms;
  };
  std::sort(runs.begin(), runs.end(), better);
  const int starts = static_cast<int>(runs.size());
  runs.resize(std::min<size_t>(2, runs.size()));
  for (IcpOutcome& o : runs) {
    o = RunIcp(model, scene, o.X_B_target, camera_B, basis, 16, 0.006, 0.003, 1);
  }
  std::sort(runs.begin(), runs.end(), better);
  const int most = runs.empty() ? 0 : runs.front().inliers;
  const IcpOutcome* best = runs.empty() ? nullptr : &runs.front();
  if (best == nullptr || best->inliers < config.min_inliers) {
    m.message = absl::StrCat(most, " fixture model points matched the depth (need ",
                             config.min_inliers, ")");
    return m;
  }
  m.seen = true;
  m.X_B_target = best->X_B_target;
  m.residual = best->rms;
  const double sigma2 =
      best->inliers > 6 ? best->rms * best->rms * best->inliers / (best->inliers - 6) : 0.0;
  StddevsInBasis(basis.transpose() * best->information * basis, basis, sigma2, &m.position_stddev,
                 &m.rotation_stddev);
  m.message = absl::StrCat("fixture ICP: ", best->inliers, " of ", model.points.size(),
                           " model points matched ", scene.size(), " scene points, RMS ",
                           best->rms * 1e3, " mm, best of ", starts, " starts");
  return m;
}

absl::StatusOr<TargetMeasurement> MeasureBinGeometry(const LocalizationRequest& request,
                                                     const model::CellDescription& cell,
                                                     const LocalizerConfig& config) {
  TargetMeasurement m;
  CELL_ASSIGN_OR_RETURN(const OrganizedCloud cloud,
                        DepthToCloud(request.image, request.intrinsics, request.X_BC,
                                     request.depth_min, request.depth_max));
  BinRegion prior;
  prior.X_B_bin = request.X_W_base_prior.inverse() * cell.bin.X_W_bin;
  prior.inner_size = cell.bin.inner_size;
  prior.wall_thickness = cell.bin.wall_thickness;
  const BinFit fit = RefineBin(cloud, prior);
  if (!fit.refined) {
    m.message = absl::StrCat("bin fit kept the prior: ", fit.message);
    return m;
  }
  m.seen = true;
  m.X_B_target = fit.X_B_bin;
  m.residual = fit.rmse;
  // Stddevs: point-to-plane information of the bin's surfaces at the fitted pose, for the
  // degrees of freedom RefineBin estimates (yaw about z, x, y, z).
  const model::Solid* solid = cell.FindSolid(cell.bin.solid);
  if (solid == nullptr) return absl::FailedPreconditionError("the cell's bin has no solid");
  CELL_ASSIGN_OR_RETURN(const ModelCloud model,
                        SampleModel({{solid, cell.bin.X_W_bin.inverse() * solid->X_W_solid}},
                                    std::max(config.model_spacing, 0.004)));
  std::vector<Eigen::Vector3d> points, normals;
  for (size_t i = 0; i < cloud.points.size(); i += 2) {
    if (!cloud.valid[i]) continue;
    points.push_back(cloud.points[i].cast<double>());
    normals.push_back(cloud.normals[i].cast<double>());
  }
  const SceneGrid scene(std::move(points), std::move(normals), 0.01);
  Eigen::Matrix<double, 6, 1> g;
  const IcpOutcome o = Linearize(model, scene, fit.X_B_bin, request.X_BC.translation(), 0.003, &g);
  // RefineBin keeps the prior's tilt: its parameters are the upright ones.
  const TwistBasis basis = MakeTwistBasis(true, fit.X_B_bin.linear() * Eigen::Vector3d::UnitZ());
  const double sigma2 = o.inliers > 4 ? o.rms * o.rms * o.inliers / (o.inliers - 4) : 0.0;
  StddevsInBasis(basis.transpose() * o.information * basis, basis, sigma2, &m.position_stddev,
                 &m.rotation_stddev);
  m.message = absl::StrCat("bin fit: ", fit.inliers, " inliers, RMS ", fit.rmse * 1e3, " mm; ",
                           fit.message);
  return m;
}

}  // namespace cell::perception::internal
