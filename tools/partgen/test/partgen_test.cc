// The generated part types are real solids: one closed, outward surface with the right number
// of through holes (genus), the mass the design states, collision primitives close to the mesh
// that keep the bolt holes open, grasps that are antipodal on the mesh and fit the gripper, and
// the holes where the fixture's pins go.

#include <gtest/gtest.h>

#include <cmath>

#include "services/common/model/mesh_properties.h"
#include "tools/partgen/grasp_check.h"
#include "tools/partgen/part_design.h"
#include "tools/partgen/polygon.h"
#include "tools/partgen/prism_mesh.h"

namespace cell::partgen {
namespace {

TEST(PolygonTest, TriangulatesASquareWithTwoHolesWithTheRightArea) {
  const Loop2 outer = {{0, 0}, {1, 0}, {1, 1}, {0, 1}};
  const std::vector<Loop2> holes = {Reversed(Circle({0.3, 0.5}, 0.1, 32)),
                                    Reversed(Circle({0.7, 0.5}, 0.15, 32))};
  auto tris = TriangulateWithHoles(outer, holes);
  ASSERT_TRUE(tris.ok()) << tris.status();
  std::vector<Eigen::Vector2d> pts(outer);
  for (const Loop2& h : holes) pts.insert(pts.end(), h.begin(), h.end());
  double area = 0;
  for (const auto& t : *tris) {
    const double a2 = (pts[t[1]] - pts[t[0]]).x() * (pts[t[2]] - pts[t[0]]).y() -
                      (pts[t[1]] - pts[t[0]]).y() * (pts[t[2]] - pts[t[0]]).x();
    EXPECT_GT(a2, 0) << "every triangle counter-clockwise";
    area += a2 / 2;
  }
  const double expected = 1.0 + (SignedArea2(holes[0]) + SignedArea2(holes[1])) / 2;
  EXPECT_NEAR(area, expected, 1e-12);
  EXPECT_EQ(tris->size(), 4u + 64u + 2u * 2u - 2u);  // n + 2 h - 2 for n vertices, h holes
  EXPECT_FALSE(TriangulateWithHoles(Reversed(outer), {}).ok());
}

TEST(PrismMeshTest, PlateWithABossIsClosedAndHasTheAnalyticVolume) {
  PrismMesh pm;
  const int outer = pm.AddLoop({{-0.1, -0.05}, {0.1, -0.05}, {0.1, 0.05}, {-0.1, 0.05}});
  const int hole = pm.AddLoop(Reversed(Circle({0, 0}, 0.01, 64)));
  const int boss = pm.AddLoop(Circle({0, 0}, 0.03, 64));
  const int base = pm.AddPrism(outer, {hole}, 0, 0.02, -1);
  pm.AddPrism(boss, {hole}, 0.02, 0.05, base);
  auto mesh = pm.Build();
  ASSERT_TRUE(mesh.ok()) << mesh.status();
  const model::TopologyReport topo = model::CheckTopology(*mesh);
  EXPECT_TRUE(topo.oriented);
  EXPECT_EQ(topo.euler_characteristic, 0);  // genus 1: one through hole
  const double polygon = [](double r) { return 0.5 * 64 * r * r * std::sin(2 * M_PI / 64); }(1);
  const double volume = 0.2 * 0.1 * 0.02 + polygon * (0.03 * 0.03 * 0.03 - 0.01 * 0.01 * 0.05);
  EXPECT_NEAR(model::ComputeMassProperties(*mesh, 1).volume, volume, 1e-9);
  // Normals split at the 90 deg edges: flat faces keep exact normals.
  const model::TriangleMesh split = SplitAtCreases(*mesh, 30);
  for (size_t i = 0; i < split.vertices.size(); ++i) {
    if (std::abs(split.vertices[i].z() - 0.02f) < 1e-6 && std::abs(split.vertices[i].x()) > 0.09f) {
      // a vertex on the plate's top outer corner: its normal is +z, +x/-x or +y/-y, exactly.
      EXPECT_NEAR(split.normals[i].cwiseAbs().maxCoeff(), 1.0f, 1e-6f);
    }
  }
  EXPECT_TRUE(model::CheckTopology(model::WeldVertices(split)).oriented);
}

class PartDesignTest : public ::testing::TestWithParam<std::string> {};

TEST_P(PartDesignTest, IsASolidCastPart) {
  absl::StatusOr<PartDesign> d = MakePart(GetParam());
  ASSERT_TRUE(d.ok()) << d.status();
  const model::TopologyReport topo = model::CheckTopology(d->mesh);
  EXPECT_TRUE(topo.oriented) << "boundary " << topo.boundary_edges << " non-manifold "
                             << topo.non_manifold_edges;
  EXPECT_EQ(topo.components, 1);
  // Genus = number of through holes (the bolt holes and the bore).
  EXPECT_EQ(topo.euler_characteristic, 2 - 2 * static_cast<int>(d->holes.size()));
  EXPECT_GE(d->mesh.triangles.size(), 2000u);
  EXPECT_LE(d->mesh.triangles.size(), 20000u);
  const model::MassProperties mp = model::ComputeMassProperties(d->mesh, d->density);
  if (GetParam() == "bracket") {
    EXPECT_NEAR(mp.mass, 2.3, 0.1);
    const model::BoundingBox box = model::ComputeBoundingBox(d->mesh);
    EXPECT_GE(box.max.x() - box.min.x(), 0.16);
    EXPECT_LE(box.max.x() - box.min.x(), 0.20);
  } else {
    EXPECT_GE(mp.mass, 1.0);
    EXPECT_LE(mp.mass, 2.0);
  }
  // Inertia: positive definite and the symmetric part's products vanish.
  EXPECT_GT(mp.inertia_com.diagonal().minCoeff(), 0);
  EXPECT_LT(std::abs(mp.inertia_com(0, 1)), 1e-9);

  // Collision primitives: at most 12, volume close to the mesh's (the flange's d60 bore is
  // filled: +0.11 l of its 0.27 l), centre of mass within 5 mm.
  EXPECT_LE(d->collision.size(), 12u);
  const model::MassProperties prim = model::CombinedMassProperties(d->collision, 1.0);
  EXPECT_GT(prim.volume, 0.9 * mp.volume);
  EXPECT_LT(prim.volume, 1.3 * mp.volume);
  EXPECT_LT((prim.com - mp.com).norm(), 0.005);

  // Through holes: a ray along each hole's axis passes through the part without a hit, and so
  // does the fixture pin's surface (radius 6.25 mm) inside the hole; both in the mesh and in the
  // collision primitives (a point on the pin is outside every primitive).
  for (const HoleFeature& h : d->holes) {
    const Eigen::Vector3d below = h.centre_P - Eigen::Vector3d(0, 0, 0.01);
    EXPECT_FALSE(model::CastRay(d->mesh, below, Eigen::Vector3d::UnitZ(), 0.2)) << h.name;
    if (h.radius != kBoltHoleRadius) continue;
    for (int k = 0; k < 16; ++k) {
      const double a = 2 * M_PI * k / 16;
      const Eigen::Vector3d p = below + 0.00625 * Eigen::Vector3d(std::cos(a), std::sin(a), 0);
      EXPECT_FALSE(model::CastRay(d->mesh, p, Eigen::Vector3d::UnitZ(), 0.2)) << h.name;
      for (double z : {0.002, 0.005}) {
        const Eigen::Vector3d q = p + Eigen::Vector3d(0, 0, 0.01 + z);
        for (const model::PlacedShape& s : d->collision) {
          const Eigen::Vector3d l = s.X_parent_shape.inverse() * q;
          const bool inside = s.shape.type == model::ShapeType::kBox
                                  ? (l.cwiseAbs() - 0.5 * s.shape.size).maxCoeff() < 0
                                  : std::hypot(l.x(), l.y()) < s.shape.radius &&
                                        std::abs(l.z()) < s.shape.length / 2;
          EXPECT_FALSE(inside) << h.name << ": the pin hits a collision primitive";
        }
      }
    }
  }
  // Seated on the fixture: the bottom face is on the plate (z = 0 in the fixture frame) and two
  // bolt holes sit on the pin line at +-kPinOffset.
  int on_pins = 0;
  for (const HoleFeature& h : d->holes) {
    const Eigen::Vector3d p_F = d->X_fixture_P * h.centre_P;
    if (std::abs(std::abs(p_F.x()) - kPinOffset) < 1e-9 && std::abs(p_F.y()) < 1e-9) ++on_pins;
  }
  EXPECT_EQ(on_pins, 2);
  EXPECT_NEAR((d->X_fixture_P * Eigen::Vector3d(0, 0, 0)).z(), 0, 1e-12);

  // Grasps: several, each antipodal and narrower than the gripper.
  EXPECT_GE(d->grasps.size(), 4u);
  for (const GraspCandidate& g : d->grasps) {
    const GraspEvaluation e = EvaluateGrasp(d->mesh, mp.com, g.X_P_tcp);
    EXPECT_TRUE(e.valid) << g.name << ": " << e.reason;
    EXPECT_LT(e.width, 0.085) << g.name;
    EXPECT_GT(e.quality, 0.2) << g.name;
    EXPECT_LT(
        (g.X_P_tcp.linear().transpose() * g.X_P_tcp.linear() - Eigen::Matrix3d::Identity()).norm(),
        1e-12);
  }
  // Symmetry: the mesh maps onto itself (its mass properties do) under the stated rotation.
  const int n = d->symmetry_orders.z();
  const Eigen::Isometry3d R(Eigen::AngleAxisd(2 * M_PI / n, Eigen::Vector3d::UnitZ()));
  const model::MassProperties rotated =
      model::ComputeMassProperties(model::Transformed(d->mesh, R), d->density);
  EXPECT_LT((rotated.inertia_com - mp.inertia_com).norm(), 1e-6 * mp.inertia_com.norm());
}

TEST_P(PartDesignTest, AntipodalCheckRejectsBadGrasps) {
  absl::StatusOr<PartDesign> d = MakePart(GetParam());
  ASSERT_TRUE(d.ok());
  const Eigen::Vector3d com = model::ComputeMassProperties(d->mesh, d->density).com;
  // Jaws closing along the part's length (x): wider than the gripper, or jaws inside the part.
  Eigen::Isometry3d X = d->grasps.front().X_P_tcp;
  X.linear() = Eigen::AngleAxisd(M_PI / 2, Eigen::Vector3d::UnitZ()).toRotationMatrix() *
               Eigen::AngleAxisd(M_PI, Eigen::Vector3d::UnitX()).toRotationMatrix();
  X.translation() << 0, 0, 0.003;
  EXPECT_FALSE(EvaluateGrasp(d->mesh, com, X).valid);
  // Far away from the part: nothing to grasp.
  Eigen::Isometry3d away = d->grasps.front().X_P_tcp;
  away.translation() += Eigen::Vector3d(0.5, 0, 0);
  const GraspEvaluation e = EvaluateGrasp(d->mesh, com, away);
  EXPECT_FALSE(e.valid);
  EXPECT_EQ(e.reason, "no antipodal contact");
}

INSTANTIATE_TEST_SUITE_P(AllParts, PartDesignTest, ::testing::ValuesIn(PartNames()));

TEST(PartDesignTest, UnknownPartIsNotFound) {
  EXPECT_EQ(MakePart("sprocket").status().code(), absl::StatusCode::kNotFound);
}

}  // namespace
}  // namespace cell::partgen
