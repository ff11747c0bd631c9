// DisplacementBound is an upper bound of how far any point of the geometry moves along a
// joint-space segment: measured by forward kinematics on random segments for the Panda and the
// humanoid (prismatic, mimicking fingers) and with an attached body.
#include <random>

#include "gtest/gtest.h"
#include "services/motion/core/collision_checker.h"
#include "services/motion/core/test/checker_test_util.h"

namespace cell::motion {
namespace {

using testing::LinkPoses;

// Points of every link's geometry in its link frame: mesh vertices, box corners, cylinder rims.
std::vector<std::vector<Eigen::Vector3d>> GeometryPoints(const RobotCollisionModel& m) {
  std::vector<std::vector<Eigen::Vector3d>> out(m.num_links());
  for (int l = 0; l < m.num_links(); ++l) {
    for (const internal::ShapeGeometry& g : m.link(l).shapes) {
      const model::Shape& s = g.shape;
      if (s.type == model::ShapeType::kMesh) {
        for (const Eigen::Vector3f& v : g.mesh.vertices)
          out[l].push_back(g.X_body_shape * v.cast<double>());
      } else if (s.type == model::ShapeType::kBox) {
        for (int c = 0; c < 8; ++c) {
          const Eigen::Vector3d corner((c & 1) ? 0.5 : -0.5, (c & 2) ? 0.5 : -0.5,
                                       (c & 4) ? 0.5 : -0.5);
          out[l].push_back(g.X_body_shape * corner.cwiseProduct(s.size));
        }
      } else {
        const double h = s.type == model::ShapeType::kCylinder ? s.length / 2 : 0.0;
        for (int k = 0; k < 16; ++k) {
          const double t = 2 * M_PI * k / 16;
          for (double z : {-h, h}) {
            out[l].push_back(g.X_body_shape *
                             Eigen::Vector3d(s.radius * std::cos(t), s.radius * std::sin(t), z));
          }
        }
      }
    }
  }
  return out;
}

// Largest displacement of the points between q and q + t dq over t in (0, 1], divided by t.
double Worst(const model::RobotModel& robot, const std::vector<std::vector<Eigen::Vector3d>>& pts,
             const Eigen::VectorXd& q, const Eigen::VectorXd& dq, double* ratio_to, double bound) {
  const auto X0 = LinkPoses(robot, q);
  double worst = 0;
  for (double t : {0.25, 0.5, 1.0}) {
    const auto X1 = LinkPoses(robot, q + t * dq);
    for (size_t l = 0; l < pts.size(); ++l) {
      for (const Eigen::Vector3d& p : pts[l]) {
        const double d = (X1[l] * p - X0[l] * p).norm();
        EXPECT_LE(d, t * bound + 1e-9) << "link " << robot.links()[l].name << " t " << t;
        worst = std::max(worst, d / t);
      }
    }
  }
  *ratio_to = std::max(*ratio_to, worst / bound);
  return worst;
}

void CheckRobot(const testing::LoadedRobot& r, uint64_t seed) {
  const RobotCollisionModel& m = *r.model;
  const auto pts = GeometryPoints(m);
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> step(-0.05, 0.05);
  const int n = static_cast<int>(r.robot->actuated_joints().size());
  double tightest = 0;
  for (int trial = 0; trial < 300; ++trial) {
    const Eigen::VectorXd q = testing::RandomQ(*r.robot, rng);
    Eigen::VectorXd dq = Eigen::VectorXd::Zero(n);
    if (trial % 3 == 0) {
      dq[trial / 3 % n] = step(rng);  // one joint at a time, the bound's worst case
    } else {
      for (int i = 0; i < n; ++i) dq[i] = step(rng);
    }
    const double bound = m.DisplacementBound(dq);
    Worst(*r.robot, pts, q, dq, &tightest, bound);
  }
  // Not vacuous: some segments come within a factor of two of the bound.
  EXPECT_GT(tightest, 0.5) << r.robot->name();
}

TEST(DisplacementTest, PandaBoundHolds) { CheckRobot(testing::Panda(), 41); }

TEST(DisplacementTest, HumanoidBoundHolds) { CheckRobot(testing::Humanoid(), 43); }

TEST(DisplacementTest, AttachedBodyIsIncluded) {
  const testing::LoadedRobot& r = testing::Panda();
  const RobotCollisionModel& m = *r.model;
  SceneGeometry scene;
  AttachedBody bar;
  bar.id = "bar";
  bar.link = m.LinkIndex("panda_hand");
  bar.X_link_body.translation() << 0.0, 0.0, 0.2;
  bar.shapes = {testing::BoxShape(Eigen::Vector3d(0.5, 0.02, 0.02))};
  bar.touch_links = {"panda_leftfinger", "panda_rightfinger"};
  scene.attached = {bar};
  auto checker = testing::MakeChecker(m, scene);
  std::vector<std::vector<Eigen::Vector3d>> pts(m.num_links());
  for (int c = 0; c < 8; ++c) {
    const Eigen::Vector3d corner((c & 1) ? 0.25 : -0.25, (c & 2) ? 0.01 : -0.01,
                                 (c & 4) ? 0.01 : -0.01);
    pts[bar.link].push_back(bar.X_link_body * corner);
  }
  std::mt19937_64 rng(47);
  std::uniform_real_distribution<double> step(-0.05, 0.05);
  double tightest = 0;
  for (int trial = 0; trial < 200; ++trial) {
    const Eigen::VectorXd q = testing::RandomQ(*r.robot, rng);
    Eigen::VectorXd dq(7);
    for (int i = 0; i < 7; ++i) dq[i] = step(rng);
    Worst(*r.robot, pts, q, dq, &tightest, checker->DisplacementBound(dq));
  }
  EXPECT_GT(tightest, 0.3);
  // The bar reaches 0.32 m from the hand, the hand itself 0.13 m: the last joint's lever arm
  // grows by the difference.
  const Eigen::VectorXd robot_only = m.LeverArms(std::vector<double>(m.num_links(), 0.0));
  EXPECT_GT(checker->lever_arms()[6], robot_only[6] + 0.15);
  Eigen::VectorXd dq = Eigen::VectorXd::Zero(7);
  dq[0] = 0.1;
  EXPECT_GE(m.DisplacementBound(dq, 0.5), checker->DisplacementBound(dq) - 1e-12);
}

}  // namespace
}  // namespace cell::motion
