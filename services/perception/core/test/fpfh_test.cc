// FPFH + RANSAC estimator: the bracket part at random known poses in a synthetic scene with a
// plane behind it (camera-facing surface only, sampled independently of the model) is found
// within 5 mm / 5° before ICP (modulo the bracket's 180° symmetry about z); blob round trip;
// bad blobs and bad models rejected with their codes.
#include <cmath>
#include <cstdlib>
#include <random>
#include <string>

#include "gtest/gtest.h"
#include "services/common/model/shapes.h"
#include "services/perception/core/cloud.h"
#include "services/perception/core/fpfh_ransac.h"

namespace cell::perception {
namespace {

std::string SourceDir() {
  const char* d = std::getenv("CELL_SOURCE_DIR");
  return d != nullptr ? d : ".";
}

// Area-uniform samples of the mesh surface with the triangles' (outward) normals.
Cloud SampleSurface(const model::TriangleMesh& mesh, float spacing, uint32_t seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> u(0.0f, 1.0f);
  Cloud out;
  for (const Eigen::Vector3i& t : mesh.triangles) {
    const Eigen::Vector3f a = mesh.vertices[t[0]], b = mesh.vertices[t[1]], c = mesh.vertices[t[2]];
    const Eigen::Vector3f cross = (b - a).cross(c - a);
    const float area = 0.5f * cross.norm();
    if (area <= 0) continue;
    const float expected = area / (spacing * spacing);
    int n = static_cast<int>(expected);
    if (u(rng) < expected - static_cast<float>(n)) ++n;
    for (int i = 0; i < n; ++i) {
      float r1 = u(rng), r2 = u(rng);
      if (r1 + r2 > 1) {
        r1 = 1 - r1;
        r2 = 1 - r2;
      }
      out.points.push_back(a + r1 * (b - a) + r2 * (c - a));
      out.normals.push_back(cross.normalized());
    }
  }
  return out;
}

Eigen::Isometry3d RandomPose(std::mt19937& rng) {
  std::normal_distribution<double> g(0.0, 1.0);
  std::uniform_real_distribution<double> u(-0.1, 0.1);
  Eigen::Quaterniond q(g(rng), g(rng), g(rng), g(rng));
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.linear() = q.normalized().toRotationMatrix();
  X.translation() = Eigen::Vector3d(u(rng), u(rng), 0.7 + u(rng));
  return X;
}

class FpfhTest : public ::testing::Test {
 protected:
  void SetUp() override {
    auto mesh = model::LoadMesh(SourceDir() + "/sim/assets/parts/bracket/mesh.ply");
    ASSERT_TRUE(mesh.ok()) << mesh.status();
    mesh_ = *mesh;
    model_ = SampleSurface(mesh_, 0.002f, 1);
    for (const auto& a : mesh_.vertices) {
      for (const auto& b : mesh_.vertices) diameter_ = std::max(diameter_, double((a - b).norm()));
    }
    params_.kind = EstimatorKind::kFpfhRansac;
    params_.sampling_rel = 0.04;
  }

  // The part at X_SP seen from the origin (faces toward the camera), plus a plane 1 cm behind
  // its farthest point, downsampled like PrepareScene.
  PreparedScene Scene(const Eigen::Isometry3d& X_SP, uint32_t seed, int* part_points) const {
    const Cloud part = Transformed(SampleSurface(mesh_, 0.003f, seed), X_SP);
    Cloud dense;
    float z_max = 0;
    for (size_t i = 0; i < part.size(); ++i) {
      if (part.normals[i].dot(-part.points[i]) <= 0) continue;
      dense.points.push_back(part.points[i]);
      dense.normals.push_back(part.normals[i]);
      z_max = std::max(z_max, part.points[i].z());
    }
    const Eigen::Vector3f c = X_SP.translation().cast<float>();
    for (float x = -0.25f; x <= 0.25f; x += 0.003f) {
      for (float y = -0.25f; y <= 0.25f; y += 0.003f) {
        dense.points.emplace_back(c.x() + x, c.y() + y, z_max + 0.01f);
        dense.normals.emplace_back(0.0f, 0.0f, -1.0f);
      }
    }
    PreparedScene scene;
    scene.voxel = static_cast<float>(params_.sampling_rel * diameter_);
    scene.cloud = VoxelDownsample(dense, scene.voxel);
    *part_points = 0;
    for (const auto& p : scene.cloud.points) *part_points += p.z() < z_max + 0.005f;
    return scene;
  }

