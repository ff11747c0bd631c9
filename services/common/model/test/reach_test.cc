// The humanoid and the cell fit together: from the bin station the tcp reaches the bin's inner
// floor with the approach pointing down, from the cnc station it reaches the fixture through the
// open door, the cycle-start button and the conveyor; the named poses are where limits.yaml says
// and free of collisions. IK here is a small numerical solver with a coarse sphere collision
// check (test_ik.h, test_collision.h): motion planning proper comes later, this proves the
// geometry allows it.

#include <gtest/gtest.h>

#include <cstdio>
#include <cstdlib>
#include <map>
#include <string>

#include "services/common/model/cell_description.h"
#include "services/common/model/robot_model.h"
#include "services/common/model/test/test_collision.h"
#include "services/common/model/test/test_ik.h"

namespace cell::model {
namespace {

using testing::CollisionChecker;
using testing::Describe;

const std::vector<std::string> kArm = {"waist_yaw",   "arm_joint_1", "arm_joint_2", "arm_joint_3",
                                       "arm_joint_4", "arm_joint_5", "arm_joint_6", "arm_joint_7"};

class ReachTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    const std::string root = std::getenv("CELL_SOURCE_DIR") ? std::getenv("CELL_SOURCE_DIR") : ".";
    auto robot = RobotModel::Load(root + "/sim/assets/robot/humanoid.urdf",
                                  root + "/sim/assets/robot/limits.yaml");
    ASSERT_TRUE(robot.ok()) << robot.status();
    robot_ = new RobotModel(*std::move(robot));
    auto cell = LoadCellDescription(root + "/sim/assets/cell/cell.yaml");
    ASSERT_TRUE(cell.ok()) << cell.status();
    cell_ = new CellDescription(*std::move(cell));
    // The same cell with the door open.
    open_ = new CellDescription(*cell_);
    for (Solid& s : open_->solids) {
      if (s.name == open_->door.solid) {
        s.X_W_solid.pretranslate(open_->door.open_direction_W * open_->door.travel);
      }
    }
    checker_ = new CollisionChecker(*robot_);
  }

  // Solves for tcp at X_W_target from `station`, collision-free (except `ignore`) with joint
  // margins; returns the configuration or fails.
  static std::optional<Eigen::VectorXd> Reach(const std::string& station,
                                              const Eigen::Isometry3d& X_W_target,
                                              const CellDescription& cell,
                                              const std::set<std::string>& ignore = {},
                                              double finger = 0.045) {
    const Eigen::Isometry3d X_W_base = cell.FindStation(station)->X_W_base;
    testing::IkTarget t;
    t.X_base_target = X_W_base.inverse() * X_W_target;
    Eigen::VectorXd seed = robot_->named_poses().at("home");
    seed[8] = finger;
    auto accept = [&](const Eigen::VectorXd& q) {
      for (size_t i = 0; i < kArm.size(); ++i) {
        const JointLimits& l = robot_->FindJoint(kArm[i])->limits;
        if (q[i] < l.lower + 0.02 || q[i] > l.upper - 0.02) return false;
      }
      return checker_->Check(q, X_W_base, &cell, ignore).empty();
    };
    auto r = testing::SolveIk(*robot_, t, kArm, seed, accept, 300);
    if (!r && std::getenv("REACH_DEBUG")) {  // REACH_DEBUG=1: say what blocks the target
      auto loose = testing::SolveIk(*robot_, t, kArm, seed, nullptr, 300);
      if (!loose) {
        printf("  no IK at all\n");
      } else {
        std::map<std::string, int> seen;
        for (uint64_t s = 1; s < 20; ++s) {
          auto l = testing::SolveIk(*robot_, t, kArm, seed, nullptr, 300, s);
          if (!l) continue;
          for (auto& c : checker_->Check(l->q, X_W_base, &cell, ignore)) seen[c.a + "|" + c.b]++;
        }
        for (auto& [k, n] : seen) printf("  %s x%d\n", k.c_str(), n);
      }
    }
    if (!r) return std::nullopt;
    return r->q;
  }

