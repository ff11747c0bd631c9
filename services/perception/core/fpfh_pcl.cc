// The PCL side of the FPFH + RANSAC estimator (fpfh_internal.h): FPFHEstimationOMP,
// SampleConsensusPrerejective and the consensus-set refit. The only PCL translation unit of
// cell::perception_fpfh.
#include <pcl/features/fpfh_omp.h>
#include <pcl/kdtree/kdtree_flann.h>
#include <pcl/point_cloud.h>
#include <pcl/point_types.h>
#include <pcl/registration/sample_consensus_prerejective.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <exception>
#include <mutex>

#include "Eigen/Geometry"
#include "absl/strings/str_cat.h"
#include "services/perception/core/fpfh_internal.h"

namespace cell::perception::internal {
namespace {

using PointCloudXyz = pcl::PointCloud<pcl::PointXYZ>;
using FeatureCloud = pcl::PointCloud<pcl::FPFHSignature33>;

bool Finite(const FpfhDescriptor& d) {
  return std::all_of(d.begin(), d.end(), [](float v) { return std::isfinite(v); });
}

// Points (as PCL) and descriptors whose histogram is finite.
void Usable(const std::vector<Eigen::Vector3f>& points, const std::vector<FpfhDescriptor>& desc,
            PointCloudXyz* cloud, FeatureCloud* features) {
  for (size_t i = 0; i < points.size() && i < desc.size(); ++i) {
    if (!Finite(desc[i])) continue;
    cloud->push_back(pcl::PointXYZ(points[i].x(), points[i].y(), points[i].z()));
    pcl::FPFHSignature33 f;
    std::copy(desc[i].begin(), desc[i].end(), f.histogram);
    features->push_back(f);
  }
}

// Nearest-neighbour geometry of the target for the refit and the scoring.
struct TargetIndex {
  PointCloudXyz::Ptr points;
  std::vector<Eigen::Vector3f> normals;
  pcl::KdTreeFLANN<pcl::PointXYZ> tree;
};

constexpr float kNormalAgreement = 0.866f;  // cos 30°

// Normal-compatible nearest neighbours of the camera-facing source points under X, within
// `radius`: pairs (source index, target index).
std::vector<std::pair<int, int>> Matches(const Cloud& source, const TargetIndex& target,
                                         const Eigen::Isometry3d& X,
                                         const Eigen::Vector3f& viewpoint, float radius) {
  std::vector<std::pair<int, int>> out;
  const Eigen::Isometry3f Xf = X.cast<float>();
  pcl::Indices nn(1);
  std::vector<float> d2(1);
  for (int i = 0; i < static_cast<int>(source.size()); ++i) {
    const Eigen::Vector3f p = Xf * source.points[i];
    const Eigen::Vector3f n = Xf.linear() * source.normals[i];
    if (n.dot(viewpoint - p) <= 0) continue;
    if (target.tree.nearestKSearch(pcl::PointXYZ(p.x(), p.y(), p.z()), 1, nn, d2) < 1 ||
        d2[0] > radius * radius || n.dot(target.normals[nn[0]]) < kNormalAgreement) {
      continue;
    }
    out.emplace_back(i, nn[0]);
  }
  return out;
}

// One least-squares step on the matches: point-to-point (Umeyama) or point-to-plane
// (linearized, Low 2004) against the target normals.
Eigen::Isometry3d Step(const Cloud& source, const TargetIndex& target,
                       const std::vector<std::pair<int, int>>& m, const Eigen::Isometry3d& X,
                       bool point_to_plane) {
  if (!point_to_plane) {
    Eigen::Matrix3Xf from(3, m.size()), to(3, m.size());
    for (size_t k = 0; k < m.size(); ++k) {
      from.col(k) = source.points[m[k].first];
      to.col(k) = (*target.points)[m[k].second].getVector3fMap();
    }
    Eigen::Isometry3d out;
    out.matrix() = Eigen::umeyama(from, to, false).cast<double>();
    return out;
  }
  Eigen::Matrix<double, 6, 6> A = Eigen::Matrix<double, 6, 6>::Zero();
  Eigen::Matrix<double, 6, 1> b = Eigen::Matrix<double, 6, 1>::Zero();
  for (const auto& [i, j] : m) {
    const Eigen::Vector3d p = X * source.points[i].cast<double>();
    const Eigen::Vector3d q = (*target.points)[j].getVector3fMap().cast<double>();
    const Eigen::Vector3d n = target.normals[j].cast<double>();
    Eigen::Matrix<double, 6, 1> J;
    J << p.cross(n), n;
    A += J * J.transpose();
    b -= J * (p - q).dot(n);
  }
  const Eigen::Matrix<double, 6, 1> x = A.ldlt().solve(b);
  if (!x.allFinite()) return X;
  Eigen::Isometry3d D = Eigen::Isometry3d::Identity();
  const double angle = x.head<3>().norm();
  if (angle > 0) D.linear() = Eigen::AngleAxisd(angle, x.head<3>() / angle).toRotationMatrix();
  D.translation() = x.tail<3>();
  return D * X;
}

// Least-squares refit of the hypothesis on its consensus set (point-to-point while the
// distance is large, then point-to-plane), then its score.
void Refit(const Cloud& source, const TargetIndex& target, const Eigen::Vector3f& viewpoint,
           const FpfhSettings& s, RansacHypothesis* h) {
  const float radii[] = {s.max_correspondence, 1.5f * s.sampling,  s.sampling,
                         0.75f * s.sampling,   0.75f * s.sampling, 0.75f * s.sampling};
  for (size_t k = 0; k < std::size(radii); ++k) {
    const auto m = Matches(source, target, h->X_target_source, viewpoint, radii[k]);
    if (m.size() < 6) break;
    h->X_target_source = Step(source, target, m, h->X_target_source, k >= 2);
  }
  const auto m = Matches(source, target, h->X_target_source, viewpoint, s.sampling);
  double sum = 0;
  const Eigen::Isometry3f Xf = h->X_target_source.cast<float>();
  for (const auto& [i, j] : m) {
    sum += (Xf * source.points[i] - (*target.points)[j].getVector3fMap()).squaredNorm();
  }
  h->inlier_fraction = source.empty() ? 0.0 : static_cast<double>(m.size()) / source.size();
  h->rmse = m.empty() ? 0.0 : std::sqrt(sum / m.size());
}

bool SamePose(const Eigen::Isometry3d& a, const Eigen::Isometry3d& b, double distance) {
  const double angle = Eigen::AngleAxisd(a.linear().transpose() * b.linear()).angle();
  return (a.translation() - b.translation()).norm() < distance && angle < 10.0 * M_PI / 180.0;
}

// PCL's RANSAC draws from std::rand: one caller at a time, seeded, for determinism.
std::mutex& RandMutex() {
  static std::mutex mu;
  return mu;
}

}  // namespace

absl::StatusOr<std::vector<FpfhDescriptor>> ComputeFpfh(const Cloud& cloud,
                                                        const std::vector<int>& indices,
                                                        float radius, int threads) {
  if (!cloud.has_normals()) return absl::InvalidArgumentError("FPFH: cloud without normals");
  auto points = std::make_shared<pcl::PointCloud<pcl::PointNormal>>();
  points->resize(cloud.size());
  for (size_t i = 0; i < cloud.size(); ++i) {
    pcl::PointNormal& p = (*points)[i];
    p.getVector3fMap() = cloud.points[i];
    p.getNormalVector3fMap() = cloud.normals[i];
  }
  try {
    pcl::FPFHEstimationOMP<pcl::PointNormal, pcl::PointNormal, pcl::FPFHSignature33> fpfh;
    fpfh.setNumberOfThreads(static_cast<unsigned>(std::max(1, threads)));
    fpfh.setInputCloud(points);
    fpfh.setInputNormals(points);
    if (!indices.empty()) {
      auto idx = std::make_shared<pcl::Indices>(indices.begin(), indices.end());
      fpfh.setIndices(idx);
    }
    fpfh.setSearchMethod(std::make_shared<pcl::search::KdTree<pcl::PointNormal>>());
    fpfh.setRadiusSearch(radius);
    FeatureCloud out;
    fpfh.compute(out);
    const size_t expected = indices.empty() ? cloud.size() : indices.size();
    if (out.size() != expected) {
      return absl::InternalError(
          absl::StrCat("FPFH: ", out.size(), " descriptors for ", expected, " points"));
    }
    std::vector<FpfhDescriptor> result(out.size());
    for (size_t i = 0; i < out.size(); ++i) {
      std::copy(out[i].histogram, out[i].histogram + 33, result[i].begin());
    }
    return result;
  } catch (const std::exception& e) {
    return absl::InternalError(absl::StrCat("FPFH (PCL): ", e.what()));
  }
}

absl::StatusOr<std::vector<RansacHypothesis>> AlignPrerejective(
    const Cloud& source, const std::vector<FpfhDescriptor>& source_desc, const Cloud& target,
    const std::vector<FpfhDescriptor>& target_desc, const Eigen::Vector3f& viewpoint,
    const FpfhSettings& settings, const StopPredicate& stop) {
  std::vector<RansacHypothesis> found;
  if (!source.has_normals() || !target.has_normals()) return found;
  auto src = std::make_shared<PointCloudXyz>();
  auto tgt = std::make_shared<PointCloudXyz>();
  auto src_f = std::make_shared<FeatureCloud>();
  auto tgt_f = std::make_shared<FeatureCloud>();
  Usable(source.points, source_desc, src.get(), src_f.get());
  Usable(target.points, target_desc, tgt.get(), tgt_f.get());
  const int samples = std::max(3, settings.samples);
  if (static_cast<int>(src->size()) < samples || static_cast<int>(tgt->size()) < samples) {
    return found;
  }
  const int rounds = std::max(1, settings.rounds);
  const int per_round = std::max(1, settings.iterations / rounds);
  try {
    TargetIndex index;
    index.points = std::make_shared<PointCloudXyz>();
    for (const auto& p : target.points) index.points->push_back(pcl::PointXYZ(p.x(), p.y(), p.z()));
    index.normals = target.normals;
    index.tree.setInputCloud(index.points);
    pcl::SampleConsensusPrerejective<pcl::PointXYZ, pcl::PointXYZ, pcl::FPFHSignature33> align;
    align.setInputSource(src);
    align.setSourceFeatures(src_f);
    align.setInputTarget(tgt);
    align.setTargetFeatures(tgt_f);
    align.setMaximumIterations(per_round);
    align.setNumberOfSamples(samples);
    align.setCorrespondenceRandomness(std::max(1, settings.randomness));
    align.setSimilarityThreshold(settings.similarity);
    align.setMaxCorrespondenceDistance(settings.max_correspondence);
    align.setInlierFraction(settings.inlier_fraction);
    PointCloudXyz aligned;
    for (int r = 0; r < rounds; ++r) {
      if (r > 0 && stop && stop()) break;
      {
        std::lock_guard<std::mutex> lock(RandMutex());
        std::srand(settings.seed * 7919u + static_cast<unsigned>(r) + 1u);
        align.align(aligned);
      }
      if (!align.hasConverged()) continue;
      RansacHypothesis h;
      h.X_target_source.matrix() = align.getFinalTransformation().cast<double>();
      Refit(source, index, viewpoint, settings, &h);
      if (h.inlier_fraction > 0) found.push_back(h);
    }
  } catch (const std::exception& e) {
    return absl::InternalError(absl::StrCat("SampleConsensusPrerejective (PCL): ", e.what()));
  }
  std::sort(found.begin(), found.end(), [](const RansacHypothesis& a, const RansacHypothesis& b) {
    return a.inlier_fraction > b.inlier_fraction;
  });
  std::vector<RansacHypothesis> unique;
  for (const RansacHypothesis& h : found) {
    bool dup = false;
    for (const RansacHypothesis& u : unique) {
      dup = dup || SamePose(u.X_target_source, h.X_target_source, 2.0 * settings.sampling);
    }
    if (!dup) unique.push_back(h);
  }
  return unique;
}

}  // namespace cell::perception::internal
