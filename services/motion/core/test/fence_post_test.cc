// The humanoid in the cell: an arm stretched back toward a west fence post, the base moved
// along the post's face normal until the arm clips the post by 2 mm (detected, the contact names
// the post) or clears it by 2 mm (free, clearance 2 mm).
#include <algorithm>

#include "gtest/gtest.h"
#include "services/motion/core/collision_checker.h"
#include "services/motion/core/fcl_baseline_checker.h"
#include "services/motion/core/scene_sources.h"
#include "services/motion/core/test/checker_test_util.h"

namespace cell::motion {
namespace {

using testing::Cell;
using testing::Humanoid;
using testing::LinkPoses;

class FencePostTest : public ::testing::Test {
 protected:
  // The scene with the robot's base at (x, y) on the floor, facing +x.
  SceneGeometry SceneAt(double x, double y, bool only_post) const {
    SceneGeometry scene;
    Eigen::Isometry3d X_W_base = Eigen::Isometry3d::Identity();
    X_W_base.translation() << x, y, 0;
    scene.obstacles = CellObstacles(Cell(), X_W_base, 0.0);
    scene.allowed = {{"base_link", "floor"}};
    if (only_post) {
      for (const Obstacle& o : scene.obstacles) {
        if (o.name != post_) scene.allowed.emplace_back("*", o.name);
      }
    }
    return scene;
  }
  double Clearance(double x, bool only_post, Contact* closest = nullptr) const {
    return testing::MakeChecker(*Humanoid().model, SceneAt(x, y_, only_post))
        ->MinClearance(X_, closest);
  }

  void SetUp() override {
    const model::RobotModel& robot = *Humanoid().robot;
    // Waist turned back to the left, arm raised forward and level: the hand points at about
    // 143 degrees from +x, 1.45 m above the floor.
    q_ = robot.named_poses().at("home");
    q_[0] = 2.5;       // waist_yaw
    q_[1] = M_PI / 2;  // arm_joint_1
    q_[2] = 0.0;       // arm_joint_2
    q_[4] = 0.0;       // elbow straight
    X_ = LinkPoses(robot, q_);
    // The robot's point farthest toward -x (the fingers), aligned in y with fence_post_13
    // (x 0.9, y 1.9; its +x face at 0.93), 30 cm away.
    const model::Solid* post = Cell().FindSolid(post_);
    ASSERT_NE(post, nullptr);
    const RobotCollisionModel& m = *Humanoid().model;
    Eigen::Vector3d lead = Eigen::Vector3d::Constant(1e9);
    for (int l = 0; l < m.num_links(); ++l) {
      if (m.link(l).empty()) continue;
      const Eigen::Vector3d p = testing::LinkSupport(m, l, X_[l], -Eigen::Vector3d::UnitX());
      if (p.x() < lead.x()) lead = p;
    }
    y_ = post->X_W_solid.translation().y() - lead.y();
    x_far_ = post->X_W_solid.translation().x() + 0.03 + 0.3 - lead.x();
  }

  std::string post_ = "fence_post_13";
  Eigen::VectorXd q_;
  std::vector<Eigen::Isometry3d> X_;
  double y_ = 0, x_far_ = 0;
};

TEST_F(FencePostTest, ClippingByTwoMillimetresIsDetected) {
  // Bisect the base's x for first contact with the post (its +x face, normal +x).
  double free_x = x_far_, hit_x = x_far_ - 0.32;  // the lead point 2 cm into the post
  ASSERT_GT(Clearance(free_x, true), 0.01);
  ASSERT_LT(Clearance(hit_x, true), 0.0);
  for (int i = 0; i < 40; ++i) {
    const double mid = (free_x + hit_x) / 2;
    (Clearance(mid, true) > 0 ? free_x : hit_x) = mid;
  }
  const double touch = (free_x + hit_x) / 2;

  // 2 mm clear: free in the full cell, the post is the closest solid at 2 mm.
  const SceneGeometry clear = SceneAt(touch + 0.002, y_, false);
  Contact closest;
  EXPECT_TRUE(testing::MakeChecker(*Humanoid().model, clear)->IsFree(X_, &closest))
      << closest.link << " / " << closest.obstacle;
  EXPECT_NEAR(Clearance(touch + 0.002, false, &closest), 0.002, 2e-4);
  EXPECT_EQ(closest.obstacle, post_);

  // 2 mm into the post: in collision, the contact names the post and an arm link.
  const SceneGeometry clip = SceneAt(touch - 0.002, y_, false);
  Contact contact;
  EXPECT_FALSE(testing::MakeChecker(*Humanoid().model, clip)->IsFree(X_, &contact));
  EXPECT_EQ(contact.obstacle, post_);
  EXPECT_TRUE(contact.link == "palm" || contact.link.rfind("arm_link", 0) == 0 ||
              contact.link.rfind("finger", 0) == 0 || contact.link == "camera_link")
      << contact.link;
  EXPECT_NEAR(contact.penetration, 0.002, 1e-3);
  EXPECT_FALSE((*FclBaselineChecker::Create(*Humanoid().model, clip))->IsFree(X_));
  EXPECT_NEAR(Clearance(touch - 0.002, false), -0.002, 1e-3);
  // Dropping the post from the world would have hidden the contact.
  SceneGeometry without = clip;
  without.obstacles.erase(std::remove_if(without.obstacles.begin(), without.obstacles.end(),
                                         [&](const Obstacle& o) { return o.name == post_; }),
                          without.obstacles.end());
  EXPECT_TRUE(testing::MakeChecker(*Humanoid().model, without)->IsFree(X_));
}

}  // namespace
}  // namespace cell::motion
