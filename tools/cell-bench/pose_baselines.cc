// The library baselines of the `pose` suite (pose_baselines.h).
#include "tools/cell-bench/pose_baselines.h"

#include <pcl/console/print.h>
#include <pcl/features/normal_3d.h>
#include <pcl/features/ppf.h>
#include <pcl/filters/extract_indices.h>
#include <pcl/filters/voxel_grid.h>
#include <pcl/registration/icp.h>
#include <pcl/registration/ppf_registration.h>
#include <pcl/sample_consensus/ransac.h>
#include <pcl/sample_consensus/sac_model_plane.h>
#include <pcl/search/kdtree.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <exception>

#include "opencv2/core.hpp"
#include "opencv2/surface_matching.hpp"
#include "opencv2/surface_matching/ppf_helpers.hpp"

namespace cell::bench::pose {
namespace {

using Clock = std::chrono::steady_clock;

double MsSince(Clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
}

// ---- pcl_ppf -------------------------------------------------------------------------------

constexpr float kPclLeaf = 0.02f;
constexpr float kPclNormalRadius = 0.05f;
constexpr float kPclFineIcp = 0.005f;

using PointCloudN = pcl::PointCloud<pcl::PointNormal>;
using PointCloudXyz = pcl::PointCloud<pcl::PointXYZ>;

// The example's plane removal (SACSegmentation, plane, RANSAC, 1000 iterations, 0.05 m,
// optimized coefficients; planes of at least 50000 points while more than 30 % of the scene
// is left), with the sample_consensus classes SACSegmentation wraps.
PointCloudXyz::Ptr RemovePlanes(PointCloudXyz::Ptr cloud) {
  const size_t total = cloud->size();
  while (cloud->size() > 0.3 * total) {
    auto model = std::make_shared<pcl::SampleConsensusModelPlane<pcl::PointXYZ>>(cloud);
    pcl::RandomSampleConsensus<pcl::PointXYZ> ransac(model, 0.05);
    ransac.setMaxIterations(1000);
    if (!ransac.computeModel()) break;
    pcl::Indices inliers;
    ransac.getInliers(inliers);
    Eigen::VectorXf coefficients, optimized;
    ransac.getModelCoefficients(coefficients);
    model->optimizeModelCoefficients(inliers, coefficients, optimized);
    model->selectWithinDistance(optimized, 0.05, inliers);
    if (inliers.size() < 50000) break;
    pcl::ExtractIndices<pcl::PointXYZ> extract;
    extract.setInputCloud(cloud);
    auto indices = std::make_shared<pcl::PointIndices>();
    indices->indices.assign(inliers.begin(), inliers.end());
    extract.setIndices(indices);
    extract.setNegative(true);
    auto rest = std::make_shared<PointCloudXyz>();
    extract.filter(*rest);
    cloud = rest;
  }
  return cloud;
}

PointCloudXyz::Ptr ToPcl(const std::vector<Eigen::Vector3f>& points) {
  auto cloud = std::make_shared<PointCloudXyz>();
  cloud->reserve(points.size());
  for (const auto& p : points) cloud->push_back(pcl::PointXYZ(p.x(), p.y(), p.z()));
  return cloud;
}

// The example's subsampleAndCalculateNormals (points with undefined normals dropped).
PointCloudN::Ptr SubsampleAndNormals(PointCloudXyz::Ptr cloud, const Eigen::Vector3f& viewpoint) {
  auto sub = std::make_shared<pcl::PointCloud<pcl::PointXYZ>>();
  pcl::VoxelGrid<pcl::PointXYZ> grid;
  grid.setInputCloud(cloud);
  grid.setLeafSize(kPclLeaf, kPclLeaf, kPclLeaf);
  grid.filter(*sub);
  pcl::PointCloud<pcl::Normal> normals;
  pcl::NormalEstimation<pcl::PointXYZ, pcl::Normal> ne;
  ne.setInputCloud(sub);
  ne.setSearchMethod(std::make_shared<pcl::search::KdTree<pcl::PointXYZ>>());
  ne.setRadiusSearch(kPclNormalRadius);
  ne.setViewPoint(viewpoint.x(), viewpoint.y(), viewpoint.z());
  ne.compute(normals);
  auto out = std::make_shared<PointCloudN>();
  for (size_t i = 0; i < sub->size(); ++i) {
    if (!std::isfinite(normals[i].normal_x)) continue;
    pcl::PointNormal p;
    p.getVector3fMap() = (*sub)[i].getVector3fMap();
    p.getNormalVector3fMap() = normals[i].getNormalVector3fMap();
    p.curvature = normals[i].curvature;
    out->push_back(p);
  }
  return out;
}

class PclPpf final : public Baseline {
 public:
  // PPFRegistration reports its clustering on stdout, which carries the JSON with --json -.
  PclPpf() { pcl::console::setVerbosityLevel(pcl::console::L_ERROR); }

  std::string Train(const std::vector<Eigen::Vector3f>& model_M,
                    const Eigen::Vector3f& viewpoint_M) override {
    try {
      model_full_ = ToPcl(model_M);
      model_ = SubsampleAndNormals(model_full_, viewpoint_M);
      auto features = std::make_shared<pcl::PointCloud<pcl::PPFSignature>>();
      pcl::PPFEstimation<pcl::PointNormal, pcl::PointNormal, pcl::PPFSignature> ppf;
      ppf.setInputCloud(model_);
      ppf.setInputNormals(model_);
      ppf.compute(*features);
      hash_ =
          std::make_shared<pcl::PPFHashMapSearch>(12.0f / 180.0f * static_cast<float>(M_PI), 0.05f);
      hash_->setInputFeatureCloud(features);
    } catch (const std::exception& e) {
      return std::string("PCL PPF training: ") + e.what();
    }
    return model_->size() < 3 ? "PCL PPF training: fewer than 3 model points" : "";
  }

