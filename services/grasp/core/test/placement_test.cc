// PlacementPlanner (placement.h) with the cell (cell.yaml), the robot's gripper and the
// bracket: the seated pose for a known grasp into a fixture measured off nominal, the insertion
// line and the retreat, COLLISION_TARGET for grasps that hit the nozzle or the plate and for a
// seat that misses the pins, the seat clearance, and the part flat on the conveyor.
#include "services/grasp/core/placement.h"

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <random>

#include "gmock/gmock.h"
#include "gtest/gtest.h"
#include "services/common/model/robot_model.h"

namespace cell::grasp {
namespace {

using ::testing::HasSubstr;

std::string Root() {
  const char* r = std::getenv("CELL_SOURCE_DIR");
  return r ? r : ".";
}

double Angle(const Eigen::Matrix3d& A, const Eigen::Matrix3d& B) {
  return Eigen::AngleAxisd(A.transpose() * B).angle();
}

class PlacementTest : public ::testing::Test {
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
    auto cell = model::LoadCellDescription(Root() + "/sim/assets/cell/cell.yaml");
    ASSERT_TRUE(cell.ok()) << cell.status();
    cell_ = new model::CellDescription(*std::move(cell));
  }

  void SetUp() override {
    ASSERT_NE(cell_, nullptr);
    bracket_ = library_->Find("bracket");
    ASSERT_NE(bracket_, nullptr);
    // B: the base at the cnc station; the fixture measured 21 mm and 1.5 deg off nominal.
    const model::Station* station = cell_->FindStation("cnc");
    ASSERT_NE(station, nullptr);
    const Eigen::Isometry3d X_B_W = station->X_W_base.inverse();
    X_B_fixture_nominal_ = X_B_W * cell_->fixture.X_W_fixture;
    X_B_fixture_ = X_B_fixture_nominal_ * Eigen::Translation3d(0.015, -0.0147, 0.0) *
                   Eigen::AngleAxisd(1.5 * M_PI / 180, Eigen::Vector3d::UnitZ());
    X_B_conveyor_ = X_B_W * cell_->conveyor.X_W_belt;
  }

  const model::GraspAnnotation& Grasp(const std::string& name) const {
    for (const model::GraspAnnotation& a : bracket_->grasps) {
      if (a.name == name) return a;
    }
    ADD_FAILURE() << "no annotation " << name;
    return bracket_->grasps.front();
  }

  PlacementRequestIn Request(const Eigen::Isometry3d& X_P_T, double width) const {
    PlacementRequestIn in;
    in.part = bracket_;
    in.X_T_P = X_P_T.inverse();
    in.grasp_width = width;
    in.X_B_fixture = X_B_fixture_;
    in.X_B_conveyor = X_B_conveyor_;
    return in;
  }

  PlacementRequestIn Request(const std::string& annotation) const {
    return Request(Grasp(annotation).X_P_tcp, Grasp(annotation).width);
  }

