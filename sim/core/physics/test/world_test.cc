// The whole world: humanoid + cell + part library from sim/assets. Parts resting on solids,
// the door, the conveyor, contacts.
#include <cmath>

#include "gtest/gtest.h"
#include "sim/core/physics/test/test_util.h"
#include "sim/core/physics/world.h"

namespace cell::sim {
namespace {

using testing::ExtremeZ;
using testing::LoadModels;
using testing::Models;
using testing::SettleParts;

constexpr char kPart[] = "bracket";

class WorldTest : public ::testing::Test {
 protected:
  void SetUp() override {
    auto models = LoadModels();
    ASSERT_TRUE(models.ok()) << models.status();
    m_ = *models;
    auto world = PhysicsWorld::Create(m_->robot, m_->cell, m_->parts, PhysicsOptions{});
    ASSERT_TRUE(world.ok()) << world.status();
    world_ = std::move(*world);
    // The robot stands at the bin station with its arm hanging, out of the way.
    world_->SetBasePose(m_->cell.FindStation("bin")->X_W_base);
    part_ = m_->parts.Find(kPart);
    ASSERT_NE(part_, nullptr);
  }

  Eigen::Isometry3d Above(double x, double y, double z, double gap = 0.0) const {
    return testing::PoseAbove(*part_, x, y, z, gap);
  }
  double LowestPoint(int id) const { return ExtremeZ(part_->collision, Part(id).X_W_part, -1); }
  PartBody Part(int id) const { return testing::FindPart(*world_, id); }

