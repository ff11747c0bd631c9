// CollisionChecker::IsFree agrees exactly with the plain FCL baseline on thousands of random
// Panda configurations in MotionBenchMaker scenes, and on states bisected to within a fraction
// of a millimetre of contact; also with occupancy points and an attached body. The sphere-only
// check is conservative (free there implies free).
#include <random>

#include "gtest/gtest.h"
#include "services/motion/core/collision_checker.h"
#include "services/motion/core/fcl_baseline_checker.h"
#include "services/motion/core/scene_sources.h"
#include "services/motion/core/test/checker_test_util.h"

namespace cell::motion {
namespace {

using testing::LinkPoses;
using testing::Panda;

struct Tally {
  int states = 0, free = 0, disagree = 0, sphere_bad = 0, padded_bad = 0;
};

bool Compare(const model::RobotModel& robot, const CollisionChecker& checker,
             const FclBaselineChecker& baseline, const Eigen::VectorXd& q, Tally* t) {
  const auto X = LinkPoses(robot, q);
  Contact contact;
  const bool ours = checker.IsFree(X, &contact);
  const bool theirs = baseline.IsFree(X);
  ++t->states;
  t->free += ours;
  if (ours != theirs) {
    ++t->disagree;
    ADD_FAILURE() << "disagreement at q = " << q.transpose() << ": ours " << ours << " ("
                  << contact.link << " / " << contact.obstacle << "), FCL " << theirs;
  }
  t->sphere_bad += checker.IsFreeSpheres(X) && !ours;
  t->padded_bad += checker.IsFreePadded(X) != ours;  // the scenes have no padding
  return ours;
}

// Random states, then pairs (free, colliding) bisected along the joint-space segment until the
// two ends are 2^-14 of the segment apart: both ends are compared.
Tally RunScene(const SceneGeometry& scene, int n, uint64_t seed,
               const testing::LoadedRobot& r = Panda()) {
  const RobotCollisionModel& m = *r.model;
  const model::RobotModel& robot = *r.robot;
  auto checker = CollisionChecker::Create(m, scene);
  auto baseline = FclBaselineChecker::Create(m, scene);
  EXPECT_TRUE(checker.ok() && baseline.ok());
  std::mt19937_64 rng(seed);
  Tally t;
  std::vector<Eigen::VectorXd> free, hit;
  for (int i = 0; i < n; ++i) {
    const Eigen::VectorXd q = testing::RandomQ(robot, rng);
    (Compare(robot, **checker, **baseline, q, &t) ? free : hit).push_back(q);
  }
  const size_t pairs = std::min<size_t>({free.size(), hit.size(), 150});
  for (size_t i = 0; i < pairs; ++i) {
    Eigen::VectorXd lo = free[i], hi = hit[i];
    for (int k = 0; k < 14; ++k) {
      const Eigen::VectorXd mid = (lo + hi) / 2;
      (((*checker)->IsFree(LinkPoses(robot, mid))) ? lo : hi) = mid;
    }
    Compare(robot, **checker, **baseline, lo, &t);
    Compare(robot, **checker, **baseline, hi, &t);
  }
  return t;
}

SceneGeometry Scene(const std::string& name) {
  absl::StatusOr<SceneGeometry> s =
      LoadMoveItScene(testing::ReadFile(testing::MbmDir() + "/problems/" + name + ".yaml"));
  EXPECT_TRUE(s.ok()) << name << ": " << s.status();
  return s.ok() ? *s : SceneGeometry();
}

TEST(FclAgreementTest, MotionBenchMakerScenes) {
  for (const char* name :
       {"bookshelf_small_panda/scene0001", "bookshelf_small_panda/scene0050", "box_panda/scene0001",
        "box_panda/scene0077", "table_pick_panda/scene0001", "table_pick_panda/scene0100"}) {
    const Tally t = RunScene(Scene(name), 1500, 17);
    EXPECT_EQ(t.disagree, 0) << name;
    EXPECT_EQ(t.sphere_bad, 0) << name;
    EXPECT_EQ(t.padded_bad, 0) << name;
    // Both outcomes well represented, many states near contact.
    EXPECT_GT(t.free, t.states / 5) << name;
    EXPECT_LT(t.free, t.states * 9 / 10) << name;
    EXPECT_GT(t.states, 1700) << name;
  }
}

TEST(FclAgreementTest, OccupancyPointsAndAttachedBody) {
  // The table-pick scene's objects as points on their surfaces (5 mm voxels), and a can held
  // between the fingers.
  SceneGeometry scene = Scene("table_pick_panda/scene0001");
  std::mt19937_64 rng(23);
  std::uniform_real_distribution<double> u(-0.5, 0.5);
  for (const Obstacle& o : scene.obstacles) {
    for (const model::PlacedShape& s : o.shapes) {
      const Eigen::Vector3d size =
          s.shape.type == model::ShapeType::kBox
              ? s.shape.size
              : Eigen::Vector3d(2 * s.shape.radius, 2 * s.shape.radius, s.shape.length);
      const int n = static_cast<int>(
          2 * (size.x() * size.y() + size.y() * size.z() + size.z() * size.x()) / 1e-4);
      for (int i = 0; i < std::min(n, 3000); ++i) {
        Eigen::Vector3d p(u(rng), u(rng), u(rng));
        p[i % 3] = p[i % 3] < 0 ? -0.5 : 0.5;
        scene.occupancy_points.push_back(o.X_base_obstacle * s.X_parent_shape *
                                         p.cwiseProduct(size));
      }
    }
  }
  scene.obstacles.resize(2);
  AttachedBody can;
  can.id = "can";
  can.link = Panda().model->LinkIndex("panda_hand");
  can.X_link_body.translation() << 0, 0, 0.14;
  can.X_link_body.linear() =
      Eigen::AngleAxisd(M_PI / 2, Eigen::Vector3d::UnitX()).toRotationMatrix();
  model::PlacedShape cylinder;
  cylinder.shape.type = model::ShapeType::kCylinder;
  cylinder.shape.radius = 0.03;
  cylinder.shape.length = 0.16;
  can.shapes = {cylinder};
  can.touch_links = {"panda_leftfinger", "panda_rightfinger"};
  scene.attached = {can};
  const Tally t = RunScene(scene, 1500, 29);
  EXPECT_GT(scene.occupancy_points.size(), 5000u);
  EXPECT_EQ(t.disagree, 0);
  EXPECT_EQ(t.sphere_bad, 0);
  EXPECT_GT(t.free, t.states / 5);
  EXPECT_LT(t.free, t.states * 9 / 10);
}

TEST(FclAgreementTest, HumanoidInTheCell) {
  // Primitives only (the direct FCL path), 72 cell primitives, the robot at the bin station.
  const model::CellDescription& cell = testing::Cell();
  SceneGeometry scene;
  scene.obstacles = CellObstacles(cell, cell.FindStation("bin")->X_W_base, 0.0);
  scene.allowed = {{"base_link", "floor"}};
  const Tally t = RunScene(scene, 2000, 31, testing::Humanoid());
  EXPECT_EQ(t.disagree, 0);
  EXPECT_EQ(t.sphere_bad, 0);
  EXPECT_EQ(t.padded_bad, 0);
  EXPECT_GT(t.free, t.states / 10);
  EXPECT_LT(t.free, t.states * 9 / 10);
}

}  // namespace
}  // namespace cell::motion