  static Gripper* gripper_;
  static model::PartLibrary* library_;
  static model::CellDescription* cell_;
  const model::PartType* bracket_ = nullptr;
  Eigen::Isometry3d X_B_fixture_nominal_, X_B_fixture_, X_B_conveyor_;
  PlacementConfig config_;
};
Gripper* PlacementTest::gripper_ = nullptr;
model::PartLibrary* PlacementTest::library_ = nullptr;
model::CellDescription* PlacementTest::cell_ = nullptr;

TEST_F(PlacementTest, SeatedPoseForAKnownGraspIsCorrectToATenthOfAMillimetre) {
  PlacementPlanner planner(*cell_, config_);
  const PlacementRequestIn in = Request("boss_top_across");
  const PlacementOut out = planner.Plan(in, *gripper_);
  EXPECT_TRUE(out.ok) << out.message;
  const Eigen::Isometry3d X_B_P_seated = X_B_fixture_ * bracket_->X_fixture_P;
  const Eigen::Isometry3d X_B_P = out.X_B_T_place * in.X_T_P;
  EXPECT_LT((X_B_P.translation() - X_B_P_seated.translation()).norm(), 1e-4);
  EXPECT_LT(Angle(X_B_P.linear(), X_B_P_seated.linear()), 1e-4);
  EXPECT_LT((out.X_B_P.translation() - X_B_P_seated.translation()).norm(), 1e-9);
  // By hand: boss_top_across is 46 mm above P's origin pointing down, and the bracket's seat
  // is the fixture frame itself.
  const Eigen::Vector3d p_B_T = X_B_fixture_ * Eigen::Vector3d(0, 0, 0.046);
  EXPECT_LT((out.X_B_T_place.translation() - p_B_T).norm(), 1e-4);
  EXPECT_LT((out.X_B_T_place.linear().col(2) + X_B_fixture_.linear().col(2)).norm(), 1e-4);
  EXPECT_NEAR(out.release_width, Grasp("boss_top_across").width + config_.release_margin, 1e-12);
  EXPECT_EQ(out.max_insertion_force, config_.max_insertion_force);

  // A top grasp is a half turn, its own inverse: hold the part off-centre and turned as well.
  Eigen::Isometry3d X_P_T = Grasp("boss_top_across").X_P_tcp;
  X_P_T = Eigen::Translation3d(0.004, -0.003, 0.0) * X_P_T *
          Eigen::AngleAxisd(0.35, Eigen::Vector3d::UnitZ());
  const PlacementRequestIn turned = Request(X_P_T, Grasp("boss_top_across").width);
  const PlacementOut held = planner.Plan(turned, *gripper_);
  EXPECT_TRUE(held.ok) << held.message;
  const Eigen::Isometry3d X_B_P_held = held.X_B_T_place * turned.X_T_P;
  EXPECT_LT((X_B_P_held.translation() - X_B_P_seated.translation()).norm(), 1e-4);
  EXPECT_LT(Angle(X_B_P_held.linear(), X_B_P_seated.linear()), 1e-4);
  EXPECT_LT((held.X_B_T_place.translation() - X_B_fixture_ * X_P_T.translation()).norm(), 1e-4);
}

TEST_F(PlacementTest, PrePlaceIsOnTheFixtureAxisAndTheRetreatAlongTheTcpsMinusZ) {
  PlacementPlanner planner(*cell_, config_);
  PlacementOut out = planner.Plan(Request("boss_top_across"), *gripper_);
  const Eigen::Vector3d z_B = X_B_fixture_.linear().col(2);
  const Eigen::Vector3d up = out.X_B_T_preplace.translation() - out.X_B_T_place.translation();
  EXPECT_LT((up - config_.approach_distance * z_B).norm(), 1e-12);
  EXPECT_LT(Angle(out.X_B_T_preplace.linear(), out.X_B_T_place.linear()), 1e-12);
  EXPECT_LT((out.insertion_direction_B + z_B).norm(), 1e-12);
  EXPECT_DOUBLE_EQ(out.insertion_distance, config_.approach_distance);
  const Eigen::Vector3d back = out.X_B_T_retreat.translation() - out.X_B_T_place.translation();
  EXPECT_LT((back + config_.retreat_distance * out.X_B_T_place.linear().col(2)).norm(), 1e-12);
  EXPECT_LT(Angle(out.X_B_T_retreat.linear(), out.X_B_T_place.linear()), 1e-12);
  EXPECT_GT(back.dot(z_B), 0.079);  // a top grasp retreats upwards

  PlacementRequestIn in = Request("boss_top_across");
  in.approach_distance = 0.1;
  in.retreat_distance = 0.05;
  in.release_margin = 0.004;
  out = planner.Plan(in, *gripper_);
  EXPECT_NEAR((out.X_B_T_preplace.translation() - out.X_B_T_place.translation()).norm(), 0.1,
              1e-12);
  EXPECT_NEAR((out.X_B_T_retreat.translation() - out.X_B_T_place.translation()).norm(), 0.05,
              1e-12);
  EXPECT_NEAR(out.release_width, in.grasp_width + 0.004, 1e-12);
}

TEST_F(PlacementTest, SeatClearanceIsSmallPositiveAndMovesWithTheFixture) {
  PlacementPlanner planner(*cell_, config_);
  const PlacementOut out = planner.Plan(Request("boss_top_across"), *gripper_);
  // Pins d12.5 in the lugs' primitives: a 13.4 mm square around each d13 hole.
  std::printf("seat clearance %.3f mm (%s)\n", out.seat_clearance * 1e3, out.message.c_str());
  EXPECT_GT(out.seat_clearance, 0.0);
  EXPECT_LT(out.seat_clearance, 0.001);
  PlacementRequestIn nominal = Request("boss_top_across");
  nominal.X_B_fixture = X_B_fixture_nominal_;
  EXPECT_NEAR(planner.Plan(nominal, *gripper_).seat_clearance, out.seat_clearance, 1e-6);
}

TEST_F(PlacementTest, GraspsThatHitTheNozzleOrThePlateAreCollisionTarget) {
  PlacementPlanner planner(*cell_, config_);
  // A side grasp of the boss from -y (T z = P y, closing along P x, 45 mm up): the palm is
  // where the coolant nozzle's tip is (85 mm in front of the pin line, 50 mm up).
  Eigen::Isometry3d X_P_T = Eigen::Isometry3d::Identity();
  X_P_T.linear().col(0) = Eigen::Vector3d::UnitZ();
  X_P_T.linear().col(1) = Eigen::Vector3d::UnitX();
  X_P_T.linear().col(2) = Eigen::Vector3d::UnitY();
  X_P_T.translation() = Eigen::Vector3d(0, 0.0, 0.045);
  const PlacementOut side = planner.Plan(Request(X_P_T, 0.044), *gripper_);
  std::printf("side grasp: %s\n", side.message.c_str());
  EXPECT_FALSE(side.ok);
  EXPECT_EQ(side.reasons, std::vector<Rejection>{Rejection::kCollisionTarget});
  EXPECT_THAT(side.message, HasSubstr("palm"));
  EXPECT_THAT(side.message, HasSubstr("into coolant_nozzle"));
  EXPECT_GT(side.seat_clearance, 0.0);
  // Onto the conveyor with the part's x along the belt, the retreat (along T's -z = P's -y)
  // runs across the belt into the side rail; held turned by 90 deg it runs along the belt.
  PlacementRequestIn belt = Request(X_P_T, 0.044);
  belt.target = PlacementRequestIn::Target::kConveyor;
  const PlacementOut across = planner.Plan(belt, *gripper_);
  EXPECT_FALSE(across.ok);
  EXPECT_THAT(across.message, HasSubstr("palm"));
  EXPECT_THAT(across.message, HasSubstr("into conveyor_frame on the retreat"));
  belt.X_B_T_hold = X_B_conveyor_ * Eigen::AngleAxisd(M_PI / 2, Eigen::Vector3d::UnitZ()) * X_P_T;
  const PlacementOut along = planner.Plan(belt, *gripper_);
  EXPECT_TRUE(along.ok) << along.message;

  // body_top_across_left holds the plate at mid-height: the fingertips reach 9 mm below it.
  const PlacementOut low = planner.Plan(Request("body_top_across_left"), *gripper_);
  std::printf("low grasp: %s\n", low.message.c_str());
  EXPECT_FALSE(low.ok);
  EXPECT_EQ(low.reasons, std::vector<Rejection>{Rejection::kCollisionTarget});
  EXPECT_THAT(low.message, HasSubstr("finger 9.0 mm into fixture_plate at the release"));
}

TEST_F(PlacementTest, ASeatOffThePinsDoesNotClear) {
  model::PartType shifted = *bracket_;
  shifted.X_fixture_P = Eigen::Translation3d(0.003, 0, 0) * shifted.X_fixture_P;
  PlacementPlanner planner(*cell_, config_);
  PlacementRequestIn in = Request("boss_top_across");
  in.part = &shifted;
  const PlacementOut out = planner.Plan(in, *gripper_);
  std::printf("seat 3 mm off: %s\n", out.message.c_str());
  EXPECT_FALSE(out.ok);
  EXPECT_EQ(out.seat_clearance, 0.0);
  EXPECT_EQ(out.reasons, std::vector<Rejection>{Rejection::kCollisionTarget});
  EXPECT_THAT(out.message, HasSubstr("does not clear fixture_pin_"));
  EXPECT_THAT(out.message, HasSubstr("into fixture_pin_"));
}

TEST_F(PlacementTest, ConveyorPutsThePartFlatAtTheReleaseHeight) {
  PlacementPlanner planner(*cell_, config_);
  PlacementRequestIn in = Request("boss_top_across");
  in.target = PlacementRequestIn::Target::kConveyor;
  PlacementOut out = planner.Plan(in, *gripper_);
  EXPECT_TRUE(out.ok) << out.message;
  const Eigen::Isometry3d X_belt_P = X_B_conveyor_.inverse() * out.X_B_P;
  EXPECT_LT((X_belt_P.translation() - Eigen::Vector3d(0, 0, 0.005)).norm(), 1e-9);
  EXPECT_LT(Angle(X_belt_P.linear(), Eigen::Matrix3d::Identity()), 1e-9);  // x along the belt
  EXPECT_LT(((out.X_B_T_place * in.X_T_P).translation() - out.X_B_P.translation()).norm(), 1e-9);
  const Eigen::Vector3d z_B = X_B_conveyor_.linear().col(2);
  EXPECT_LT((out.X_B_T_preplace.translation() - out.X_B_T_place.translation() -
             config_.approach_distance * z_B)
                .norm(),
            1e-12);
  EXPECT_LT((out.insertion_direction_B + z_B).norm(), 1e-12);
  in.release_height = 0.02;
  out = planner.Plan(in, *gripper_);
  EXPECT_NEAR((X_B_conveyor_.inverse() * out.X_B_P).translation().z(), 0.02, 1e-12);
}

TEST_F(PlacementTest, ConveyorYawIsTheOneClosestToTheHoldOrientation) {
  PlacementPlanner planner(*cell_, config_);
  PlacementRequestIn in = Request("boss_top_across");
  in.target = PlacementRequestIn::Target::kConveyor;
  const Eigen::Matrix3d R_P_T = in.X_T_P.inverse().linear();
  auto place_rotation = [&](double yaw) {
    return Eigen::Matrix3d(X_B_conveyor_.linear() *
                           Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()) * R_P_T);
  };
  // Held as the place pose at yaw 0.7: that yaw comes back.
  in.X_B_T_hold = Eigen::Isometry3d(place_rotation(0.7));
  PlacementOut out = planner.Plan(in, *gripper_);
  EXPECT_LT(Angle(out.X_B_T_place.linear(), place_rotation(0.7)), 1e-9);
  // Held tilted: no yaw (1 deg steps) is closer than the chosen one.
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (int trial = 0; trial < 20; ++trial) {
    const Eigen::Matrix3d R_hold =
        place_rotation(M_PI * u(rng)) *
        Eigen::AngleAxisd(0.4 * u(rng), Eigen::Vector3d(u(rng), u(rng), u(rng)).normalized())
            .toRotationMatrix();
    in.X_B_T_hold = Eigen::Isometry3d(R_hold);
    out = planner.Plan(in, *gripper_);
    const double chosen = Angle(out.X_B_T_place.linear(), R_hold);
    for (int deg = -180; deg < 180; ++deg) {
      EXPECT_LE(chosen, Angle(place_rotation(deg * M_PI / 180), R_hold) + 1e-9) << deg;
    }
    // Still flat at the release height.
    const Eigen::Isometry3d X_belt_P = X_B_conveyor_.inverse() * out.X_B_P;
    EXPECT_NEAR(X_belt_P.linear()(2, 2), 1.0, 1e-12);
    EXPECT_NEAR(X_belt_P.translation().z(), config_.conveyor_release_height, 1e-12);
  }
}

}  // namespace
}  // namespace cell::grasp
