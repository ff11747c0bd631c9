// The real-data test of the issue: PCL's milk carton in a cluttered Kinect scene (640x480,
// NaN holes), the whole scene searched, 20 random model poses, ADD-S <= 5 mm on >= 19/20.
// Needs $CELL_TESTDATA_DIR/pcl (fails, does not skip, when it is missing).
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <random>
#include <string>

#include "gtest/gtest.h"
#include "services/perception/core/ppf.h"
#include "services/perception/core/refine.h"
#include "services/perception/core/test/pcd_reader.h"
#include "services/perception/core/test/synthetic_scene.h"

namespace cell::perception {
namespace {

std::string DataDir() {
  const char* dir = std::getenv("CELL_TESTDATA_DIR");
  return std::string(dir != nullptr ? dir : "../shared/testdata") + "/pcl/";
}

// Normals of a single-view model, outward: PCA, then away from the centroid.
Cloud WithOutwardNormals(Cloud cloud, float radius) {
  Eigen::Vector3f c = Eigen::Vector3f::Zero();
  for (const Eigen::Vector3f& p : cloud.points) c += p;
  c /= static_cast<float>(cloud.size());
  EstimateNormals(cloud, radius, c);
  for (Eigen::Vector3f& n : cloud.normals) n = -n;
  return cloud;
}

int RunTrials(const Cloud& model, const Cloud& scene, int trials, double resample, double noise,
              uint32_t seed) {
  const double diameter = testing::CloudDiameter(model.points);
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> ut(-0.3, 0.3);
  std::normal_distribution<float> g(0.0f, 1.0f);
  int ok = 0;
  for (int t = 0; t < trials; ++t) {
    Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
    T.linear() = testing::RandomRotation(&rng);
    T.translation() = Eigen::Vector3d(ut(rng), ut(rng), ut(rng));
    Cloud moved = Transformed(model, T);
    if (resample > 0.0) moved = VoxelDownsample(moved, static_cast<float>(resample));
    for (Eigen::Vector3f& p : moved.points) {
      p += static_cast<float>(noise) * Eigen::Vector3f(g(rng), g(rng), g(rng));
    }
    const Cloud with_normals = WithOutwardNormals(moved, 0.01f);
    auto estimator = BuildPpfEstimator(with_normals, diameter, EstimatorParams());
    EXPECT_TRUE(estimator.ok()) << estimator.status();
    if (!estimator.ok()) continue;
    const float voxel = static_cast<float>(0.04 * diameter);
    const PreparedScene prepared =
        PrepareScene(scene, voxel, static_cast<float>(diameter), Eigen::Vector3f::Zero());
    const std::vector<PoseHypothesis> hyps = (*estimator)->Estimate(prepared, EstimateRequest());
    const Cloud icp_model = VoxelDownsample(with_normals, 0.5f * voxel);
    IcpResult best;
    double add_s = 1.0;
    if (testing::RefineBest(icp_model, prepared, hyps, 4, 10, &best)) {
      // The model moved by T sits in the scene at T⁻¹ (the original model is in scene frame).
      add_s = testing::AddS(model, best.X_SP * T, Eigen::Isometry3d::Identity());
    }
    std::printf("trial %d: %zu hypotheses, ADD-S %.2f mm\n", t, hyps.size(), add_s * 1e3);
    ok += add_s <= 0.005;
  }
  return ok;
}

TEST(PpfRealDataTest, MilkInClutteredKinectScene) {
  auto model = testing::ReadPcd(DataDir() + "milk.pcd");
  ASSERT_TRUE(model.ok()) << model.status() << " (set CELL_TESTDATA_DIR)";
  auto scene = testing::ReadPcd(DataDir() + "milk_cartoon_all_small_clorox.pcd");
  ASSERT_TRUE(scene.ok()) << scene.status() << " (set CELL_TESTDATA_DIR)";
  ASSERT_EQ(model->cloud.size(), 13704u);
  ASSERT_EQ(scene->width, 640);
  ASSERT_EQ(scene->height, 480);
  EXPECT_GE(RunTrials(model->cloud, scene->cloud, 20, 0.0, 0.0, 1), 19);
}

TEST(PpfRealDataTest, ResampledNoisyMilkModel) {
  auto model = testing::ReadPcd(DataDir() + "milk.pcd");
  ASSERT_TRUE(model.ok()) << model.status() << " (set CELL_TESTDATA_DIR)";
  auto scene = testing::ReadPcd(DataDir() + "milk_cartoon_all_small_clorox.pcd");
  ASSERT_TRUE(scene.ok()) << scene.status() << " (set CELL_TESTDATA_DIR)";
  // Model voxel-resampled at 4 mm with 1 mm Gaussian noise.
  EXPECT_GE(RunTrials(model->cloud, scene->cloud, 10, 0.004, 0.001, 2), 9);
}

}  // namespace
}  // namespace cell::perception