  BaselineResult Run(const std::vector<Eigen::Vector3f>& scene_S,
                     const Eigen::Vector3f& viewpoint_S) override {
    BaselineResult r;
    const auto t0 = Clock::now();
    try {
      const PointCloudXyz::Ptr scene_full = RemovePlanes(ToPcl(scene_S));
      PointCloudN::Ptr scene = SubsampleAndNormals(scene_full, viewpoint_S);
      pcl::PPFRegistration<pcl::PointNormal, pcl::PointNormal> reg;
      reg.setSceneReferencePointSamplingRate(10);
      reg.setPositionClusteringThreshold(0.2f);
      reg.setRotationClusteringThreshold(30.0f / 180.0f * static_cast<float>(M_PI));
      reg.setSearchMethod(hash_);
      reg.setInputSource(model_);
      reg.setInputTarget(scene);
      PointCloudN aligned;
      reg.align(aligned);
      const Eigen::Matrix4f guess = reg.getFinalTransformation();
      // PPF's answer is only as fine as the 2 cm grid it votes on; ICP refines it on the
      // full-resolution model and (plane-free) scene, as PCL's ICP tutorial aligns raw clouds.
      pcl::IterativeClosestPoint<pcl::PointXYZ, pcl::PointXYZ> icp;
      icp.setInputSource(model_full_);
      icp.setInputTarget(scene_full);
      icp.setMaxCorrespondenceDistance(kPclLeaf);
      icp.setMaximumIterations(50);
      icp.setTransformationEpsilon(1e-8);
      PointCloudXyz refined;
      icp.align(refined, guess);
      const Eigen::Matrix4f coarse = icp.hasConverged() ? icp.getFinalTransformation() : guess;
      icp.setMaxCorrespondenceDistance(kPclFineIcp);
      icp.align(refined, coarse);
      const Eigen::Matrix4f X = icp.hasConverged() ? icp.getFinalTransformation() : coarse;
      r.X_SM.matrix() = X.cast<double>();
      r.found = r.X_SM.matrix().allFinite();
    } catch (const std::exception& e) {
      r.error = std::string("PCL: ") + e.what();
    }
    r.ms = MsSince(t0);
    return r;
  }

 private:
  PointCloudXyz::Ptr model_full_;
  PointCloudN::Ptr model_;
  pcl::PPFHashMapSearch::Ptr hash_;
};

// ---- opencv_ppf ----------------------------------------------------------------------------

cv::Mat ToMat(const std::vector<Eigen::Vector3f>& points) {
  cv::Mat m(static_cast<int>(points.size()), 3, CV_32F);
  for (int i = 0; i < m.rows; ++i) {
    for (int k = 0; k < 3; ++k) m.at<float>(i, k) = points[i][k];
  }
  return m;
}

cv::Mat WithNormals(const std::vector<Eigen::Vector3f>& points, const Eigen::Vector3f& vp) {
  cv::Mat pcn;
  cv::ppf_match_3d::computeNormalsPC3d(ToMat(points), pcn, 6, false,
                                       cv::Vec3f(vp.x(), vp.y(), vp.z()));
  return pcn;
}

class OpenCvPpf final : public Baseline {
 public:
  std::string Train(const std::vector<Eigen::Vector3f>& model_M,
                    const Eigen::Vector3f& viewpoint_M) override {
    try {
      model_ = WithNormals(model_M, viewpoint_M);
      detector_ = std::make_unique<cv::ppf_match_3d::PPF3DDetector>(0.025, 0.05);
      detector_->trainModel(model_);
    } catch (const std::exception& e) {
      return std::string("OpenCV PPF training: ") + e.what();
    }
    return "";
  }

  BaselineResult Run(const std::vector<Eigen::Vector3f>& scene_S,
                     const Eigen::Vector3f& viewpoint_S) override {
    BaselineResult r;
    const auto t0 = Clock::now();
    try {
      const cv::Mat scene = WithNormals(scene_S, viewpoint_S);
      std::vector<cv::ppf_match_3d::Pose3DPtr> results;
      detector_->match(scene, results, 1.0 / 40.0, 0.05);
      if (!results.empty()) {
        std::vector<cv::ppf_match_3d::Pose3DPtr> best(
            results.begin(), results.begin() + std::min<size_t>(2, results.size()));
        cv::ppf_match_3d::ICP icp(100, 0.005f, 2.5f, 8);
        icp.registerModelToScene(model_, scene, best);
        const auto top = std::min_element(
            best.begin(), best.end(),
            [](const auto& a, const auto& b) { return a->residual < b->residual; });
        for (int i = 0; i < 4; ++i) {
          for (int j = 0; j < 4; ++j) r.X_SM.matrix()(i, j) = (*top)->pose(i, j);
        }
        r.found = r.X_SM.matrix().allFinite();
      }
    } catch (const std::exception& e) {
      r.error = std::string("OpenCV: ") + e.what();
    }
    r.ms = MsSince(t0);
    return r;
  }

 private:
  cv::Mat model_;
  std::unique_ptr<cv::ppf_match_3d::PPF3DDetector> detector_;
};

}  // namespace

std::unique_ptr<Baseline> MakeBaseline(const std::string& name) {
  if (name == "pcl_ppf") return std::make_unique<PclPpf>();
  if (name == "opencv_ppf") return std::make_unique<OpenCvPpf>();
  return nullptr;
}

}  // namespace cell::bench::pose