  const Models* m_ = nullptr;
  const model::PartType* part_ = nullptr;
  std::unique_ptr<PhysicsWorld> world_;
};

TEST_F(WorldTest, RejectsBadOptionsAndUnknownParts) {
  PhysicsOptions bad;
  bad.time_step = 0.0;
  auto world = PhysicsWorld::Create(m_->robot, m_->cell, m_->parts, bad);
  EXPECT_EQ(world.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_NE(world.status().message().find("time_step"), std::string::npos);

  auto id = world_->AddPart("no_such_part", Eigen::Isometry3d::Identity());
  EXPECT_EQ(id.status().code(), absl::StatusCode::kNotFound);
  EXPECT_NE(id.status().message().find("no_such_part"), std::string::npos);
  EXPECT_TRUE(world_->Parts().empty());
}

TEST_F(WorldTest, PartDroppedOnTheTableRestsOnItsTop) {
  const model::Solid* table = m_->cell.FindSolid("loading_table");
  ASSERT_NE(table, nullptr);
  const double top = ExtremeZ(table->shapes, table->X_W_solid, +1);
  EXPECT_NEAR(top, 1.10, 1e-9);
  // Between the bin's +x wall (x 2.234) and the table's far edge (x 2.50).
  auto id = world_->AddPart(kPart, Above(2.37, 1.20, top, 0.03));
  ASSERT_TRUE(id.ok()) << id.status();
  EXPECT_EQ(*id, 0);
  ASSERT_TRUE(SettleParts(*world_, 3.0));
  const PartBody p = Part(*id);
  EXPECT_TRUE(p.sleeping);
  EXPECT_NEAR(LowestPoint(*id), top, 2e-3);
  EXPECT_LT((p.X_W_part.translation().head<2>() - Eigen::Vector2d(2.37, 1.20)).norm(), 0.02);

  // The table carries the part's weight.
  double force = 0.0;
  for (const Contact& c : world_->Contacts()) {
    const bool pair = (c.body_a == "part:0" && c.body_b == "solid:loading_table") ||
                      (c.body_b == "part:0" && c.body_a == "solid:loading_table");
    if (pair) force += c.normal_force;
    EXPECT_TRUE(pair) << c.body_a << " / " << c.body_b;
  }
  EXPECT_NEAR(force, part_->mass * 9.81, 0.05 * part_->mass * 9.81);
}

TEST_F(WorldTest, RobotLinksCollideWithTheWorkstation) {
  // The hand pointing down, its fingertips pushed 10 mm into the loading table's top.
  const model::RobotModel& robot = m_->robot;
  const Eigen::VectorXd q = testing::ArmForward(robot);
  const Eigen::Isometry3d X_base_tcp = *robot.ForwardKinematics(q, "tcp");
  const double tip_below_tcp =
      X_base_tcp.translation().z() - ExtremeZ(robot.FindLink("finger_left_link")->collision,
                                              *robot.ForwardKinematics(q, "finger_left_link"), -1);
  Eigen::Isometry3d X_W_base = Eigen::Isometry3d::Identity();
  X_W_base.translation() =
      Eigen::Vector3d(2.37, 1.20, 1.10 + tip_below_tcp - 0.01) - X_base_tcp.translation();
  world_->SetBasePose(X_W_base);
  world_->SetJointState(q);
  for (int i = 0; i < 5; ++i) {
    world_->SetJointTorques(testing::HoldTorques(robot, *world_, q));
    world_->Step();
  }
  double force = 0.0;
  for (const Contact& c : world_->Contacts()) {
    if (c.body_a.rfind("link:finger_", 0) == 0 && c.body_b == "solid:loading_table") {
      force += c.normal_force;
    }
    if (c.body_b.rfind("link:finger_", 0) == 0 && c.body_a == "solid:loading_table") {
      force += c.normal_force;
    }
  }
  EXPECT_GT(force, 10.0);
}

TEST_F(WorldTest, RemovedPartsAreGoneAndTeleportedPartsWake) {
  auto a = world_->AddPart(kPart, Above(2.37, 1.00, 1.10, 0.01));
  auto b = world_->AddPart(kPart, Above(2.37, 1.40, 1.10, 0.01));
  ASSERT_TRUE(a.ok() && b.ok());
  ASSERT_TRUE(SettleParts(*world_, 3.0));
  world_->RemovePart(*a);
  ASSERT_EQ(world_->Parts().size(), 1u);
  EXPECT_EQ(world_->Parts()[0].id, *b);
  world_->SetPartPose(*b, Above(2.37, 1.40, 1.10, 0.10));
  EXPECT_FALSE(world_->Parts()[0].sleeping);
  for (int i = 0; i < 50; ++i) world_->Step();
  EXPECT_LT(Part(*b).v_W.z(), -0.5);  // falling again
}

TEST_F(WorldTest, RemovingASupportWakesWhatRestsOnIt) {
  auto below = world_->AddPart(kPart, Above(2.37, 1.20, 1.10, 0.002));
  ASSERT_TRUE(below.ok());
  ASSERT_TRUE(SettleParts(*world_, 3.0));
  const double top = ExtremeZ(part_->collision, Part(*below).X_W_part, +1);
  auto above = world_->AddPart(kPart, Above(2.37, 1.20, top, 0.002));
  ASSERT_TRUE(above.ok());
  ASSERT_TRUE(SettleParts(*world_, 3.0));
  const double z_rest = Part(*above).X_W_part.translation().z();
  EXPECT_GT(z_rest, 1.14);  // on the lower part's boss
  world_->RemovePart(*below);
  EXPECT_FALSE(Part(*above).sleeping);
  ASSERT_TRUE(SettleParts(*world_, 3.0));
  EXPECT_NEAR(LowestPoint(*above), 1.10, 2e-3);  // fell onto the table
}

TEST_F(WorldTest, DoorSlidesAlongItsOpenDirection) {
  const model::Door& door = m_->cell.door;
  const model::Solid* panel = m_->cell.FindSolid(door.solid);
  ASSERT_NE(panel, nullptr);
  const Eigen::Vector3d closed = panel->X_W_solid.translation();
  const Eigen::Vector3d open = closed + door.open_direction_W * door.travel;
  auto touches_door = [&](const Eigen::Vector3d& p) {
    Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
    X.translation() = p - part_->p_P_com;
    auto id = world_->AddPart(kPart, X);
    EXPECT_TRUE(id.ok());
    world_->Step();
    bool touches = false;
    for (const Contact& c : world_->Contacts()) {
      touches |= (c.body_a == "solid:" + door.solid || c.body_b == "solid:" + door.solid);
    }
    world_->RemovePart(*id);
    return touches;
  };
  EXPECT_TRUE(touches_door(closed));
  EXPECT_FALSE(touches_door(open));
  world_->SetDoorOpening(door.travel);
  world_->Step();
  EXPECT_FALSE(touches_door(closed));
  EXPECT_TRUE(touches_door(open));
  world_->SetDoorOpening(10 * door.travel);  // clamped to the travel
  world_->Step();
  EXPECT_TRUE(touches_door(open));
}

TEST_F(WorldTest, ConveyorCarriesAPartAlongTheBelt) {
  const model::Conveyor& belt = m_->cell.conveyor;
  const Eigen::Vector3d centre = belt.X_W_belt.translation();
  auto id = world_->AddPart(kPart, Above(centre.x() + 0.3, centre.y(), centre.z(), 0.005));
  ASSERT_TRUE(id.ok());
  ASSERT_TRUE(SettleParts(*world_, 3.0));
  const Eigen::Vector3d start = Part(*id).X_W_part.translation();
  EXPECT_NEAR(LowestPoint(*id), centre.z(), 2e-3);

  world_->SetConveyorSpeed(belt.speed);
  for (int i = 0; i < 1000; ++i) world_->Step();  // 2 s
  const Eigen::Vector3d moved = Part(*id).X_W_part.translation() - start;
  const Eigen::Vector3d x_belt = belt.X_W_belt.linear().col(0);
  EXPECT_NEAR(moved.dot(x_belt), 2.0 * belt.speed, 0.2 * belt.speed);  // carried
  EXPECT_LT((moved - moved.dot(x_belt) * x_belt).norm(), 0.01);        // not sideways
  EXPECT_NEAR(Part(*id).v_W.dot(x_belt), belt.speed, 0.01);

  world_->SetConveyorSpeed(0.0);
  for (int i = 0; i < 250; ++i) world_->Step();
  EXPECT_LT(Part(*id).v_W.norm(), 0.01);  // the stopped belt holds it by friction
}

}  // namespace
}  // namespace cell::sim
