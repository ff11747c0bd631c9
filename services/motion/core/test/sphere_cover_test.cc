// The sphere cover is conservative: dense samples of every triangle (Panda meshes) and of every
// primitive surface (humanoid) lie inside a sphere, inside one of its patches' sphere and box,
// with the shape's bit set.
#include <algorithm>
#include <cmath>
#include <random>

#include "gtest/gtest.h"
#include "services/motion/core/sphere_cover.h"
#include "services/motion/core/test/collision_test_util.h"

namespace cell::motion {
namespace {

using testing::Humanoid;
using testing::Panda;

bool Covered(const SphereCover& cover, int shape, const Eigen::Vector3d& p) {
  const uint64_t bit = uint64_t{1} << std::min(shape, 63);
  for (const CoverSphere& s : cover.spheres) {
    if ((p - s.centre).norm() > s.radius) continue;
    for (int k = s.first_patch; k < s.end_patch; ++k) {
      const CoverSphere& q = cover.patches[k];
      if (!(q.shape_mask & bit) || (p - q.centre).norm() > q.radius) continue;
      const Eigen::Vector3d l = q.box_axes.transpose() * (p - q.box_centre);
      if ((l.cwiseAbs() - q.box_half).maxCoeff() <= 0) return true;
    }
  }
  return false;
}

// Points on a triangle: corners, edge points and uniform samples, about one per `spacing`².
std::vector<Eigen::Vector3d> SampleTriangle(const Eigen::Vector3d& a, const Eigen::Vector3d& b,
                                            const Eigen::Vector3d& c, double spacing,
                                            std::mt19937_64& rng) {
  std::vector<Eigen::Vector3d> out = {
      a, b, c, (a + b) / 2, (b + c) / 2, (c + a) / 2, (a + b + c) / 3};
  const double area = 0.5 * (b - a).cross(c - a).norm();
  const int n = 4 + static_cast<int>(area / (spacing * spacing));
  std::uniform_real_distribution<double> u(0, 1);
  for (int i = 0; i < n; ++i) {
    double s = u(rng), t = u(rng);
    if (s + t > 1) s = 1 - s, t = 1 - t;
    out.push_back(a + s * (b - a) + t * (c - a));
  }
  for (int i = 0; i < 8; ++i) {
    const double t = u(rng);
    out.push_back(a + t * (b - a));
    out.push_back(b + t * (c - b));
    out.push_back(c + t * (a - c));
  }
  return out;
}

TEST(SphereCoverTest, PandaMeshSurfacesAreCovered) {
  const RobotCollisionModel& m = *Panda().model;
  std::mt19937_64 rng(7);
  int links = 0;
  double mean_thickness = 0;
  for (int l = 0; l < m.num_links(); ++l) {
    const internal::BodyGeometry& body = m.link(l);
    if (body.empty()) continue;
    ++links;
    long samples = 0, missed = 0;
    for (size_t i = 0; i < body.shapes.size(); ++i) {
      const internal::ShapeGeometry& g = body.shapes[i];
      ASSERT_EQ(g.shape.type, model::ShapeType::kMesh);
      for (const Eigen::Vector3i& t : g.mesh.triangles) {
        const Eigen::Vector3d a = g.X_body_shape * g.mesh.vertices[t[0]].cast<double>();
        const Eigen::Vector3d b = g.X_body_shape * g.mesh.vertices[t[1]].cast<double>();
        const Eigen::Vector3d c = g.X_body_shape * g.mesh.vertices[t[2]].cast<double>();
        for (const Eigen::Vector3d& p : SampleTriangle(a, b, c, 0.0015, rng)) {
          ++samples;
          missed += !Covered(body.cover, static_cast<int>(i), p);
        }
      }
    }
    EXPECT_EQ(missed, 0) << Panda().robot->links()[l].name << ": " << missed << " of " << samples
                         << " surface samples outside the cover";
    EXPECT_GT(samples, 3000);
    // Tight enough to be useful: patches are thin slabs over the surface.
    double thickness = 0;
    for (const CoverSphere& q : body.cover.patches) thickness += 2 * q.box_half.minCoeff();
    thickness /= body.cover.patches.size();
    EXPECT_LT(thickness, 0.02) << Panda().robot->links()[l].name;
    mean_thickness += thickness;
    EXPECT_LE(body.cover.spheres.size(), 24u);
  }
  EXPECT_EQ(links, 11);
  EXPECT_LT(mean_thickness / links, 0.01);
}

// Samples of a primitive's surface in its own frame.
std::vector<Eigen::Vector3d> SamplePrimitive(const model::Shape& s, std::mt19937_64& rng) {
  std::uniform_real_distribution<double> u(-1, 1);
  std::vector<Eigen::Vector3d> out;
  const int n = 20000;
  for (int i = 0; i < n; ++i) {
    if (s.type == model::ShapeType::kBox) {
      Eigen::Vector3d p(u(rng), u(rng), u(rng));
      const int face = i % 3;
      p[face] = p[face] < 0 ? -1 : 1;
      if (i % 7 == 0) p[(face + 1) % 3] = p[(face + 1) % 3] < 0 ? -1 : 1;  // edges
      out.push_back(p.cwiseProduct(s.size / 2));
    } else if (s.type == model::ShapeType::kCylinder) {
      const double t = M_PI * u(rng);
      const double z = (i % 3 == 0) ? (u(rng) < 0 ? -1 : 1) * s.length / 2 : u(rng) * s.length / 2;
      const double rho = (i % 3 == 0 && i % 2 == 0) ? s.radius * std::sqrt(std::abs(u(rng)))
                                                    : s.radius;  // cap interiors and rims
      out.emplace_back(rho * std::cos(t), rho * std::sin(t), z);
    } else if (s.type == model::ShapeType::kSphere) {
      out.push_back(s.radius * Eigen::Vector3d(u(rng), u(rng), u(rng)).normalized());
    }
  }
  return out;
}

TEST(SphereCoverTest, HumanoidPrimitiveSurfacesAreCovered) {
  const RobotCollisionModel& m = *Humanoid().model;
  std::mt19937_64 rng(11);
  int shapes = 0;
  for (int l = 0; l < m.num_links(); ++l) {
    const internal::BodyGeometry& body = m.link(l);
    for (size_t i = 0; i < body.shapes.size(); ++i) {
      const internal::ShapeGeometry& g = body.shapes[i];
      ++shapes;
      long missed = 0;
      const std::vector<Eigen::Vector3d> samples = SamplePrimitive(g.shape, rng);
      for (const Eigen::Vector3d& p : samples) {
        missed += !Covered(body.cover, static_cast<int>(i), g.X_body_shape * p);
      }
      EXPECT_EQ(missed, 0) << Humanoid().robot->links()[l].name << " shape " << i << ": " << missed
                           << " of " << samples.size() << " samples outside";
    }
  }
  EXPECT_GT(shapes, 20);
}

TEST(SphereCoverTest, SphereShapeIsItsOwnCover) {
  model::PlacedShape s;
  s.shape.type = model::ShapeType::kSphere;
  s.shape.radius = 0.05;
  s.X_parent_shape.translation() << 0.1, 0.2, 0.3;
  absl::StatusOr<SphereCover> cover = ComputeSphereCover({s});
  ASSERT_TRUE(cover.ok()) << cover.status();
  ASSERT_EQ(cover->spheres.size(), 1u);
  EXPECT_NEAR(cover->spheres[0].radius, 0.05, 1e-8);
  EXPECT_TRUE(cover->spheres[0].centre.isApprox(Eigen::Vector3d(0.1, 0.2, 0.3)));
}

TEST(SphereCoverTest, RejectsBadShapes) {
  model::PlacedShape s;
  s.shape.type = model::ShapeType::kBox;
  s.shape.size << 0.1, 0, 0.1;
  absl::StatusOr<SphereCover> cover = ComputeSphereCover({s});
  ASSERT_FALSE(cover.ok());
  EXPECT_EQ(cover.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_NE(cover.status().message().find("shape 0"), std::string::npos);
}

}  // namespace
}  // namespace cell::motion
