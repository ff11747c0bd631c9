// GraspWorld (collision.h) with the robot's own gripper (humanoid.urdf) and the bracket of the
// part library: the bin's walls, floor and rim, neighbours and the target's exclusion, scene
// points explained by labels, the bin and the parts or left as obstacles, the approach and
// closing sweeps, the clearance, bad inputs, and the cost of the checks in a bin of 20 parts.
#include "services/grasp/core/collision.h"

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <map>
#include <random>

#include "absl/strings/str_cat.h"
#include "gmock/gmock.h"
#include "gtest/gtest.h"
#include "services/common/model/robot_model.h"

namespace cell::grasp {
namespace {

using ::testing::EndsWith;
using ::testing::HasSubstr;
using ::testing::MatchesRegex;

std::string Root() {
  const char* r = std::getenv("CELL_SOURCE_DIR");
  return r ? r : ".";
}

Eigen::Isometry3d Pose(double x, double y, double z, double yaw = 0.0) {
  return Eigen::Translation3d(x, y, z) * Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ());
}

// TCP pointing down (T z = -bin z) at p, closing along the bin's x (across_x) or y.
Eigen::Isometry3d TopDown(const Eigen::Vector3d& p, bool across_x) {
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  Eigen::Matrix3d R;
  if (across_x) {
    R.col(0) = Eigen::Vector3d::UnitY();
    R.col(1) = Eigen::Vector3d::UnitX();
  } else {
    R.col(0) = -Eigen::Vector3d::UnitX();
    R.col(1) = Eigen::Vector3d::UnitY();
  }
  R.col(2) = -Eigen::Vector3d::UnitZ();
  X.linear() = R;
  X.translation() = p;
  return X;
}

class CollisionTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    auto robot = model::RobotModel::Load(Root() + "/sim/assets/robot/humanoid.urdf",
                                         Root() + "/sim/assets/robot/limits.yaml");
    ASSERT_TRUE(robot.ok()) << robot.status();
    auto gripper = GripperFromRobot(*robot);
    ASSERT_TRUE(gripper.ok()) << gripper.status();
    gripper_ = new Gripper(*gripper);
    auto library = model::PartLibrary::Load(Root() + "/sim/assets/parts");
    ASSERT_TRUE(library.ok()) << library.status();
    library_ = new model::PartLibrary(*std::move(library));
  }

  void SetUp() override {
    ASSERT_NE(gripper_, nullptr);
    bin_.X_B_bin = Pose(0.55, 0.05, -0.1, 0.08);
    bin_.inner_size = Eigen::Vector3d(0.4, 0.6, 0.2);
    bin_.wall_thickness = 0.004;
  }

  PartIn Part(const std::string& id, const Eigen::Isometry3d& X_bin_P, uint32_t label = 0) const {
    PartIn p;
    p.instance_id = id;
    p.cloud_label = label;
    p.part_type = "bracket";
    p.X_B_P = bin_.X_B_bin * X_bin_P;
    p.pickable = true;
    return p;
  }

  std::unique_ptr<GraspWorld> World(const std::vector<PartIn>& parts = {},
                                    const SceneCloud& cloud = {}) const {
    auto w = GraspWorld::Create(bin_, parts, *library_, cloud, options_);
    EXPECT_TRUE(w.ok()) << w.status();
    return w.ok() ? *std::move(w) : nullptr;
  }

  // X_B_T of the bracket annotation `name` on a part at X_bin_P.
  Eigen::Isometry3d Annotation(const std::string& name, const Eigen::Isometry3d& X_bin_P) const {
    for (const model::GraspAnnotation& a : library_->Find("bracket")->grasps) {
      if (a.name == name) return bin_.X_B_bin * X_bin_P * a.X_P_tcp;
    }
    ADD_FAILURE() << "no annotation " << name;
    return Eigen::Isometry3d::Identity();
  }

  Eigen::Isometry3d InBin(const Eigen::Isometry3d& X_bin_T) const { return bin_.X_B_bin * X_bin_T; }

  static Gripper* gripper_;
  static model::PartLibrary* library_;
  Bin bin_;
  WorldOptions options_;
};
Gripper* CollisionTest::gripper_ = nullptr;
model::PartLibrary* CollisionTest::library_ = nullptr;

