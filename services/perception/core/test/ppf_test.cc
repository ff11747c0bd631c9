// PPF on synthetic views of the bracket among clutter (other copies, a plane): estimate + ICP
// within 2 mm and 1° (modulo the bracket's 180° symmetry about z) on >= 95 % of 40 poses;
// the serialized estimator gives the same hypotheses; results do not depend on the threads.
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <random>
#include <string>

#include "gtest/gtest.h"
#include "services/common/model/shapes.h"
#include "services/perception/core/ppf.h"
#include "services/perception/core/refine.h"
#include "services/perception/core/test/synthetic_scene.h"

namespace cell::perception {
namespace {

std::string SourceDir() {
  const char* dir = std::getenv("CELL_SOURCE_DIR");
  return dir != nullptr ? dir : ".";
}

struct Bracket {
  model::TriangleMesh mesh;
  Cloud dense;  // for rendering
  Cloud model;  // the estimator's input (area-uniform samples with normals)
  Cloud icp;    // ICP model
  double diameter = 0.0;
};

const Bracket& GetBracket() {
  static const Bracket* bracket = [] {
    auto* b = new Bracket;
    auto mesh = model::LoadMesh(SourceDir() + "/sim/assets/parts/bracket/mesh.ply");
    if (!mesh.ok()) return b;
    b->mesh = *mesh;
    b->diameter = testing::MeshDiameter(b->mesh);
    b->dense = testing::SampleMesh(b->mesh, 500000, 1);
    b->model = testing::SampleMesh(b->mesh, 20000, 2);
    b->icp = VoxelDownsample(b->dense, 0.004f);
    return b;
  }();
  return *bracket;
}

// Rotation and translation error modulo the 180° turn about z of P.
void PoseError(const Eigen::Isometry3d& X, const Eigen::Isometry3d& truth, double* dt, double* dr) {
  *dt = 1e9;
  *dr = 1e9;
  for (int k = 0; k < 2; ++k) {
    Eigen::Isometry3d T = truth;
    if (k == 1) T.linear() = truth.linear() * Eigen::AngleAxisd(M_PI, Eigen::Vector3d::UnitZ());
    const double r = Eigen::AngleAxisd(X.linear() * T.linear().transpose()).angle();
    if (r < *dr) {
      *dr = r;
      *dt = (X.translation() - T.translation()).norm();
    }
  }
}

struct Scene {
  PreparedScene prepared;
  std::vector<Eigen::Isometry3d> truths;  // every bracket copy, X_CP
};

Scene MakeScene(const Bracket& b, const Cloud& plane, std::mt19937* rng) {
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  Scene s;
  std::vector<testing::SceneObject> objects;
  const Eigen::Vector3d centres[3] = {{0.0, 0.0, 0.6}, {-0.22, 0.05, 0.65}, {0.22, -0.04, 0.62}};
  for (const Eigen::Vector3d& c : centres) {
    Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
    X.linear() = testing::RandomRotation(rng);
    X.translation() = c + 0.02 * Eigen::Vector3d(u(*rng), u(*rng), u(*rng));
    s.truths.push_back(X);
  }
  for (const Eigen::Isometry3d& X : s.truths) objects.push_back({&b.dense, X});
  Eigen::Isometry3d X_plane = Eigen::Isometry3d::Identity();
  X_plane.linear() = Eigen::AngleAxisd(M_PI + 0.3 * u(*rng), Eigen::Vector3d::UnitX()) *
                     Eigen::AngleAxisd(0.3 * u(*rng), Eigen::Vector3d::UnitY()).toRotationMatrix();
  X_plane.translation() = Eigen::Vector3d(0, 0, 0.78);
  objects.push_back({&plane, X_plane});
  const Cloud view = testing::RenderVisible(objects, testing::Camera(), 3, 0.0005, rng);
  s.prepared = PrepareScene(view, static_cast<float>(0.04 * b.diameter),
                            static_cast<float>(b.diameter), Eigen::Vector3f::Zero());
  return s;
}

TEST(PpfTest, FindsTheBracketAmongClutter) {
  const Bracket& b = GetBracket();
  ASSERT_FALSE(b.mesh.vertices.empty()) << "bracket mesh missing under " << SourceDir();
  auto estimator = BuildPpfEstimator(b.model, b.diameter, EstimatorParams());
  ASSERT_TRUE(estimator.ok()) << estimator.status();
  const Cloud plane = testing::SamplePlane(1.2, 400000, 3);
  std::mt19937 rng(2024);
  constexpr int kTrials = 40;
  int found = 0;
  for (int trial = 0; trial < kTrials; ++trial) {
    const Scene s = MakeScene(b, plane, &rng);
    EstimateRequest request;
    const std::vector<PoseHypothesis> hyps = (*estimator)->Estimate(s.prepared, request);
    IcpResult best;
    if (!testing::RefineBest(b.icp, s.prepared, hyps, 4, 10, &best)) continue;
    double best_dt = 1e9, best_dr = 1e9;
    for (const Eigen::Isometry3d& truth : s.truths) {
      double dt, dr;
      PoseError(best.X_SP, truth, &dt, &dr);
      if (dr < best_dr) {
        best_dr = dr;
        best_dt = dt;
      }
    }
    const bool ok = best_dt <= 0.002 && best_dr <= M_PI / 180.0;
    found += ok;
    if (!ok) {
      std::printf("trial %d: %zu hypotheses, error %.2f mm %.2f deg\n", trial, hyps.size(),
                  best_dt * 1e3, best_dr * 180.0 / M_PI);
    }
  }
  EXPECT_GE(found, kTrials * 95 / 100);
}

TEST(PpfTest, SerializedEstimatorAndThreadCountGiveTheSameHypotheses) {
  const Bracket& b = GetBracket();
  ASSERT_FALSE(b.mesh.vertices.empty());
  auto estimator = BuildPpfEstimator(b.model, b.diameter, EstimatorParams());
  ASSERT_TRUE(estimator.ok()) << estimator.status();
  const std::string blob = (*estimator)->Serialize();
  ASSERT_EQ(blob.substr(0, kPpfMagic.size()), kPpfMagic);
  auto loaded = LoadPpfEstimator(blob);
  ASSERT_TRUE(loaded.ok()) << loaded.status();
  EXPECT_EQ((*loaded)->Serialize(), blob);
  EXPECT_EQ((*loaded)->kind(), EstimatorKind::kPpf);
  const Cloud plane = testing::SamplePlane(1.2, 400000, 3);
  std::mt19937 rng(7);
  const Scene s = MakeScene(b, plane, &rng);
  EstimateRequest one, two;
  one.threads = 1;
  two.threads = 2;
  const auto a = (*estimator)->Estimate(s.prepared, one);
  const auto c = (*loaded)->Estimate(s.prepared, two);
  ASSERT_FALSE(a.empty());
  ASSERT_EQ(a.size(), c.size());
  for (size_t i = 0; i < a.size(); ++i) {
    EXPECT_EQ(a[i].votes, c[i].votes);
    EXPECT_TRUE(a[i].X_SP.matrix() == c[i].X_SP.matrix()) << "hypothesis " << i;
  }
  // Truncated and foreign blobs.
  for (size_t cut : {size_t{0}, size_t{4}, size_t{12}, blob.size() / 2, blob.size() - 1}) {
    auto bad = LoadPpfEstimator(blob.substr(0, cut));
    EXPECT_EQ(bad.status().code(), absl::StatusCode::kDataLoss) << "cut at " << cut;
  }
  EXPECT_EQ(LoadPpfEstimator(blob + "x").status().code(), absl::StatusCode::kDataLoss);
  EXPECT_EQ(LoadPpfEstimator("CELLFPF1....").status().code(), absl::StatusCode::kDataLoss);
}

TEST(PpfTest, StopPredicateAndBadInput) {
  const Bracket& b = GetBracket();
  ASSERT_FALSE(b.mesh.vertices.empty());
  auto estimator = BuildPpfEstimator(b.model, b.diameter, EstimatorParams());
  ASSERT_TRUE(estimator.ok());
  const Cloud plane = testing::SamplePlane(1.2, 400000, 3);
  std::mt19937 rng(9);
  const Scene s = MakeScene(b, plane, &rng);
  EstimateRequest stopped;
  stopped.stop = [] { return true; };
  EXPECT_TRUE((*estimator)->Estimate(s.prepared, stopped).empty());
  EXPECT_TRUE((*estimator)->Estimate(PreparedScene(), EstimateRequest()).empty());

  Cloud no_normals = b.model;
  no_normals.normals.clear();
  EXPECT_EQ(BuildPpfEstimator(no_normals, b.diameter, EstimatorParams()).status().code(),
            absl::StatusCode::kInvalidArgument);
  EXPECT_EQ(BuildPpfEstimator(b.model, 0.0, EstimatorParams()).status().code(),
            absl::StatusCode::kInvalidArgument);
  Cloud tiny;
  tiny.points.assign(5, Eigen::Vector3f::Zero());
  tiny.normals.assign(5, Eigen::Vector3f::UnitZ());
  EXPECT_EQ(BuildPpfEstimator(tiny, 0.1, EstimatorParams()).status().code(),
            absl::StatusCode::kInvalidArgument);
}

}  // namespace
}  // namespace cell::perception
