// Cloud primitives: voxel downsampling, PCA normals, the neighbour grid against brute force.
#include <algorithm>
#include <cmath>
#include <random>

#include "gtest/gtest.h"
#include "services/perception/core/cloud.h"
#include "services/perception/core/pose_estimator.h"

namespace cell::perception {
namespace {

Cloud RandomCloud(int n, float extent, uint32_t seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> u(-extent, extent);
  Cloud c;
  for (int i = 0; i < n; ++i) c.points.emplace_back(u(rng), u(rng), u(rng));
  return c;
}

TEST(CloudTest, TransformedMovesPointsAndRotatesNormals) {
  Cloud c;
  c.points = {Eigen::Vector3f(1, 0, 0)};
  c.normals = {Eigen::Vector3f(1, 0, 0)};
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.linear() = Eigen::AngleAxisd(M_PI / 2, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  X.translation() = Eigen::Vector3d(0, 0, 1);
  const Cloud t = Transformed(c, X);
  EXPECT_NEAR((t.points[0] - Eigen::Vector3f(0, 1, 1)).norm(), 0.0f, 1e-6f);
  EXPECT_NEAR((t.normals[0] - Eigen::Vector3f(0, 1, 0)).norm(), 0.0f, 1e-6f);
}

TEST(CloudTest, VoxelDownsampleCountsAndCentroids) {
  Cloud c;
  // Voxel 0.1: two points in [0, 0.1)³, one in [0.1, 0.2) x [0, 0.1)², one at negative x.
  c.points = {{0.01f, 0.02f, 0.03f},
              {0.05f, 0.06f, 0.07f},
              {0.15f, 0.05f, 0.05f},
              {-0.05f, 0.05f, 0.05f},
              {NAN, 0.0f, 0.0f}};
  c.normals = {{0, 0, 1}, {0, 1, 0}, {1, 0, 0}, {0, 0, 1}, {0, 0, 1}};
  const Cloud d = VoxelDownsample(c, 0.1f);
  ASSERT_EQ(d.size(), 3u);
  ASSERT_TRUE(d.has_normals());
  // Ordered by voxel key: x = -1, 0, 1.
  EXPECT_NEAR((d.points[0] - Eigen::Vector3f(-0.05f, 0.05f, 0.05f)).norm(), 0.0f, 1e-6f);
  EXPECT_NEAR((d.points[1] - Eigen::Vector3f(0.03f, 0.04f, 0.05f)).norm(), 0.0f, 1e-6f);
  EXPECT_NEAR((d.normals[1] - Eigen::Vector3f(0, 1, 1).normalized()).norm(), 0.0f, 1e-6f);
  EXPECT_NEAR((d.points[2] - Eigen::Vector3f(0.15f, 0.05f, 0.05f)).norm(), 0.0f, 1e-6f);
  // Opposite normals cancel: the voxel is dropped.
  Cloud e;
  e.points = {{0.01f, 0.01f, 0.01f}, {0.02f, 0.02f, 0.02f}};
  e.normals = {{0, 0, 1}, {0, 0, -1}};
  EXPECT_TRUE(VoxelDownsample(e, 0.1f).empty());
}

TEST(CloudTest, VoxelDownsampleOfRandomCloudMatchesBruteForce) {
  const Cloud c = RandomCloud(20000, 0.3f, 3);
  const float voxel = 0.05f;
  const Cloud d = VoxelDownsample(c, voxel);
  std::vector<std::array<int, 3>> keys;
  for (const auto& p : c.points) {
    keys.push_back({int(std::floor(p.x() / voxel)), int(std::floor(p.y() / voxel)),
                    int(std::floor(p.z() / voxel))});
  }
  std::sort(keys.begin(), keys.end());
  EXPECT_EQ(d.size(), static_cast<size_t>(std::unique(keys.begin(), keys.end()) - keys.begin()));
  const Cloud again = VoxelDownsample(c, voxel);
  EXPECT_EQ(again.points, d.points);  // deterministic
}

TEST(CloudTest, NormalsOfPlaneAndSphere) {
  std::mt19937 rng(5);
  std::uniform_real_distribution<float> u(-0.1f, 0.1f);
  Cloud plane;
  for (int i = 0; i < 3000; ++i) plane.points.emplace_back(u(rng), u(rng), 0.5f);
  EstimateNormals(plane, 0.01f, Eigen::Vector3f(0, 0, 2));
  ASSERT_GT(plane.size(), 2900u);
  for (const auto& n : plane.normals) EXPECT_GT(n.z(), 0.9999f);

  Cloud sphere;
  std::normal_distribution<float> g(0.0f, 1.0f);
  for (int i = 0; i < 20000; ++i) {
    sphere.points.push_back(0.1f * Eigen::Vector3f(g(rng), g(rng), g(rng)).normalized());
  }
  // Viewpoint far outside on +z: normals of the upper half face outward.
  EstimateNormals(sphere, 0.012f, Eigen::Vector3f(0, 0, 10));
  ASSERT_GT(sphere.size(), 19000u);
  for (size_t i = 0; i < sphere.size(); ++i) {
    const Eigen::Vector3f radial = sphere.points[i].normalized();
    EXPECT_GT(std::fabs(sphere.normals[i].dot(radial)), 0.995f);
    if (radial.z() > 0.2f) {
      EXPECT_GT(sphere.normals[i].dot(radial), 0.0f);
    }
  }
  // Isolated points (fewer than 5 neighbours) are removed.
  Cloud sparse;
  sparse.points = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}};
  EstimateNormals(sparse, 0.1f, Eigen::Vector3f::Zero());
  EXPECT_TRUE(sparse.empty());
}

void CheckGridAgainstBruteForce(const Cloud& c, float cell, float radius, uint32_t seed) {
  const NeighbourGrid grid(c.points, cell);
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> u(-0.35f, 0.35f);
  for (int q = 0; q < 300; ++q) {
    const Eigen::Vector3f p(u(rng), u(rng), u(rng));
    std::vector<int> got;
    grid.Radius(p, radius, &got);
    std::sort(got.begin(), got.end());
    std::vector<int> want;
    int nearest = -1;
    float best = radius * radius;
    for (int i = 0; i < static_cast<int>(c.size()); ++i) {
      const float d2 = (c.points[i] - p).squaredNorm();
      if (d2 <= radius * radius) want.push_back(i);
      if (d2 <= best && (nearest < 0 || d2 < best)) {
        best = d2;
        nearest = i;
      }
    }
    ASSERT_EQ(got, want) << "cell " << cell << " radius " << radius << " query " << q;
    float d2 = -1.0f;
    const int n = grid.Nearest(p, radius, &d2);
    ASSERT_EQ(n, nearest) << "cell " << cell << " radius " << radius << " query " << q;
    if (n >= 0) {
      EXPECT_FLOAT_EQ(d2, best);
    }
  }
}

TEST(CloudTest, GridRadiusAndNearestMatchBruteForce) {
  const Cloud c = RandomCloud(5000, 0.3f, 11);
  // Small cells (no sub-cells), cells much larger than the query (sub-cells), and queries
  // larger than a cell.
  for (float cell : {0.02f, 0.3f, 0.6f}) {
    for (float radius : {0.005f, 0.03f, 0.12f}) CheckGridAgainstBruteForce(c, cell, radius, 17);
  }
  // A surface-like cloud (crowded cells).
  Cloud plane;
  std::mt19937 rng(2);
  std::uniform_real_distribution<float> u(-0.3f, 0.3f);
  for (int i = 0; i < 8000; ++i) plane.points.emplace_back(u(rng), u(rng), 0.1f * u(rng) * u(rng));
  CheckGridAgainstBruteForce(plane, 0.25f, 0.01f, 23);
  CheckGridAgainstBruteForce(plane, 0.25f, 0.26f, 29);
  // Copies are independent of the source vector.
  NeighbourGrid copy;
  {
    std::vector<Eigen::Vector3f> points = {{0, 0, 0}};
    copy = NeighbourGrid(points, 0.1f);
  }
  EXPECT_EQ(copy.Nearest(Eigen::Vector3f(0.01f, 0, 0), 0.05f), 0);
  EXPECT_EQ(copy.points().size(), 1u);
  EXPECT_EQ(NeighbourGrid().Nearest(Eigen::Vector3f::Zero(), 1.0f), -1);
}

TEST(CloudTest, PrepareSceneDownsamplesAndOrientsNormals) {
  std::mt19937 rng(8);
  std::uniform_real_distribution<float> u(-0.2f, 0.2f);
  Cloud dense;
  for (int i = 0; i < 40000; ++i) dense.points.emplace_back(u(rng), u(rng), 1.0f);
  const PreparedScene s = PrepareScene(dense, 0.01f, 0.2f, Eigen::Vector3f::Zero());
  ASSERT_TRUE(s.cloud.has_normals());
  EXPECT_NEAR(static_cast<double>(s.cloud.size()), 1600.0, 100.0);
  for (const auto& n : s.cloud.normals) EXPECT_LT(n.z(), -0.999f);  // toward the camera
  EXPECT_EQ(s.grid.points().size(), s.cloud.size());
  EXPECT_EQ(s.voxel, 0.01f);
}

}  // namespace
}  // namespace cell::perception