TEST_F(CollisionTest, LeftFingerThroughTheWallIsBinWallWithTheFingerAndDepth) {
  auto world = World();
  // Left finger (T +y = bin +x) contact face at x 0.195: the finger spans 0.195..0.207 and
  // contains the wall's 0.200..0.204, below the rim band: 7 mm to push it out along x.
  const CollisionResult r =
      world->CheckGripper(*gripper_, InBin(TopDown({0.165, 0, 0.06}, true)), 0.06, "");
  EXPECT_EQ(r.rejection, Rejection::kCollisionBinWall) << r.detail;
  EXPECT_THAT(r.detail, MatchesRegex("left finger [0-9]+\\.[0-9] mm into the bin wall \\+x"));
  EXPECT_EQ(r.obstacle, "bin_wall_+x");
  EXPECT_NEAR(r.penetration, 0.007, 0.0015);
  // Mirrored at the -x wall it is the right finger.
  const CollisionResult m =
      world->CheckGripper(*gripper_, InBin(TopDown({-0.165, 0, 0.06}, true)), 0.06, "");
  EXPECT_EQ(m.rejection, Rejection::kCollisionBinWall);
  EXPECT_THAT(m.detail, MatchesRegex("right finger [0-9.]+ mm into the bin wall -x"));
}

TEST_F(CollisionTest, FingertipsInTheFloorAreBinWallSayingFloor) {
  auto world = World();
  const CollisionResult r =
      world->CheckGripper(*gripper_, InBin(TopDown({0, 0, 0.015}, true)), 0.06, "");
  EXPECT_EQ(r.rejection, Rejection::kCollisionBinWall);
  EXPECT_EQ(r.obstacle, "bin_floor");
  EXPECT_THAT(r.detail, HasSubstr("into the bin floor"));
  EXPECT_NEAR(r.penetration, 0.005, 1e-3);
}

TEST_F(CollisionTest, FingertipsOnTheWallTopAreRimAndDeeperIsWall) {
  auto world = World();
  // Closing along y over the +x wall, fingertips 5 mm into the 10 mm rim band.
  const CollisionResult r =
      world->CheckGripper(*gripper_, InBin(TopDown({0.202, 0, 0.215}, false)), 0.06, "");
  EXPECT_EQ(r.rejection, Rejection::kCollisionBinRim) << r.detail;
  EXPECT_EQ(r.obstacle, "bin_rim_+x");
  EXPECT_THAT(r.detail, MatchesRegex("left finger 5\\.0 mm into the bin rim \\+x"));
  const CollisionResult deeper =
      world->CheckGripper(*gripper_, InBin(TopDown({0.202, 0, 0.185}, false)), 0.06, "");
  EXPECT_EQ(deeper.rejection, Rejection::kCollisionBinWall) << deeper.detail;
  const CollisionResult above =
      world->CheckGripper(*gripper_, InBin(TopDown({0.202, 0, 0.225}, false)), 0.06, "");
  EXPECT_EQ(above.rejection, Rejection::kNone) << above.detail;
}

TEST_F(CollisionTest, WallClearanceInflatesTheBin) {
  // The left finger's outer face 2 mm from the +x wall (the palm above the wall top): free,
  // but not with 3 mm clearance.
  const Eigen::Isometry3d X = InBin(TopDown({0.156, 0, 0.16}, true));
  EXPECT_EQ(World()->CheckGripper(*gripper_, X, 0.06, "").rejection, Rejection::kNone);
  EXPECT_NEAR(World()->Clearance(*gripper_, X, 0.06, ""), 0.002, 1e-4);
  bin_.wall_clearance = 0.003;
  const CollisionResult r = World()->CheckGripper(*gripper_, X, 0.06, "");
  EXPECT_EQ(r.rejection, Rejection::kCollisionBinWall);
  EXPECT_NEAR(r.penetration, 0.001, 2e-4);
}