  // Translation (m) and rotation (rad) error, modulo the bracket's 180° about z.
  static std::pair<double, double> Error(const Eigen::Isometry3d& est,
                                         const Eigen::Isometry3d& truth) {
    double best_t = 1e9, best_r = 1e9;
    for (double a : {0.0, M_PI}) {
      const Eigen::Isometry3d t = truth * Eigen::AngleAxisd(a, Eigen::Vector3d::UnitZ());
      const double r = Eigen::AngleAxisd(est.linear().transpose() * t.linear()).angle();
      if (r < best_r) {
        best_r = r;
        best_t = (est.translation() - t.translation()).norm();
      }
    }
    return {best_t, best_r};
  }

  model::TriangleMesh mesh_;
  Cloud model_;
  double diameter_ = 0;
  EstimatorParams params_;
};

TEST_F(FpfhTest, FindsBracketAtRandomPosesBeforeIcp) {
  auto est = BuildFpfhRansacEstimator(model_, diameter_, params_);
  ASSERT_TRUE(est.ok()) << est.status();
  EXPECT_EQ((*est)->kind(), EstimatorKind::kFpfhRansac);
  std::mt19937 rng(7);
  constexpr int kTrials = 10;
  int found = 0;
  for (int trial = 0; trial < kTrials; ++trial) {
    const Eigen::Isometry3d X_SP = RandomPose(rng);
    int part_points = 0;
    const PreparedScene scene = Scene(X_SP, 100 + trial, &part_points);
    EstimateRequest req;
    req.threads = 2;
    const auto hyps = (*est)->Estimate(scene, req);
    if (hyps.empty()) {
      std::printf("trial %d: no hypothesis (%d part points of %zu)\n", trial, part_points,
                  scene.cloud.size());
      continue;
    }
    const auto [t, r] = Error(hyps[0].X_SP, X_SP);
    std::printf("trial %d: %zu hypotheses, votes %.3f, error %.2f mm %.2f deg\n", trial,
                hyps.size(), hyps[0].votes, t * 1e3, r * 180 / M_PI);
    EXPECT_GT(hyps[0].votes, 0.0);
    EXPECT_LE(hyps[0].votes, 1.0);
    found += t <= 0.005 && r <= 5.0 * M_PI / 180.0;
  }
  EXPECT_GE(found, (kTrials * 9 + 9) / 10) << found << " of " << kTrials;
}

TEST_F(FpfhTest, ReferenceIndicesRestrictTheSearch) {
  auto est = BuildFpfhRansacEstimator(model_, diameter_, params_);
  ASSERT_TRUE(est.ok()) << est.status();
  std::mt19937 rng(11);
  const Eigen::Isometry3d X_SP = RandomPose(rng);
  int part_points = 0;
  const PreparedScene scene = Scene(X_SP, 5, &part_points);
  float z_plane = -1e9f;
  for (const auto& p : scene.cloud.points) z_plane = std::max(z_plane, p.z());
  EstimateRequest plane_only, part_only;
  for (int i = 0; i < static_cast<int>(scene.cloud.size()); ++i) {
    (scene.cloud.points[i].z() > z_plane - 0.004f ? plane_only : part_only)
        .reference_indices.push_back(i);
  }
  const auto on_part = (*est)->Estimate(scene, part_only);
  ASSERT_FALSE(on_part.empty());
  const auto [t, r] = Error(on_part[0].X_SP, X_SP);
  EXPECT_LE(t, 0.005);
  EXPECT_LE(r, 5.0 * M_PI / 180.0);
  // The plane alone holds no bracket.
  for (const PoseHypothesis& h : (*est)->Estimate(scene, plane_only)) {
    EXPECT_GT(Error(h.X_SP, X_SP).first, 0.005);
  }
  // Indices out of range only: nothing to search.
  EstimateRequest bad;
  bad.reference_indices = {-1, static_cast<int>(scene.cloud.size())};
  EXPECT_TRUE((*est)->Estimate(scene, bad).empty());
}

TEST_F(FpfhTest, SerializeLoadRoundTrip) {
  auto est = BuildFpfhRansacEstimator(model_, diameter_, params_);
  ASSERT_TRUE(est.ok()) << est.status();
  const std::string blob = (*est)->Serialize();
  ASSERT_EQ(blob.substr(0, kFpfhMagic.size()), kFpfhMagic);
  auto loaded = LoadFpfhRansacEstimator(blob);
  ASSERT_TRUE(loaded.ok()) << loaded.status();
  EXPECT_EQ((*loaded)->Serialize(), blob);
  EXPECT_EQ((*loaded)->kind(), EstimatorKind::kFpfhRansac);
  std::mt19937 rng(3);
  const Eigen::Isometry3d X_SP = RandomPose(rng);
  int part_points = 0;
  const PreparedScene scene = Scene(X_SP, 9, &part_points);
  const auto a = (*est)->Estimate(scene, {});
  const auto b = (*loaded)->Estimate(scene, {});
  ASSERT_EQ(a.size(), b.size());
  ASSERT_FALSE(a.empty());
  for (size_t i = 0; i < a.size(); ++i) {
    EXPECT_TRUE(a[i].X_SP.isApprox(b[i].X_SP, 1e-9));
    EXPECT_EQ(a[i].votes, b[i].votes);
  }
}

TEST_F(FpfhTest, BadBlobIsDataLoss) {
  auto est = BuildFpfhRansacEstimator(model_, diameter_, params_);
  ASSERT_TRUE(est.ok()) << est.status();
  const std::string blob = (*est)->Serialize();
  std::string flipped = blob;
  flipped[blob.size() / 2] ^= 0x5a;
  std::string foreign = blob;
  foreign.replace(0, 8, "CELLPPF1");
  for (const std::string& bad :
       {std::string(), std::string("CELLFPF1"), blob.substr(0, blob.size() - 1),
        blob.substr(0, blob.size() / 2), flipped, foreign, blob + "x"}) {
    auto r = LoadFpfhRansacEstimator(bad);
    EXPECT_EQ(r.status().code(), absl::StatusCode::kDataLoss) << bad.size() << " bytes";
  }
}

TEST_F(FpfhTest, BadModelIsInvalidArgument) {
  Cloud few;
  for (int i = 0; i < 9; ++i) {
    few.points.emplace_back(0.01f * i, 0.0f, 0.0f);
    few.normals.emplace_back(0.0f, 0.0f, 1.0f);
  }
  EXPECT_EQ(BuildFpfhRansacEstimator(few, 0.1, params_).status().code(),
            absl::StatusCode::kInvalidArgument);
  // Enough points, but they collapse into fewer than 10 after sampling.
  Cloud clump;
  for (int i = 0; i < 100; ++i) {
    clump.points.emplace_back(1e-5f * i, 0.0f, 0.0f);
    clump.normals.emplace_back(0.0f, 0.0f, 1.0f);
  }
  auto s = BuildFpfhRansacEstimator(clump, 0.2, params_);
  EXPECT_EQ(s.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_NE(s.status().message().find("after sampling"), std::string::npos) << s.status();
  Cloud no_normals = model_;
  no_normals.normals.clear();
  EXPECT_EQ(BuildFpfhRansacEstimator(no_normals, diameter_, params_).status().code(),
            absl::StatusCode::kInvalidArgument);
  EXPECT_EQ(BuildFpfhRansacEstimator(model_, 0.0, params_).status().code(),
            absl::StatusCode::kInvalidArgument);
  FpfhRansacOptions bad_options;
  bad_options.similarity = 1.0;
  EXPECT_EQ(BuildFpfhRansacEstimator(model_, diameter_, params_, bad_options).status().code(),
            absl::StatusCode::kInvalidArgument);
}

}  // namespace
}  // namespace cell::perception
