// ICP refinement on a synthetic view of the bracket: converges from 5 mm / 3° off.
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <random>
#include <string>

#include "gtest/gtest.h"
#include "services/common/model/shapes.h"
#include "services/perception/core/refine.h"
#include "services/perception/core/test/synthetic_scene.h"

namespace cell::perception {
namespace {

std::string SourceDir() {
  const char* dir = std::getenv("CELL_SOURCE_DIR");
  return dir != nullptr ? dir : ".";
}

TEST(RefineTest, ConvergesFromFiveMillimetresAndThreeDegrees) {
  auto mesh = model::LoadMesh(SourceDir() + "/sim/assets/parts/bracket/mesh.ply");
  ASSERT_TRUE(mesh.ok()) << mesh.status();
  const Cloud dense = testing::SampleMesh(*mesh, 500000, 1);
  const Cloud model = testing::SampleMesh(*mesh, 4000, 3);  // exact surface points
  std::mt19937 rng(42);
  int converged = 0;
  for (int trial = 0; trial < 10; ++trial) {
    Eigen::Isometry3d X_CP = Eigen::Isometry3d::Identity();
    X_CP.linear() = testing::RandomRotation(&rng);
    X_CP.translation() = Eigen::Vector3d(0.02, -0.01, 0.6);
    const std::vector<testing::SceneObject> objects = {{&dense, X_CP}};
    const Cloud view = testing::RenderVisible(objects, testing::Camera(), 3, 0.0, &rng);
    const PreparedScene scene = PrepareScene(view, 0.002f, 0.2f, Eigen::Vector3f::Zero());
    // 5 mm along a random direction and 3° about a random axis.
    std::normal_distribution<double> g(0.0, 1.0);
    const Eigen::Vector3d dir = Eigen::Vector3d(g(rng), g(rng), g(rng)).normalized();
    const Eigen::Vector3d axis = Eigen::Vector3d(g(rng), g(rng), g(rng)).normalized();
    Eigen::Isometry3d start = X_CP;
    start.linear() = Eigen::AngleAxisd(3.0 * M_PI / 180.0, axis) * X_CP.linear();
    start.translation() += 0.005 * dir;
    IcpParams params;
    const IcpResult r = RefineIcp(model, scene, start, params);
    const double dt = (r.X_SP.translation() - X_CP.translation()).norm();
    // ADD: mean distance of the model points under the two poses.
    double add = 0.0;
    for (const Eigen::Vector3f& p : model.points) {
      add += (r.X_SP * p.cast<double>() - X_CP * p.cast<double>()).norm();
    }
    add /= static_cast<double>(model.size());
    const double dr = Eigen::AngleAxisd(r.X_SP.linear() * X_CP.linear().transpose()).angle();
    // Below 1 mm ADD from 5 mm / 3° off: the scene is voxel centroids at 2 mm with normals
    // averaged across the bracket's many edges, which biases the fit by up to ~0.7 mm (the
    // perception bar is 2 mm for the whole pipeline).
    EXPECT_LT(add, 1e-3) << "trial " << trial;
    EXPECT_LT(dt, 1e-3) << "trial " << trial;
    EXPECT_LT(dr, 0.5 * M_PI / 180.0) << "trial " << trial;
    // Candidates are the camera-facing model points, including those the part hides from
    // itself (ICP does no self-occlusion test), which never find a match.
    EXPECT_GT(r.inliers, r.candidates / 10) << "trial " << trial;
    EXPECT_LT(r.rmse, 1e-3);
    EXPECT_GT(r.information.trace(), 0.0);
    std::printf(
        "trial %d: add %.3f mm dt %.3f mm dr %.3f deg it %d conv %d inl %d/%d rmse %.2f mm\n",
        trial, add * 1e3, dt * 1e3, dr * 180 / M_PI, r.iterations, r.converged, r.inliers,
        r.candidates, r.rmse * 1e3);
    converged += r.converged;
  }
  EXPECT_GE(converged, 8);
}

TEST(RefineTest, EmptySceneLeavesThePose) {
  Cloud model;
  model.points = {{0, 0, 0}, {0.01f, 0, 0}};
  model.normals = {{0, 0, 1}, {0, 0, 1}};
  PreparedScene scene;
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.translation() = Eigen::Vector3d(1, 2, 3);
  const IcpResult r = RefineIcp(model, scene, X, IcpParams());
  EXPECT_TRUE(r.X_SP.isApprox(X));
  EXPECT_EQ(r.inliers, 0);
  EXPECT_FALSE(r.converged);
}

}  // namespace
}  // namespace cell::perception