TEST_F(CollisionTest, FreeGraspInTheMiddle) {
  auto world = World();
  const Eigen::Isometry3d X = InBin(TopDown({0, 0, 0.1}, true));
  EXPECT_EQ(world->CheckGripper(*gripper_, X, 0.06, "").rejection, Rejection::kNone);
  EXPECT_EQ(world->CheckClosing(*gripper_, X, 0.06, 0.03, "").rejection, Rejection::kNone);
  Eigen::Isometry3d pre = X;
  pre.translation() += bin_.X_B_bin.linear() * Eigen::Vector3d(0, 0, 0.08);
  EXPECT_EQ(world->CheckApproach(*gripper_, pre, X, 0.06, "").rejection, Rejection::kNone);
  EXPECT_NEAR(world->Clearance(*gripper_, X, 0.06, ""), 4 * options_.clearance_full, 1e-12);
}

// The target t0 flat in the middle, grasped at boss_top_across with 80 mm open (left finger
// at y 0.040..0.052); the neighbour n1 turned 90 deg about z with centre at y = c: its lug
// reaches down to y = c - 0.097 at the fingers' height.
TEST_F(CollisionTest, NeighbourBesideTheTargetAndTheTargetExcluded) {
  const Eigen::Isometry3d X_bin_t0 = Pose(0, 0, 0);
  const std::vector<PartIn> parts = {Part("t0", X_bin_t0), Part("n1", Pose(0, 0.14, 0, M_PI / 2))};
  auto world = World(parts);
  const Eigen::Isometry3d X = Annotation("boss_top_across", X_bin_t0);
  const CollisionResult r = world->CheckGripper(*gripper_, X, 0.08, "t0");
  EXPECT_EQ(r.rejection, Rejection::kCollisionNeighbour) << r.detail;
  EXPECT_EQ(r.obstacle, "part:n1");
  EXPECT_THAT(r.detail, MatchesRegex("left finger [0-9.]+ mm into part n1"));
  EXPECT_GT(r.penetration, 0.0);
  // The same grasp taking n1: t0 is an obstacle but the open fingers clear it.
  const CollisionResult other = world->CheckGripper(*gripper_, X, 0.08, "n1");
  EXPECT_EQ(other.rejection, Rejection::kNone) << other.detail;
  // Nothing excluded: t0's boss is between the fingers, not in them; n1 still hits.
  EXPECT_EQ(world->CheckGripper(*gripper_, X, 0.08, "").rejection, Rejection::kCollisionNeighbour);
}

TEST_F(CollisionTest, ClearanceGrowsWithTheNeighboursDistance) {
  const Eigen::Isometry3d X_bin_t0 = Pose(0, 0, 0);
  const Eigen::Isometry3d X = Annotation("boss_top_across", X_bin_t0);
  double last = -1.0;
  for (double c : {0.14, 0.155, 0.16, 0.17, 0.30}) {
    auto world = World({Part("t0", X_bin_t0), Part("n1", Pose(0, c, 0, M_PI / 2))});
    const double clearance = world->Clearance(*gripper_, X, 0.08, "t0");
    // Face to face: the finger's outer face at y 0.052, the lug's tip at c - 0.097; the
    // fingertips are 26 mm above the floor.
    const double expected = std::clamp(std::min(c - 0.149, 0.026), 0.0, 0.04);
    EXPECT_NEAR(clearance, expected, 1e-4) << "c " << c;
    if (c > 0.149) {
      EXPECT_GT(clearance, last) << "c " << c;
    }
    last = clearance;
  }
}

