// CollisionChecker on hand-built scenes: a box 2 mm into / 2 mm away from a link, padding,
// attached bodies with touch links, occupancy voxels, allowed pairs, and thread safety.
#include <random>
#include <thread>

#include "gtest/gtest.h"
#include "services/motion/core/collision_checker.h"
#include "services/motion/core/fcl_baseline_checker.h"
#include "services/motion/core/scene_sources.h"
#include "services/motion/core/test/checker_test_util.h"

namespace cell::motion {
namespace {

using testing::BoxAgainstLink;
using testing::BoxObstacle;
using testing::BoxShape;
using testing::Humanoid;
using testing::LinkPoses;
using testing::LinkSupport;
using testing::MakeChecker;
using testing::OnlyLink;
using testing::Panda;
using testing::PandaReady;

struct Case {
  const testing::LoadedRobot* robot;
  std::string link;
  Eigen::VectorXd q;
};

std::vector<Case> Cases() {
  std::vector<Case> out;
  for (const char* link :
       {"panda_link3", "panda_link4", "panda_link6", "panda_hand", "panda_leftfinger"}) {
    out.push_back({&Panda(), link, PandaReady()});
  }
  const Eigen::VectorXd home = Humanoid().robot->named_poses().at("home");
  for (const char* link : {"arm_link_3", "arm_link_5", "palm", "finger_left_link", "camera_link"}) {
    out.push_back({&Humanoid(), link, home});
  }
  return out;
}

TEST(CollisionCheckerTest, BoxTwoMillimetresIntoALinkCollidesTwoAwayIsFree) {
  std::mt19937_64 rng(3);
  std::normal_distribution<double> n(0, 1);
  int checked = 0;
  for (const Case& c : Cases()) {
    const RobotCollisionModel& m = *c.robot->model;
    const int link = m.LinkIndex(c.link);
    ASSERT_GE(link, 0) << c.link;
    const std::vector<Eigen::Isometry3d> X = LinkPoses(*c.robot->robot, c.q);
    for (int trial = 0; trial < 6; ++trial) {
      const Eigen::Vector3d d = Eigen::Vector3d(n(rng), n(rng), n(rng)).normalized();
      for (double gap : {-0.002, 0.002}) {
        SceneGeometry scene;
        scene.obstacles = {BoxAgainstLink(m, link, X[link], d, gap)};
        scene.allowed = OnlyLink(*c.robot->robot, c.link, "box");
        std::unique_ptr<CollisionChecker> checker = MakeChecker(m, scene);
        auto baseline = FclBaselineChecker::Create(m, scene);
        ASSERT_TRUE(baseline.ok()) << baseline.status();
        Contact contact;
        const bool free = checker->IsFree(X, &contact);
        const double clearance = checker->MinClearance(X);
        if (gap < 0) {
          EXPECT_FALSE(free) << c.link << " direction " << d.transpose();
          EXPECT_EQ(contact.link, c.link);
          EXPECT_EQ(contact.obstacle, "box");
          EXPECT_GT(contact.penetration, 0.0);
          EXPECT_LT(contact.penetration, 0.02);
          EXPECT_LT(clearance, 0.0);
        } else {
          EXPECT_TRUE(free) << c.link << " direction " << d.transpose() << " hit " << contact.link
                            << " / " << contact.obstacle;
          EXPECT_NEAR(clearance, 0.002, 5e-4) << c.link;
        }
        EXPECT_EQ((*baseline)->IsFree(X), free) << c.link;
        EXPECT_EQ(checker->IsFreePadded(X), free) << "no padding: padded == exact";
        if (!free) {
          EXPECT_FALSE(checker->IsFreeSpheres(X));
        }
        ++checked;
      }
    }
  }
  EXPECT_EQ(checked, 120);
}

TEST(CollisionCheckerTest, PaddingRejectsStatesClearByLessThanIt) {
  const RobotCollisionModel& m = *Panda().model;
  const std::vector<Eigen::Isometry3d> X = LinkPoses(*Panda().robot, PandaReady());
  // Below the robot's lowest point (a fingertip).
  int lowest = -1;
  const Eigen::Vector3d low = testing::RobotSupport(m, X, Eigen::Vector3d(0, 0, -1), &lowest);
  SceneGeometry scene;
  scene.obstacles = {BoxAgainstLink(m, lowest, X[lowest], Eigen::Vector3d(0, 0, -1), 0.002)};
  for (double padding : {0.0, 0.001, 0.005}) {
    scene.padding = padding;
    std::unique_ptr<CollisionChecker> checker = MakeChecker(m, scene);
    EXPECT_TRUE(checker->IsFree(X)) << "IsFree never pads";
    EXPECT_EQ(checker->IsFreePadded(X), padding < 0.002) << padding;
    if (padding >= 0.002) {
      EXPECT_FALSE(checker->IsFreeSpheres(X)) << padding;
    }
  }
  // A cylinder and a sphere obstacle 2 mm below it are padded the same way.
  for (model::ShapeType type : {model::ShapeType::kCylinder, model::ShapeType::kSphere}) {
    model::PlacedShape s;
    s.shape.type = type;
    s.shape.radius = 0.03;
    s.shape.length = 0.04;
    const double half = type == model::ShapeType::kSphere ? 0.03 : 0.02;
    const Eigen::Isometry3d X_obstacle(
        Eigen::Translation3d(low - Eigen::Vector3d(0, 0, 0.002 + half)));
    scene.obstacles = {{"round", X_obstacle, {s}}};
    scene.padding = 0.005;
    std::unique_ptr<CollisionChecker> checker = MakeChecker(m, scene);
    EXPECT_TRUE(checker->IsFree(X));
    EXPECT_FALSE(checker->IsFreePadded(X));
    scene.padding = 0.001;
    EXPECT_TRUE(MakeChecker(m, scene)->IsFreePadded(X));
  }
}

TEST(CollisionCheckerTest, AttachedBodyTouchLinksAndAllowedPairs) {
  const RobotCollisionModel& m = *Panda().model;
  const int hand = m.LinkIndex("panda_hand");
  const std::vector<Eigen::Isometry3d> X = LinkPoses(*Panda().robot, PandaReady());
  // A bar across both fingers.
  AttachedBody part;
  part.id = "part";
  part.link = hand;
  part.X_link_body.translation() << 0, 0, 0.1;
  part.shapes = {BoxShape(Eigen::Vector3d(0.02, 0.3, 0.02))};
  SceneGeometry scene;
  scene.attached = {part};
  Contact contact;
  EXPECT_FALSE(MakeChecker(m, scene)->IsFree(X, &contact));
  EXPECT_EQ(contact.link, "part");
  EXPECT_TRUE(contact.obstacle == "panda_leftfinger" || contact.obstacle == "panda_rightfinger")
      << contact.obstacle;
  scene.attached[0].touch_links = {"panda_leftfinger", "panda_rightfinger"};
  std::unique_ptr<CollisionChecker> checker = MakeChecker(m, scene);
  EXPECT_TRUE(checker->IsFree(X, &contact)) << contact.link << " / " << contact.obstacle;
  EXPECT_TRUE((*FclBaselineChecker::Create(m, scene))->IsFree(X));

  // The part hits an obstacle that the hand does not reach.
  const Eigen::Isometry3d X_part = X[hand] * scene.attached[0].X_link_body;
  const Eigen::Vector3d tip = X_part * Eigen::Vector3d(0, 0.15, 0);
  const Eigen::Vector3d y = X_part.linear().col(1);
  scene.obstacles = {BoxObstacle("post", Eigen::Isometry3d(Eigen::Translation3d(tip + 0.018 * y)),
                                 Eigen::Vector3d(0.04, 0.04, 0.04))};
  checker = MakeChecker(m, scene);
  EXPECT_FALSE(checker->IsFree(X, &contact));
  EXPECT_EQ(contact.link, "part");
  EXPECT_EQ(contact.obstacle, "post");
  EXPECT_FALSE((*FclBaselineChecker::Create(m, scene))->IsFree(X));
  scene.allowed = {{"post", "part"}};
  EXPECT_TRUE(MakeChecker(m, scene)->IsFree(X));

  // A rod pointing back from the hand into the wrist: self-collision with a link that is not a
  // touch link; allowed with "*".
  scene.obstacles.clear();
  scene.allowed.clear();
  AttachedBody rod;
  rod.id = "rod";
  rod.link = hand;
  rod.X_link_body.translation() << 0, 0, -0.06;
  rod.shapes = {BoxShape(Eigen::Vector3d(0.01, 0.01, 0.1))};
  scene.attached = {rod};
  checker = MakeChecker(m, scene);
  EXPECT_FALSE(checker->IsFree(X, &contact));
  EXPECT_EQ(contact.link, "rod");
  EXPECT_FALSE((*FclBaselineChecker::Create(m, scene))->IsFree(X));
  scene.allowed = {{"rod", "*"}};
  EXPECT_TRUE(MakeChecker(m, scene)->IsFree(X));
}

TEST(CollisionCheckerTest, OccupancyVoxels) {
  const RobotCollisionModel& m = *Panda().model;
  const std::vector<Eigen::Isometry3d> X = LinkPoses(*Panda().robot, PandaReady());
  const int finger = m.LinkIndex("panda_leftfinger");
  const Eigen::Vector3d low = LinkSupport(m, finger, X[finger], Eigen::Vector3d(0, 0, -1));
  // A 20 x 20 cm slab of points 3 cm below the fingertips: free; raised into the hand: hit.
  SceneGeometry scene;
  scene.occupancy_resolution = 0.005;
  for (double x = -0.1; x <= 0.1; x += 0.004) {
    for (double y = -0.1; y <= 0.1; y += 0.004) {
      scene.occupancy_points.push_back(low + Eigen::Vector3d(x, y, -0.03));
    }
  }
  std::unique_ptr<CollisionChecker> checker = MakeChecker(m, scene);
  EXPECT_EQ(checker->num_voxels(), 1600);  // 2500 points in 5 mm voxels
  EXPECT_TRUE(checker->IsFree(X));
  for (Eigen::Vector3d& p : scene.occupancy_points) p.z() += 0.035;
  Contact contact;
  checker = MakeChecker(m, scene);
  EXPECT_FALSE(checker->IsFree(X, &contact));
  EXPECT_EQ(contact.obstacle, "occupancy");
  EXPECT_FALSE((*FclBaselineChecker::Create(m, scene))->IsFree(X));
  scene.allowed = {{"panda_leftfinger", "occupancy"},
                   {"panda_rightfinger", "occupancy"},
                   {"panda_hand", "occupancy"}};
  EXPECT_TRUE(MakeChecker(m, scene)->IsFree(X, &contact)) << contact.link;

  // One point 2 mm below the fingertip: its voxel (not the point) decides.
  for (double res = 0.006; res < 0.05; res += 0.0005) {
    const Eigen::Vector3d p = low - Eigen::Vector3d(0, 0, 0.002);
    const double top = (std::floor(p.z() / res) + 1) * res;
    SceneGeometry one;
    one.occupancy_points = {p};
    one.occupancy_resolution = res;
    if (top > low.z() + 0.001) {
      EXPECT_FALSE(MakeChecker(m, one)->IsFree(X)) << "voxel top " << top << " above " << low.z();
    } else if (top < low.z() - 0.001) {
      EXPECT_TRUE(MakeChecker(m, one)->IsFree(X)) << res;
    }
  }
}

TEST(CollisionCheckerTest, ConcurrentChecksAgree) {
  const RobotCollisionModel& m = *Panda().model;
  auto scene = LoadMoveItScene(
      testing::ReadFile(testing::MbmDir() + "/problems/bookshelf_small_panda/scene0001.yaml"));
  ASSERT_TRUE(scene.ok()) << scene.status();
  std::unique_ptr<CollisionChecker> checker = MakeChecker(m, *scene);
  std::mt19937_64 rng(5);
  std::vector<std::vector<Eigen::Isometry3d>> poses;
  for (int i = 0; i < 400; ++i)
    poses.push_back(LinkPoses(*Panda().robot, testing::RandomQ(*Panda().robot, rng)));
  std::vector<char> expected(poses.size()), a(poses.size()), b(poses.size());
  for (size_t i = 0; i < poses.size(); ++i) expected[i] = checker->IsFree(poses[i]);
  std::thread ta([&] {
    for (size_t i = 0; i < poses.size(); ++i) a[i] = checker->IsFree(poses[i]);
  });
  std::thread tb([&] {
    for (size_t i = poses.size(); i-- > 0;) b[i] = checker->IsFree(poses[i]);
  });
  ta.join();
  tb.join();
  EXPECT_EQ(a, expected);
  EXPECT_EQ(b, expected);
}

}  // namespace
}  // namespace cell::motion
