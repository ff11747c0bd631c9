// AddS against a brute-force reference on random clouds and poses; SymmetricPoseError modulo
// a model's symmetries (by hand and on the bracket loaded by ModelLibrary).
#include <cmath>
#include <cstdlib>
#include <random>

#include "absl/strings/str_cat.h"
#include "gtest/gtest.h"
#include "services/perception/core/part_model.h"

namespace cell::perception {
namespace {

Cloud RandomCloud(std::mt19937& rng, int n, float extent) {
  std::uniform_real_distribution<float> u(-extent, extent);
  Cloud c;
  for (int i = 0; i < n; ++i) c.points.emplace_back(u(rng), u(rng), u(rng));
  return c;
}

Eigen::Isometry3d RandomPose(std::mt19937& rng, double translation) {
  std::normal_distribution<double> g(0.0, 1.0);
  std::uniform_real_distribution<double> u(-translation, translation);
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.linear() = Eigen::Quaterniond(g(rng), g(rng), g(rng), g(rng)).normalized().toRotationMatrix();
  X.translation() = Eigen::Vector3d(u(rng), u(rng), u(rng));
  return X;
}

double BruteAddS(const Cloud& m, const Eigen::Isometry3d& X_a, const Eigen::Isometry3d& X_b) {
  double sum = 0.0;
  for (const Eigen::Vector3f& p : m.points) {
    double best = INFINITY;
    for (const Eigen::Vector3f& q : m.points) {
      best = std::min(best, (X_a * p.cast<double>() - X_b * q.cast<double>()).norm());
    }
    sum += best;
  }
  return sum / m.size();
}

Eigen::Isometry3d RotZ(double angle, const Eigen::Vector3d& about = Eigen::Vector3d::Zero()) {
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.linear() = Eigen::AngleAxisd(angle, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  X.translation() = about - X.linear() * about;
  return X;
}

TEST(AddSTest, IdenticalPosesGiveZero) {
  std::mt19937 rng(1);
  const Cloud m = RandomCloud(rng, 500, 0.1f);
  const Eigen::Isometry3d X = RandomPose(rng, 1.0);
  EXPECT_NEAR(AddS(m, X, X), 0.0, 1e-6);
  EXPECT_EQ(AddS(Cloud{}, X, X), 0.0);
}

TEST(AddSTest, SmallTranslationOfASparseCloudIsThatTranslation) {
  // Points at least 10 cm apart: moved by 2 mm, each one's nearest point is itself.
  std::mt19937 rng(2);
  Cloud m;
  while (m.size() < 60) {
    const Cloud c = RandomCloud(rng, 1, 1.0f);
    bool far = true;
    for (const Eigen::Vector3f& p : m.points) far = far && (p - c.points[0]).norm() > 0.1f;
    if (far) m.points.push_back(c.points[0]);
  }
  Eigen::Isometry3d X_b = Eigen::Isometry3d::Identity();
  X_b.translation() = Eigen::Vector3d(0.0012, -0.0016, 0.0);  // 2 mm
  EXPECT_NEAR(AddS(m, Eigen::Isometry3d::Identity(), X_b), 0.002, 1e-6);
}

TEST(AddSTest, MatchesBruteForceOnRandomCloudsAndPoses) {
  std::mt19937 rng(3);
  for (int trial = 0; trial < 40; ++trial) {
    // Mixed scales: dense and sparse clouds, poses near and far (queries outside the grid).
    const Cloud m = RandomCloud(rng, 50 + 20 * trial, trial % 2 ? 0.05f : 0.3f);
    const Eigen::Isometry3d X_a = RandomPose(rng, 0.5);
    const Eigen::Isometry3d X_b =
        trial % 3 == 0 ? X_a * RandomPose(rng, 0.01) : RandomPose(rng, 0.5);
    EXPECT_NEAR(AddS(m, X_a, X_b), BruteAddS(m, X_a, X_b), 1e-6) << "trial " << trial;
  }
}

TEST(SymmetricPoseErrorTest, ModuloSymmetriesByHand) {
  PartModel m;
  const Eigen::Vector3d c(0.0, 0.0, 0.02);
  m.centroid_P = c;
  m.symmetries = {RotZ(M_PI, c)};
  std::mt19937 rng(4);
  for (int trial = 0; trial < 20; ++trial) {
    const Eigen::Isometry3d truth = RandomPose(rng, 1.0);
    // The symmetric pose is no error at all.
    PoseError e = SymmetricPoseError(m, truth * RotZ(M_PI, c), truth);
    EXPECT_NEAR(e.rotation, 0.0, 1e-6);
    EXPECT_NEAR(e.translation, 0.0, 1e-9);
    // 90° off is 90° off either way round.
    e = SymmetricPoseError(m, truth * RotZ(M_PI / 2, c), truth);
    EXPECT_NEAR(e.rotation, M_PI / 2, 1e-6);
    // Near the symmetric pose: the error is measured from it (angle 0.1 rad, 3 mm).
    Eigen::Isometry3d est = truth * RotZ(M_PI + 0.1, c);
    est.translation() += Eigen::Vector3d(0.003, 0, 0);
    e = SymmetricPoseError(m, est, truth);
    EXPECT_NEAR(e.rotation, 0.1, 1e-6);
    EXPECT_NEAR(e.translation, 0.003, 1e-9);
  }
  // Without the symmetry the same pose is π off.
  m.symmetries.clear();
  const PoseError e = SymmetricPoseError(m, RotZ(M_PI, c), Eigen::Isometry3d::Identity());
  EXPECT_NEAR(e.rotation, M_PI, 1e-6);
  EXPECT_NEAR(e.translation, 0.0, 1e-9);  // the axis passes through the origin
}

TEST(SymmetricPoseErrorTest, BracketRotatedHalfATurnAboutZIsNoError) {
  const char* source = std::getenv("CELL_SOURCE_DIR");
  ASSERT_NE(source, nullptr) << "CELL_SOURCE_DIR is not set (ctest sets it)";
  ModelLibrary lib({});
  PartModelSpec spec;
  spec.part_type = "bracket";
  spec.mesh_path = absl::StrCat(source, "/sim/assets/parts/bracket/mesh.stl");
  absl::StatusOr<LoadedModel> bracket = lib.Load(spec);
  ASSERT_TRUE(bracket.ok()) << bracket.status();
  const PartModel& m = *bracket->model;

  Eigen::Isometry3d truth = Eigen::Isometry3d::Identity();
  truth.linear() = Eigen::AngleAxisd(0.7, Eigen::Vector3d(1, 2, 3).normalized()).toRotationMatrix();
  truth.translation() = Eigen::Vector3d(0.4, -0.1, 0.25);
  const Eigen::Isometry3d flipped = truth * RotZ(M_PI);
  const PoseError e = SymmetricPoseError(m, flipped, truth);
  EXPECT_NEAR(e.rotation, 0.0, 1e-6);
  EXPECT_NEAR(e.translation, 0.0, 1e-6);
  // The bracket's surface maps onto itself: ADD-S of the flip is within the sampling, while the
  // same points' distance (ADD) is the part's size.
  const double sampling = 0.04 * m.diameter;
  EXPECT_LT(AddS(m.points, flipped, truth), 0.5 * sampling);
  EXPECT_GT(AddS(m.points, truth * RotZ(M_PI / 2), truth), 0.5 * sampling);
}

}  // namespace
}  // namespace cell::perception