TEST_F(CollisionTest, ScenePointsUnderAFingerUnlessAnInstanceOrTheTargetLabelExplainsThem) {
  const Eigen::Isometry3d X = InBin(TopDown({0, 0, 0.1}, true));  // left finger x 0.03..0.042
  SceneCloud cloud;
  for (int i = 0; i < 5; ++i) {
    for (int j = 0; j < 5; ++j) {
      for (int k = 0; k < 5; ++k) {
        const Eigen::Vector3d p_bin(0.032 + 0.002 * i, -0.004 + 0.002 * j, 0.085 + 0.0025 * k);
        cloud.points.push_back((bin_.X_B_bin * p_bin).cast<float>());
      }
    }
  }
  const std::vector<PartIn> parts = {Part("far", Pose(-0.12, -0.2, 0), 5)};
  auto unlabelled = World(parts, cloud);
  EXPECT_EQ(unlabelled->scene_obstacle_points(), cloud.points.size());
  const CollisionResult r = unlabelled->CheckGripper(*gripper_, X, 0.06, "");
  EXPECT_EQ(r.rejection, Rejection::kCollisionScene) << r.detail;
  EXPECT_EQ(r.obstacle, "scene");
  EXPECT_THAT(r.detail, MatchesRegex("left finger [0-9.]+ mm into unexplained scene points"));

  cloud.labels.assign(cloud.points.size(), 5);  // the points are instance "far"'s
  // As the motion service sees them (the default): obstacles unless the check's target label
  // is theirs, wherever the instance's primitives are.
  auto as_motion = World(parts, cloud);
  EXPECT_EQ(as_motion->scene_obstacle_points(), cloud.points.size());
  const CollisionResult m = as_motion->CheckGripper(*gripper_, X, 0.06, "");
  EXPECT_EQ(m.rejection, Rejection::kCollisionScene) << m.detail;
  EXPECT_EQ(m.obstacle, "scene:5");
  EXPECT_EQ(as_motion->CheckGripper(*gripper_, X, 0.06, "far", 5).rejection, Rejection::kNone);

  // Left to the instances' geometry: a pickable instance's labelled points are its primitives.
  options_.points_as_motion_sees_them = false;
  auto labelled = World(parts, cloud);
  EXPECT_EQ(labelled->scene_obstacle_points(), 0u);
  EXPECT_EQ(labelled->CheckGripper(*gripper_, X, 0.06, "").rejection, Rejection::kNone);

  // A rejected instance's pose is not trusted: its points stay obstacles where its primitives
  // (here far away) do not explain them.
  std::vector<PartIn> rejected = parts;
  rejected[0].pickable = false;
  auto untrusted = World(rejected, cloud);
  EXPECT_EQ(untrusted->scene_obstacle_points(), cloud.points.size());
  EXPECT_EQ(untrusted->CheckGripper(*gripper_, X, 0.06, "").rejection, Rejection::kCollisionScene);

  cloud.labels.assign(cloud.points.size(), 9);  // a segment no instance explains
  auto unknown = World(parts, cloud);
  const CollisionResult u = unknown->CheckGripper(*gripper_, X, 0.06, "");
  EXPECT_EQ(u.rejection, Rejection::kCollisionScene);
  EXPECT_EQ(u.obstacle, "scene:9");
  EXPECT_EQ(unknown->CheckGripper(*gripper_, X, 0.06, "", 9).rejection, Rejection::kNone);
}

TEST_F(CollisionTest, PointsOnTheBinAndOnDetectedPartsAreExplained) {
  options_.points_as_motion_sees_them = false;
  const Eigen::Isometry3d X_bin_P = Pose(0.05, 0.1, 0, 0.3);
  const std::vector<PartIn> parts = {Part("p", X_bin_P)};
  SceneCloud cloud;
  auto add = [&](const Eigen::Vector3d& p_bin) {
    cloud.points.push_back((bin_.X_B_bin * p_bin).cast<float>());
  };
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (int i = 0; i < 400; ++i) {
    const double noise = 0.002 * u(rng);
    add({0.2 * u(rng), 0.3 * u(rng), noise});                   // floor
    add({0.2 + noise, 0.3 * u(rng), 0.1 + 0.1 * u(rng)});       // inside of the +x wall
    add({0.2 * u(rng), -0.304 + noise, 0.1 + 0.1 * u(rng)});    // outside of the -y wall
    add({-0.202 + 0.002 * u(rng), 0.3 * u(rng), 0.2 + noise});  // the -x rim
  }
  // Points on the part's primitives' faces (unlabelled).
  for (const model::PlacedShape& s : library_->Find("bracket")->collision) {
    if (s.shape.type != model::ShapeType::kBox) continue;
    for (int i = 0; i < 50; ++i) {
      Eigen::Vector3d q(u(rng), u(rng), u(rng));
      const int axis = i % 3;
      q[axis] = q[axis] > 0 ? 1.0 : -1.0;
      add(X_bin_P * s.X_parent_shape * (0.5 * s.shape.size.cwiseProduct(q)));
    }
  }
  const size_t explained = cloud.points.size();
  for (int i = 0; i < 30; ++i) add({-0.1 + 0.01 * u(rng), -0.1 + 0.01 * u(rng), 0.05});  // clutter
  auto world = World(parts, cloud);
  EXPECT_EQ(world->scene_obstacle_points(), cloud.points.size() - explained);
  // As the motion service sees them, every point is an obstacle.
  options_.points_as_motion_sees_them = true;
  EXPECT_EQ(World(parts, cloud)->scene_obstacle_points(), cloud.points.size());
}