  static Eigen::Isometry3d Pose(const Eigen::Vector3d& p, const Eigen::Matrix3d& R) {
    Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
    X.translation() = p;
    X.linear() = R;
    return X;
  }
  // tcp z along -z of `frame_R` (approach down), y along `frame_R`'s x rotated by `roll`.
  static Eigen::Matrix3d Down(const Eigen::Matrix3d& frame_R, double roll) {
    Eigen::Matrix3d R;
    R.col(2) = -frame_R.col(2);
    R.col(1) = Eigen::AngleAxisd(roll, frame_R.col(2)) * frame_R.col(0);
    R.col(0) = R.col(1).cross(R.col(2));
    return R;
  }

  static RobotModel* robot_;
  static CellDescription* cell_;
  static CellDescription* open_;
  static CollisionChecker* checker_;
};
RobotModel* ReachTest::robot_ = nullptr;
CellDescription* ReachTest::cell_ = nullptr;
CellDescription* ReachTest::open_ = nullptr;
CollisionChecker* ReachTest::checker_ = nullptr;

TEST_F(ReachTest, BinInnerFloorReachableWithApproachDown) {
  const Bin& bin = cell_->bin;
  // 5 x 5 points on the inner floor, tcp 2 cm above it. Open jaws reach 0.057 m from the tcp
  // and the palm 0.065 m, so the points keep 0.06 m from a wall, 0.075 m in the corners.
  int points = 0;
  for (int i = -2; i <= 2; ++i) {
    for (int j = -2; j <= 2; ++j) {
      const double inset = std::abs(i) == 2 && std::abs(j) == 2 ? 0.075 : 0.06;
      const double hx = bin.inner_size.x() / 2 - inset, hy = bin.inner_size.y() / 2 - inset;
      const Eigen::Vector3d p_bin(hx * i / 2.0, hy * j / 2.0, 0.02);
      const Eigen::Vector3d p_W = bin.X_W_bin * p_bin;
      // Jaws closing along the bin's x or y axis; the camera (on one side of the palm) may face
      // either way. Near the walls one orientation is enough, inside both closing directions.
      int along_x = 0, along_y = 0;
      for (int k = 0; k < 4; ++k) {
        if ((k % 2 == 0 ? along_x : along_y) > 0) continue;
        const auto q = Reach("bin", Pose(p_W, Down(bin.X_W_bin.linear(), k * M_PI / 2)), *cell_);
        (k % 2 == 0 ? along_x : along_y) += q.has_value();
      }
      const int rolls_ok = along_x + along_y;
      if (std::abs(i) < 2 && std::abs(j) < 2) {
        EXPECT_EQ(rolls_ok, 2) << "bin point " << p_bin.transpose();
      }
      EXPECT_GE(rolls_ok, 1) << "bin point " << p_bin.transpose();
      ++points;
    }
  }
  EXPECT_EQ(points, 25);
}

TEST_F(ReachTest, FixtureReachableThroughTheOpenDoor) {
  const Eigen::Isometry3d& X_W_F = cell_->fixture.X_W_fixture;
  // Jaws closing across the part (fixture y), tcp over the pin line centre: on a seated part
  // (4 cm above the plate) and pre-place (12 cm).
  for (double z : {0.04, 0.12}) {
    const Eigen::Isometry3d X =
        Pose(X_W_F * Eigen::Vector3d(0, 0, z), Down(X_W_F.linear(), M_PI / 2));
    EXPECT_TRUE(Reach("cnc", X, *open_).has_value()) << "fixture, z " << z;
    // With the door closed the same target is blocked.
    EXPECT_FALSE(Reach("cnc", X, *cell_).has_value()) << "closed door, z " << z;
  }
}

TEST_F(ReachTest, CycleStartButtonAndConveyorReachable) {
  const Eigen::Isometry3d& X_W_button = cell_->button.X_W_button;
  Eigen::Matrix3d R;  // approach into the button (-z of the button), jaws closing along W y
  R.col(2) = -X_W_button.linear().col(2);
  R.col(1) = Eigen::Vector3d::UnitY();
  R.col(0) = R.col(1).cross(R.col(2));
  EXPECT_TRUE(Reach("cnc", Pose(X_W_button.translation(), R), *cell_,
                    {cell_->button.solid, "button_box"}, 0.0)
                  .has_value());
  const Conveyor& c = cell_->conveyor;
  for (double s : {0.2, 0.4, 0.55}) {  // along the belt towards its upstream end near the robot
    const Eigen::Vector3d p = c.X_W_belt * Eigen::Vector3d(-c.length / 2 + s, 0, 0.05);
    EXPECT_TRUE(Reach("cnc", Pose(p, Down(c.X_W_belt.linear(), 0)), *cell_).has_value())
        << "conveyor at " << p.transpose();
  }
}

