// Ray casting on part meshes (the hierarchy against brute force, box overlap) and the contacts
// the pads make: across a box, glancing and tilted grasps, the stroke, missing the part, and
// the bracket's annotated grasps on its CAD mesh.
#include "services/grasp/core/contact.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <random>

#include "services/grasp/core/test/geometry_test_util.h"

namespace cell::grasp {
namespace {

using testing::BoxMesh;
using ::testing::HasSubstr;
using testing::TcpPose;

constexpr double kDeg = M_PI / 180.0;

// Brute force first hit: every triangle, two-sided.
MeshRaycaster::Hit BruteForce(const model::TriangleMesh& mesh, const Eigen::Vector3d& o,
                              const Eigen::Vector3d& d, double t_max) {
  MeshRaycaster::Hit best;
  best.t = t_max;
  for (const Eigen::Vector3i& f : mesh.triangles) {
    const Eigen::Vector3d a = mesh.vertices[f[0]].cast<double>();
    const Eigen::Vector3d b = mesh.vertices[f[1]].cast<double>();
    const Eigen::Vector3d c = mesh.vertices[f[2]].cast<double>();
    Eigen::Matrix3d M;
    M << -d, b - a, c - a;
    if (std::abs(M.determinant()) < 1e-20) continue;
    const Eigen::Vector3d tuv = M.inverse() * (o - a);
    if (tuv[0] <= 0 || tuv[0] > best.t || tuv[1] < 0 || tuv[2] < 0 || tuv[1] + tuv[2] > 1) {
      continue;
    }
    best.hit = true;
    best.t = tuv[0];
    best.n = (b - a).cross(c - a).normalized();
  }
  best.p = o + best.t * d;
  return best;
}

TEST(MeshRaycasterTest, BoxHitsFacesWithOutwardNormals) {
  const MeshRaycaster box(BoxMesh({0.05, 0.08, 0.04}));
  EXPECT_EQ(box.triangle_count(), 12);
  MeshRaycaster::Hit h = box.Cast({0.2, 0.01, 0.005}, {-1, 0, 0}, 1.0);
  ASSERT_TRUE(h.hit);
  EXPECT_NEAR(h.t, 0.175, 1e-7);  // float vertices
  EXPECT_TRUE(h.n.isApprox(Eigen::Vector3d::UnitX(), 1e-9)) << h.n.transpose();
  // From inside: the far face, seen from behind (n·dir > 0).
  h = box.Cast({0, 0, 0}, {0, 0, 1}, 1.0);
  ASSERT_TRUE(h.hit);
  EXPECT_NEAR(h.t, 0.02, 1e-7);
  EXPECT_GT(h.n.dot(Eigen::Vector3d::UnitZ()), 0.999);
  EXPECT_FALSE(box.Cast({0.2, 0.0, 0.0}, {-1, 0, 0}, 0.17).hit);  // short of the face
  EXPECT_FALSE(box.Cast({0.2, 0.0, 0.0}, {1, 0, 0}, 1.0).hit);    // away from it
}

TEST(MeshRaycasterTest, AgreesWithBruteForceOnTheBracket) {
  const model::TriangleMesh& mesh = testing::BracketMesh();
  ASSERT_GT(mesh.triangles.size(), 1000u);
  const auto t0 = std::chrono::steady_clock::now();
  const MeshRaycaster part(mesh);
  const double build_ms =
      std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  int hits = 0;
  std::vector<std::pair<Eigen::Vector3d, Eigen::Vector3d>> rays;
  for (int i = 0; i < 2000; ++i) {
    const Eigen::Vector3d o(0.12 * u(rng), 0.06 * u(rng), 0.03 + 0.05 * u(rng));
    const Eigen::Vector3d d = Eigen::Vector3d(u(rng), u(rng), u(rng)).normalized();
    rays.push_back({o, d});
    const MeshRaycaster::Hit fast = part.Cast(o, d, 0.3);
    const MeshRaycaster::Hit slow = BruteForce(mesh, o, d, 0.3);
    ASSERT_EQ(fast.hit, slow.hit) << "ray " << i;
    if (!fast.hit) continue;
    ++hits;
    EXPECT_NEAR(fast.t, slow.t, 1e-9) << "ray " << i;
    EXPECT_NEAR(fast.n.dot(slow.n), 1.0, 1e-6) << "ray " << i;
  }
  EXPECT_GT(hits, 300);
  const auto t1 = std::chrono::steady_clock::now();
  int n = 0;
  for (int rep = 0; rep < 50; ++rep) {
    for (const auto& [o, d] : rays) n += part.Cast(o, d, 0.3).hit;
  }
  const double us =
      std::chrono::duration<double, std::micro>(std::chrono::steady_clock::now() - t1).count() /
      (50.0 * rays.size());
  std::printf("bracket: %d triangles, hierarchy built in %.2f ms, %.2f us per ray (%d hits)\n",
              part.triangle_count(), build_ms, us, n);
}

TEST(MeshRaycasterTest, BoxOverlapTouchingClearAndInside) {
  const MeshRaycaster box(BoxMesh({0.05, 0.08, 0.04}));
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.translation() = Eigen::Vector3d(0.035, 0, 0);  // 0.02 wide: spans x 0.025..0.045
  EXPECT_TRUE(box.Intersects(X, {0.0201, 0.01, 0.01}));
  EXPECT_FALSE(box.Intersects(X, {0.0199, 0.01, 0.01}));
  X.translation() = Eigen::Vector3d::Zero();
  EXPECT_TRUE(box.Intersects(X, {0.01, 0.01, 0.01}));  // inside: no face crosses it
  // A big box around the whole part, and a box turned 45° reaching in at a corner.
  EXPECT_TRUE(box.Intersects(X, {1, 1, 1}));
  X.linear() = testing::Rz(M_PI / 4);
  X.translation() = Eigen::Vector3d(0.025 + 0.0079, 0.04 + 0.0079, 0);
  // Its face (0.01 from its centre) towards the part's corner, 0.0112 and 0.0098 away.
  EXPECT_FALSE(box.Intersects(X, {0.02, 0.02, 0.02}));
  X.translation() = Eigen::Vector3d(0.025 + 0.0069, 0.04 + 0.0069, 0);
  EXPECT_TRUE(box.Intersects(X, {0.02, 0.02, 0.02}));
}

class BoxContactTest : public ::testing::Test {
 protected:
  // Top down (approach -z of the box), the pad centre 5 mm above the box centre.
  ContactResult Grasp(const Eigen::Vector3d& closing, double stroke = 0.09,
                      const Eigen::Vector3d& at = Eigen::Vector3d::Zero()) const {
    Gripper g = testing::RobotGripper();
    g.width_max = stroke;
    const Eigen::Vector3d p = at + Eigen::Vector3d(0, 0, 0.005 + g.pad_center_z);
    return AnalyzeContacts(box_, g, TcpPose(p, {0, 0, -1}, closing), ContactOptions());
  }
  MeshRaycaster box_{BoxMesh({0.05, 0.08, 0.04})};
};

TEST_F(BoxContactTest, AcrossTheNarrowSideIsAntipodal) {
  const ContactResult r = Grasp({1, 0, 0});
  ASSERT_TRUE(r.found) << r.detail;
  EXPECT_EQ(r.rejection, Rejection::kNone) << r.detail;
  EXPECT_NEAR(r.width, 0.05, 1e-6);
  EXPECT_NEAR(r.antipodality, 1.0, 1e-9);
  EXPECT_NEAR(r.friction_margin, 1.0, 1e-6);
  EXPECT_NEAR(r.left.p.x(), 0.025, 1e-9);
  EXPECT_NEAR(r.right.p.x(), -0.025, 1e-9);
  EXPECT_TRUE(r.left.n.isApprox(Eigen::Vector3d::UnitX(), 1e-9));
  EXPECT_TRUE(r.right.n.isApprox(-Eigen::Vector3d::UnitX(), 1e-9));
  // The whole pad width and two rows along it touch the flat face: a real patch.
  EXPECT_GT(r.patch_radius, 0.008);
}

TEST_F(BoxContactTest, TiltedGraspScoresLowerAndGlancingLeavesTheCone) {
  const ContactResult straight = Grasp({1, 0, 0});
  const ContactResult tilted = Grasp({std::cos(15 * kDeg), std::sin(15 * kDeg), 0});
  ASSERT_TRUE(tilted.found) << tilted.detail;
  EXPECT_EQ(tilted.rejection, Rejection::kNone) << tilted.detail;
  EXPECT_NEAR(tilted.antipodality, std::cos(15 * kDeg), 1e-9);
  EXPECT_LT(tilted.friction_margin, straight.friction_margin - 0.3);
  // Only the pad's edge touches the turned face: a line contact, a smaller patch.
  EXPECT_LT(tilted.patch_radius, straight.patch_radius);

  const ContactResult glancing = Grasp({std::cos(40 * kDeg), std::sin(40 * kDeg), 0});
  ASSERT_TRUE(glancing.found) << glancing.detail;
  EXPECT_EQ(glancing.rejection, Rejection::kFrictionCone);
  EXPECT_NEAR(glancing.antipodality, std::cos(40 * kDeg), 1e-9);
  EXPECT_LT(glancing.antipodality, straight.antipodality - 0.2);
  EXPECT_EQ(glancing.friction_margin, 0.0);
  EXPECT_THAT(glancing.detail, HasSubstr("friction cone"));
  // The pad edge at x_T = +10 mm meets the x face first.
  EXPECT_NEAR(glancing.width, 2.0 * (0.025 / std::cos(40 * kDeg) + 0.01 * std::tan(40 * kDeg)),
              1e-6);
}

TEST_F(BoxContactTest, WideSideNeedsTheFullStroke) {
  const ContactResult fits = Grasp({0, 1, 0}, 0.09);
  ASSERT_TRUE(fits.found) << fits.detail;
  EXPECT_EQ(fits.rejection, Rejection::kNone) << fits.detail;
  EXPECT_NEAR(fits.width, 0.08, 1e-6);
  const ContactResult too_wide = Grasp({0, 1, 0}, 0.06);
  EXPECT_FALSE(too_wide.found);
  EXPECT_EQ(too_wide.rejection, Rejection::kWidthOutOfStroke);
  EXPECT_THAT(too_wide.detail, HasSubstr("wider than the stroke"));
  // A stroke just short of the part: the pads start 0.1 mm outside the stroke and meet it, but
  // the width is out of the stroke.
  const ContactResult just = Grasp({0, 1, 0}, 0.0799);
  EXPECT_TRUE(just.found);
  EXPECT_EQ(just.rejection, Rejection::kWidthOutOfStroke);
  EXPECT_THAT(just.detail, HasSubstr("outside the stroke"));
  // A minimum opening above the width.
  Gripper g = testing::RobotGripper();
  g.width_min = 0.06;
  const ContactResult small =
      AnalyzeContacts(box_, g, TcpPose({0, 0, -0.01}, {0, 0, -1}, {1, 0, 0}), ContactOptions());
  EXPECT_EQ(small.rejection, Rejection::kWidthOutOfStroke);
}

TEST_F(BoxContactTest, MissingThePartIsNoContact) {
  const ContactResult beside = Grasp({1, 0, 0}, 0.09, {0.2, 0, 0});
  EXPECT_FALSE(beside.found);
  EXPECT_EQ(beside.rejection, Rejection::kWidthOutOfStroke);
  EXPECT_THAT(beside.detail, HasSubstr("no contact"));
  // Above the part: the box is only beyond the fingertips (pad z 0.04 .. 0.11).
  const ContactResult above = Grasp({1, 0, 0}, 0.09, {0, 0, 0.07});
  EXPECT_FALSE(above.found);
  EXPECT_THAT(above.detail, HasSubstr("no contact"));
  // Off to one side along the closing axis: one pad meets the box, the other passes it and
  // meets it from the other side, so both touch (the gripper would shift the part).
  const ContactResult shifted = Grasp({1, 0, 0}, 0.09, {0.015, 0, 0});
  ASSERT_TRUE(shifted.found);
  EXPECT_NEAR(shifted.width, 0.05, 1e-6);
}

// The jaws close together: 1.5 mm off the box's centre is within the 2 mm the contacts may be
// off the jaws' centre; 10 mm is not (the first jaw would push the part 10 mm), and the detail
// says by how much.
TEST_F(BoxContactTest, OffCentreContactsAreRefused) {
  const ContactResult near = Grasp({1, 0, 0}, 0.09, {0.0015, 0, 0});
  EXPECT_EQ(near.rejection, Rejection::kNone) << near.detail;
  const ContactResult off = Grasp({1, 0, 0}, 0.09, {0.01, 0, 0});
  ASSERT_TRUE(off.found) << off.detail;
  EXPECT_NEAR(off.width, 0.05, 1e-6);
  EXPECT_EQ(off.rejection, Rejection::kCollisionTarget);
  EXPECT_NE(off.detail.find("10.0 mm off the jaws' centre"), std::string::npos) << off.detail;
}

TEST(BracketContactTest, AnnotatedGraspsHaveTheirWidths) {
  const model::PartType& bracket = testing::Bracket();
  const MeshRaycaster part(testing::BracketMesh());
  const Gripper g = testing::RobotGripper();
  ContactOptions o;
  o.friction_coefficient = bracket.material.friction;
  ASSERT_EQ(bracket.grasps.size(), 8u);
  for (const model::GraspAnnotation& a : bracket.grasps) {
    const ContactResult r = AnalyzeContacts(part, g, a.X_P_tcp, o);
    std::printf("%-24s width %.5f (annotated %.5f) antipodality %.4f friction %.3f patch %.4f %s\n",
                a.name.c_str(), r.width, a.width, r.antipodality, r.friction_margin, r.patch_radius,
                r.detail.c_str());
    ASSERT_TRUE(r.found) << a.name << ": " << r.detail;
    EXPECT_EQ(r.rejection, Rejection::kNone) << a.name << ": " << r.detail;
    EXPECT_NEAR(r.width, a.width, 1e-3) << a.name;
    EXPECT_GT(r.antipodality, 0.95) << a.name;
  }
}

TEST(BracketContactTest, AcrossTheTaperedLugIsOutsideTheCone) {
  // At the lug the plate narrows from 75 mm to the ring boss at 27° to the x axis: pads low
  // enough to meet the plate touch its tapered edges.
  const MeshRaycaster part(testing::BracketMesh());
  ContactOptions o;
  o.friction_coefficient = testing::Bracket().material.friction;
  const ContactResult r = AnalyzeContacts(part, testing::RobotGripper(),
                                          TcpPose({0.075, 0, 0.025}, {0, 0, -1}, {0, 1, 0}), o);
  ASSERT_TRUE(r.found) << r.detail;
  EXPECT_EQ(r.rejection, Rejection::kFrictionCone);
  EXPECT_NEAR(std::acos(r.antipodality), std::atan2(0.46, 0.89), 2 * kDeg);
  EXPECT_NEAR(r.left.p.x(), 0.065, 1e-9);  // the pad's edge nearer the plate meets it first
}

}  // namespace
}  // namespace cell::grasp