TEST_F(CollisionTest, ApproachThroughANeighbourThatTheGraspClears) {
  const Eigen::Isometry3d X_bin_t0 = Pose(0, 0, 0);
  auto world = World({Part("t0", X_bin_t0), Part("n1", Pose(0, 0.2, 0, M_PI / 2))});
  const Eigen::Isometry3d X = Annotation("boss_top_across", X_bin_t0);
  ASSERT_EQ(world->CheckGripper(*gripper_, X, 0.08, "t0").rejection, Rejection::kNone);
  // Sliding in sideways from 15 cm along +y at the grasp height: the left finger crosses n1.
  Eigen::Isometry3d side = X;
  side.translation() += bin_.X_B_bin.linear() * Eigen::Vector3d(0, 0.15, 0);
  const CollisionResult r = world->CheckApproach(*gripper_, side, X, 0.08, "t0");
  EXPECT_EQ(r.rejection, Rejection::kCollisionApproach) << r.detail;
  EXPECT_EQ(r.obstacle, "part:n1");
  EXPECT_THAT(r.detail, HasSubstr("part n1"));
  EXPECT_THAT(r.detail, EndsWith(" on the approach"));
  // From above (along T's -z) the path is free; a tilted pre-grasp (sampled sweep) too.
  const Eigen::Isometry3d above = X * Eigen::Translation3d(0, 0, -0.1);
  EXPECT_EQ(world->CheckApproach(*gripper_, above, X, 0.08, "t0").rejection, Rejection::kNone);
  const Eigen::Isometry3d turned = above * Eigen::AngleAxisd(0.2, Eigen::Vector3d::UnitZ());
  EXPECT_EQ(world->CheckApproach(*gripper_, turned, X, 0.08, "t0").rejection, Rejection::kNone);
}

// A neighbour lying across the target 3 cm above the top of the gripper at the grasp: the grasp
// is free, the straight 12 cm lift drives the palm into it (TRANSFER_BLOCKED on the lift); a
// 2 cm lift stays under it.
TEST_F(CollisionTest, LiftIntoANeighbourAboveTheGripper) {
  const Eigen::Isometry3d X_bin_t0 = Pose(0, 0, 0);
  const Eigen::Isometry3d X = Annotation("boss_top_across", X_bin_t0);
  double top = -1e9;  // highest point of the gripper at the grasp, bin frame
  const PlacedGripper placed = PlaceGripper(*gripper_, X, 0.044);
  for (const auto* list : {&placed.palm, &placed.left}) {
    for (const model::PlacedShape& shape : *list) {
      ASSERT_EQ(shape.shape.type, model::ShapeType::kBox);
      const Eigen::Vector3d h = 0.5 * shape.shape.size;
      for (int k = 0; k < 8; ++k) {
        const Eigen::Vector3d corner((k & 1 ? 1 : -1) * h.x(), (k & 2 ? 1 : -1) * h.y(),
                                     (k & 4 ? 1 : -1) * h.z());
        top = std::max(top, (bin_.X_B_bin.inverse() * shape.X_parent_shape * corner).z());
      }
    }
  }
  auto world = World({Part("t0", X_bin_t0), Part("n1", Pose(0, 0, top + 0.03, M_PI / 2))});
  ASSERT_EQ(world->CheckGripper(*gripper_, X, 0.056, "t0").rejection, Rejection::kNone);
  const Eigen::Isometry3d lifted =
      Eigen::Translation3d(bin_.X_B_bin.linear() * Eigen::Vector3d(0, 0, 0.12)) * X;
  const CollisionResult r = world->CheckLift(*gripper_, X, lifted, 0.044, "t0");
  EXPECT_EQ(r.rejection, Rejection::kTransferBlocked) << r.detail;
  EXPECT_EQ(r.obstacle, "part:n1");
  EXPECT_THAT(r.detail, EndsWith(" on the lift"));
  const Eigen::Isometry3d nudged =
      Eigen::Translation3d(bin_.X_B_bin.linear() * Eigen::Vector3d(0, 0, 0.02)) * X;
  EXPECT_EQ(world->CheckLift(*gripper_, X, nudged, 0.044, "t0").rejection, Rejection::kNone);
}

