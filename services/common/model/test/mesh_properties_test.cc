#include "services/common/model/mesh_properties.h"

#include <gtest/gtest.h>

#include <random>

namespace cell::model {
namespace {

Shape Box(double x, double y, double z) {
  Shape s;
  s.type = ShapeType::kBox;
  s.size << x, y, z;
  return s;
}

TEST(MassPropertiesTest, MeshOfRotatedBoxMatchesAnalyticInertia) {
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> u(-1, 1);
  for (int trial = 0; trial < 20; ++trial) {
    const Shape box = Box(0.1 + 0.2 * std::abs(u(rng)), 0.05 + 0.1 * std::abs(u(rng)),
                          0.02 + 0.05 * std::abs(u(rng)));
    Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
    X.linear() = Eigen::Quaterniond(u(rng), u(rng), u(rng), u(rng)).normalized().toRotationMatrix();
    X.translation() << u(rng), u(rng), u(rng);
    const TriangleMesh mesh = Transformed(*Tessellate(box), X);
    const MassProperties numeric = ComputeMassProperties(mesh, 7100.0);
    const MassProperties exact = CombinedMassProperties({{box, X}}, 7100.0);
    EXPECT_NEAR(numeric.mass, exact.mass, 1e-6 * exact.mass);
    EXPECT_LT((numeric.com - exact.com).norm(), 1e-6);
    EXPECT_LT((numeric.inertia_com - exact.inertia_com).norm(), 1e-5 * exact.inertia_com.norm());
  }
}

TEST(MassPropertiesTest, CombinedUsesParallelAxis) {
  // Two unit cubes side by side = one 2 x 1 x 1 box.
  const MassProperties two =
      CombinedMassProperties({{Box(1, 1, 1), Eigen::Isometry3d(Eigen::Translation3d(-0.5, 0, 0))},
                              {Box(1, 1, 1), Eigen::Isometry3d(Eigen::Translation3d(0.5, 0, 0))}},
                             2.0);
  const MassProperties one = PrimitiveMassProperties(Box(2, 1, 1), 2.0);
  EXPECT_NEAR(two.mass, one.mass, 1e-12);
  EXPECT_LT(two.com.norm(), 1e-12);
  EXPECT_LT((two.inertia_com - one.inertia_com).norm(), 1e-12);
  const MassProperties scaled = ScaledToMass(one, 8.0);
  EXPECT_NEAR(scaled.inertia_com(0, 0), one.inertia_com(0, 0) * 2.0, 1e-12);
}

TEST(TopologyTest, DetectsHolesAndFlippedTriangles) {
  TriangleMesh cube = WeldVertices(*Tessellate(Box(1, 1, 1)));
  ASSERT_TRUE(CheckTopology(cube).oriented);
  TriangleMesh open = cube;
  open.triangles.pop_back();
  const TopologyReport r = CheckTopology(open);
  EXPECT_FALSE(r.watertight);
  EXPECT_EQ(r.boundary_edges, 3);
  TriangleMesh flipped = cube;
  std::swap(flipped.triangles[0][1], flipped.triangles[0][2]);
  const TopologyReport f = CheckTopology(flipped);
  EXPECT_TRUE(f.watertight);
  EXPECT_FALSE(f.oriented);
}

TEST(CastRayTest, HitsTheNearestFaceWithItsNormal) {
  const TriangleMesh cube = *Tessellate(Box(0.2, 0.2, 0.2));
  const auto hit = CastRay(cube, Eigen::Vector3d(-1, 0.01, 0.02), Eigen::Vector3d::UnitX(), 5.0);
  ASSERT_TRUE(hit.has_value());
  EXPECT_NEAR(hit->t, 0.9, 1e-7);  // float vertices
  EXPECT_LT((hit->normal - Eigen::Vector3d(-1, 0, 0)).norm(), 1e-7);
  EXPECT_FALSE(CastRay(cube, Eigen::Vector3d(-1, 0.5, 0), Eigen::Vector3d::UnitX(), 5.0));
  EXPECT_FALSE(CastRay(cube, Eigen::Vector3d(-1, 0, 0), Eigen::Vector3d::UnitX(), 0.5));
}

}  // namespace
}  // namespace cell::model