TEST_F(ReachTest, NamedPosesAreWhereLimitsYamlSaysAndCollisionFree) {
  const auto& poses = robot_->named_poses();
  const Eigen::Isometry3d X_W_bin_station = cell_->FindStation("bin")->X_W_base;
  // bin_view: camera 0.50 m above the bin's inner floor centre, looking straight down.
  const Eigen::Isometry3d X_W_C =
      X_W_bin_station * *robot_->ForwardKinematics(poses.at("bin_view"), "camera_optical");
  const Eigen::Vector3d d = X_W_C.translation() - cell_->bin.X_W_bin.translation();
  EXPECT_NEAR(d.z(), 0.50, 0.01);
  EXPECT_LT(d.head<2>().norm(), 0.01);
  EXPECT_GT(X_W_C.linear().col(2).dot(-Eigen::Vector3d::UnitZ()), std::cos(2.0 * M_PI / 180));
  // Safe: a part held under the tcp stays behind the tables (x < 0.20 in base_link) and beside
  // the body.
  const Eigen::Isometry3d X_tcp = *robot_->ForwardKinematics(poses.at("safe"), "tcp");
  EXPECT_LT(X_tcp.translation().x(), 0.14);
  EXPECT_LT(X_tcp.translation().y(), -0.25);
  EXPECT_GT(X_tcp.linear().col(2).dot(-Eigen::Vector3d::UnitZ()), 0.95);
  for (const std::string station : {"bin", "cnc"}) {
    const Eigen::Isometry3d X_W_base = cell_->FindStation(station)->X_W_base;
    for (const std::string pose : {"home", "safe"}) {
      const auto c = checker_->Check(poses.at(pose), X_W_base, cell_);
      EXPECT_TRUE(c.empty()) << pose << " at " << station << ": " << Describe(c);
    }
  }
  const auto c = checker_->Check(poses.at("bin_view"), X_W_bin_station, cell_);
  EXPECT_TRUE(c.empty()) << "bin_view: " << Describe(c);
}

TEST_F(ReachTest, ArmReachesTheFenceSoThePostsMatter) {
  // From the bin station, with the waist turned back, the tcp reaches into fence_post_14 (the
  // west post behind the robot at (0.9, 1.1)): the field report's robot hit such a post. The
  // checker sees it, and it sees self-collisions too (it is not vacuous).
  const Solid* post = cell_->FindSolid("fence_post_14");
  ASSERT_NE(post, nullptr);
  const Eigen::Isometry3d X_W_base = cell_->FindStation("bin")->X_W_base;
  testing::IkTarget t;
  t.free_roll = true;
  Eigen::Matrix3d R;
  R.col(2) = -Eigen::Vector3d::UnitX();
  R.col(1) = Eigen::Vector3d::UnitY();
  R.col(0) = R.col(1).cross(R.col(2));
  t.X_base_target = X_W_base.inverse() * Pose(post->X_W_solid * Eigen::Vector3d(0.0, 0.0, 1.2), R);
  Eigen::VectorXd closed = robot_->named_poses().at("home");
  closed[8] = 0.0;  // jaws closed: they end up inside the post
  auto r = testing::SolveIk(*robot_, t, kArm, closed);
  ASSERT_TRUE(r.has_value());
  const auto c = checker_->Check(r->q, X_W_base, cell_);
  bool hit = false;
  for (const auto& x : c) hit = hit || x.b == "fence_post_14";
  EXPECT_TRUE(hit) << Describe(c);

  Eigen::VectorXd across = robot_->named_poses().at("home");
  across[1] = 0.3;   // arm a little forward
  across[2] = -0.6;  // and swung across the chest
  const auto self = checker_->Check(across, Eigen::Isometry3d::Identity(), nullptr);
  bool torso = false;
  for (const auto& x : self) torso = torso || x.b == "torso" || x.a == "torso";
  EXPECT_TRUE(torso) << Describe(self);
}

}  // namespace
}  // namespace cell::model