// The part itself at the lift height: a neighbour lying 9 cm above the target's left lug (clear
// of the gripper, which grasps the boss) blocks it; a neighbour beside it and the target's
// own points do not; scene points up there block it like a part.
TEST_F(CollisionTest, LiftedPartIntoANeighbourAboveItsLug) {
  const Eigen::Isometry3d X_bin_t0 = Pose(0, 0, 0);
  const Eigen::Vector3d up_B = bin_.X_B_bin.linear() * Eigen::Vector3d(0, 0, 0.12);
  auto above = World({Part("t0", X_bin_t0), Part("n1", Pose(-0.09, 0, 0.09, M_PI / 2))});
  const CollisionResult r = above->CheckLiftedPart("t0", up_B);
  EXPECT_EQ(r.rejection, Rejection::kTransferBlocked) << r.detail;
  EXPECT_EQ(r.obstacle, "part:n1");
  EXPECT_THAT(r.detail, EndsWith(" at the lift height"));
  // Lifted 2 cm only, it stays below n1.
  EXPECT_EQ(
      above->CheckLiftedPart("t0", bin_.X_B_bin.linear() * Eigen::Vector3d(0, 0, 0.02)).rejection,
      Rejection::kNone);
  // A neighbour beside it on the floor: free; an instance that is not there: free.
  auto beside = World({Part("t0", X_bin_t0), Part("n2", Pose(0, 0.1, 0))});
  EXPECT_EQ(beside->CheckLiftedPart("t0", up_B).rejection, Rejection::kNone);
  EXPECT_EQ(beside->CheckLiftedPart("nobody", up_B).rejection, Rejection::kNone);
  // Points 12 cm above the boss: an obstacle, unless they carry the target's label.
  SceneCloud cloud;
  for (int i = -2; i <= 2; ++i) {
    cloud.points.push_back((InBin(Pose(0.005 * i, 0, 0.12 + 0.04, 0)).translation()).cast<float>());
    cloud.labels.push_back(5);
  }
  auto points = World({Part("t0", X_bin_t0, 3)}, cloud);
  EXPECT_EQ(points->CheckLiftedPart("t0", up_B, 3).rejection, Rejection::kTransferBlocked);
  EXPECT_EQ(points->CheckLiftedPart("t0", up_B, 5).rejection, Rejection::kNone);
}

// A grasp 15 mm beside the boss of n2 (a model-free grasp of something thin): 90 mm open the
// left finger clears the boss; closing to 20 mm it sweeps through it.
TEST_F(CollisionTest, ClosingSweepThroughANeighbour) {
  auto world = World({Part("n2", Pose(0.1, 0.1, 0))});
  const Eigen::Isometry3d X = InBin(TopDown({0.1, 0.085, 0.046}, false));
  ASSERT_EQ(world->CheckGripper(*gripper_, X, 0.09, "").rejection, Rejection::kNone);
  const CollisionResult r = world->CheckClosing(*gripper_, X, 0.09, 0.02, "");
  EXPECT_EQ(r.rejection, Rejection::kCollisionClosing) << r.detail;
  EXPECT_EQ(r.obstacle, "part:n2");
  EXPECT_THAT(r.detail, MatchesRegex("left finger [0-9.]+ mm into part n2 while closing"));
  EXPECT_EQ(world->CheckClosing(*gripper_, X, 0.09, 0.02, "n2").rejection, Rejection::kNone);
  EXPECT_EQ(world->CheckClosing(*gripper_, X, 0.09, 0.08, "").rejection, Rejection::kNone);
}

TEST_F(CollisionTest, BadInputsNameTheField) {
  SceneCloud cloud;
  cloud.points.resize(3, Eigen::Vector3f::Zero());
  cloud.labels.resize(2, 0);
  auto labels = GraspWorld::Create(bin_, {}, *library_, cloud, options_);
  EXPECT_EQ(labels.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_THAT(labels.status().message(), HasSubstr("scene_cloud.labels: 2 labels for 3 points"));
  PartIn unknown = Part("x", Pose(0, 0, 0));
  unknown.part_type = "sprocket";
  auto type =
      GraspWorld::Create(bin_, {Part("a", Pose(0, 0, 0)), unknown}, *library_, {}, options_);
  EXPECT_EQ(type.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_THAT(type.status().message(), HasSubstr("parts[1].part_type: unknown type 'sprocket'"));
  bin_.inner_size.y() = 0.0;
  auto size = GraspWorld::Create(bin_, {}, *library_, {}, options_);
  EXPECT_THAT(size.status().message(), HasSubstr("bin.inner_size"));
  bin_.inner_size.y() = 0.6;
  options_.octree_resolution = 0.0;
  auto res = GraspWorld::Create(bin_, {}, *library_, {}, options_);
  EXPECT_THAT(res.status().message(), HasSubstr("options.octree_resolution: 0 must be > 0"));
}

// A settled-looking bin of 20 brackets (fixed seed) with a scene cloud on the floor, the parts
// and a few clutter blobs; every annotation of every part is checked. Prints the cost of each
// check (not asserted: speed is for benchmarks).
TEST_F(CollisionTest, PrintsTimingsForABinOfTwentyParts) {
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  std::vector<PartIn> parts;
  for (int i = 0; i < 20; ++i) {
    parts.push_back(
        Part(absl::StrCat("p", i), Pose(0.15 * u(rng), 0.24 * u(rng), 0, M_PI * u(rng)), i + 1));
  }
  SceneCloud cloud;
  for (int i = 0; i < 40000; ++i) {
    cloud.points.push_back(
        (bin_.X_B_bin * Eigen::Vector3d(0.2 * u(rng), 0.3 * u(rng), 0.001 * u(rng))).cast<float>());
    cloud.labels.push_back(0);
  }
  for (int b = 0; b < 5; ++b) {
    const Eigen::Vector3d c(0.15 * u(rng), 0.25 * u(rng), 0.02);
    for (int i = 0; i < 200; ++i) {
      cloud.points.push_back(
          (bin_.X_B_bin * (c + 0.015 * Eigen::Vector3d(u(rng), u(rng), u(rng)))).cast<float>());
      cloud.labels.push_back(0);
    }
  }
  const auto t0 = std::chrono::steady_clock::now();
  auto world = World(parts, cloud);
  const auto t1 = std::chrono::steady_clock::now();
  ASSERT_NE(world, nullptr);

  // Per check: [gripper, approach, closing, clearance]; the rounds' best mean (the machine is
  // shared) and the mean over the candidates the gripper check finds free (all obstacles
  // visited: the expensive case).
  using Clock = std::chrono::steady_clock;
  auto us = [](Clock::time_point a, Clock::time_point b) {
    return std::chrono::duration<double, std::micro>(b - a).count();
  };
  std::map<Rejection, int> outcomes;
  std::array<double, 4> best{1e9, 1e9, 1e9, 1e9}, free_sum{0, 0, 0, 0};
  int n = 0, n_free = 0;
  for (int round = 0; round < 20; ++round) {
    std::array<double, 4> sum{0, 0, 0, 0};
    n = 0;
    for (const PartIn& p : parts) {
      for (const model::GraspAnnotation& a : library_->Find("bracket")->grasps) {
        const Eigen::Isometry3d X = p.X_B_P * a.X_P_tcp;
        const Eigen::Isometry3d pre = X * Eigen::Translation3d(0, 0, -0.1);
        const double open = std::min(a.width + 0.01, gripper_->width_max);
        const auto a0 = Clock::now();
        const CollisionResult g = world->CheckGripper(*gripper_, X, open, p.instance_id);
        const auto a1 = Clock::now();
        world->CheckApproach(*gripper_, pre, X, open, p.instance_id);
        const auto a2 = Clock::now();
        world->CheckClosing(*gripper_, X, open, a.width, p.instance_id);
        const auto a3 = Clock::now();
        world->Clearance(*gripper_, X, open, p.instance_id);
        const auto a4 = Clock::now();
        const std::array<double, 4> t{us(a0, a1), us(a1, a2), us(a2, a3), us(a3, a4)};
        for (int k = 0; k < 4; ++k) sum[k] += t[k];
        if (g.rejection == Rejection::kNone) {
          for (int k = 0; k < 4; ++k) free_sum[k] += t[k];
          ++n_free;
        }
        ++n;
        if (round == 0) ++outcomes[g.rejection];
      }
    }
    for (int k = 0; k < 4; ++k) best[k] = std::min(best[k], sum[k] / n);
  }
  // Top-down poses over the pile (fingertips 0.04..0.11 m up): mostly free, so every obstacle
  // near them is visited.
  std::array<double, 4> random_sum{0, 0, 0, 0};
  int n_random = 0, n_random_free = 0;
  for (int i = 0; i < 400; ++i) {
    const Eigen::Isometry3d X =
        InBin(Pose(0.15 * u(rng), 0.25 * u(rng), 0.095 + 0.035 * u(rng), M_PI * u(rng)) *
              Eigen::AngleAxisd(M_PI, Eigen::Vector3d::UnitX()));
    const Eigen::Isometry3d pre = X * Eigen::Translation3d(0, 0, -0.1);
    const auto a0 = Clock::now();
    const CollisionResult g = world->CheckGripper(*gripper_, X, 0.06, "");
    const auto a1 = Clock::now();
    world->CheckApproach(*gripper_, pre, X, 0.06, "");
    const auto a2 = Clock::now();
    world->CheckClosing(*gripper_, X, 0.06, 0.03, "");
    const auto a3 = Clock::now();
    world->Clearance(*gripper_, X, 0.06, "");
    const auto a4 = Clock::now();
    const std::array<double, 4> t{us(a0, a1), us(a1, a2), us(a2, a3), us(a3, a4)};
    for (int k = 0; k < 4; ++k) random_sum[k] += t[k];
    ++n_random;
    if (g.rejection == Rejection::kNone) ++n_random_free;
  }
  std::printf("world: %zu parts, %zu cloud points -> %zu scene obstacle points, built in %.2f ms\n",
              parts.size(), cloud.points.size(), world->scene_obstacle_points(),
              std::chrono::duration<double, std::milli>(t1 - t0).count());
  std::printf(
      "per check, best round mean of %d candidates: gripper %.1f us, approach %.1f us, "
      "closing %.1f us, clearance %.1f us\n",
      n, best[0], best[1], best[2], best[3]);
  if (n_free > 0) {
    std::printf(
        "per check, free candidates (%d): gripper %.1f us, approach %.1f us, closing %.1f "
        "us, clearance %.1f us\n",
        n_free, free_sum[0] / n_free, free_sum[1] / n_free, free_sum[2] / n_free,
        free_sum[3] / n_free);
  }
  std::printf(
      "per check, %d top-down poses over the pile (%d free): gripper %.1f us, approach "
      "%.1f us, closing %.1f us, clearance %.1f us\n",
      n_random, n_random_free, random_sum[0] / n_random, random_sum[1] / n_random,
      random_sum[2] / n_random, random_sum[3] / n_random);
  for (const auto& [reason, count] : outcomes) {
    std::printf("  %s: %d\n", RejectionName(reason), count);
  }
  // The bin is crowded: some grasps are free and some are not.
  EXPECT_GT(outcomes[Rejection::kNone], 0);
  EXPECT_GT(n_random_free, 0);
  EXPECT_LT(n_random_free, n_random);
  EXPECT_GT(outcomes[Rejection::kCollisionNeighbour], 0);
  EXPECT_GT(world->scene_obstacle_points(), 0u);
}

}  // namespace
}  // namespace cell::grasp
