#include "sim/core/trajectory.h"

#include <cstdlib>
#include <random>

#include "gmock/gmock.h"
#include "gtest/gtest.h"

namespace cell::sim {
namespace {

using ::testing::HasSubstr;

class TrajectoryTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    const std::string root = std::getenv("CELL_SOURCE_DIR") ? std::getenv("CELL_SOURCE_DIR") : ".";
    auto robot = model::RobotModel::Load(root + "/sim/assets/robot/humanoid.urdf",
                                         root + "/sim/assets/robot/limits.yaml");
    ASSERT_TRUE(robot.ok()) << robot.status();
    robot_ = new model::RobotModel(std::move(*robot));
  }
  static const model::RobotModel& robot() { return *robot_; }

  JointTrajectory Valid() const {
    JointTrajectory t;
    t.joint_names = {"arm_joint_1", "arm_joint_2"};
    t.points.push_back({0.0, {0.0, 0.0}, {0.0, 0.0}, {}});
    t.points.push_back({1.0, {0.3, -0.2}, {0.0, 0.0}, {}});
    return t;
  }
  static model::RobotModel* robot_;
};
model::RobotModel* TrajectoryTest::robot_ = nullptr;

TEST_F(TrajectoryTest, AcceptsAValidTrajectory) {
  EXPECT_TRUE(ValidateTrajectory(robot(), Valid()).ok());
}

struct Bad {
  std::string name;
  std::function<void(JointTrajectory&)> edit;
  std::string fragment;
};

TEST_F(TrajectoryTest, RejectsEachMalformedFieldByName) {
  const double huge = 1e3;
  const std::vector<Bad> cases = {
      {"nan", [](JointTrajectory& t) { t.points[1].positions[0] = std::nan(""); },
       "points[1].positions[0]"},
      {"count", [](JointTrajectory& t) { t.points[1].positions.push_back(0.1); },
       "has 3 values, expected 2"},
      {"unknown", [](JointTrajectory& t) { t.joint_names[1] = "elbow_of_doom"; },
       "joint_names[1] 'elbow_of_doom'"},
      {"duplicate", [](JointTrajectory& t) { t.joint_names[1] = "arm_joint_1"; }, "twice"},
      {"limit", [huge](JointTrajectory& t) { t.points[1].positions[1] = huge; }, "outside"},
      {"speed", [huge](JointTrajectory& t) { t.points[1].velocities[0] = huge; },
       "exceeds the limit"},
      {"time", [](JointTrajectory& t) { t.points[1].time_from_start = 0.0; },
       "is not after the previous"},
      {"negative time", [](JointTrajectory& t) { t.points[0].time_from_start = -1; }, ">= 0"},
      {"empty", [](JointTrajectory& t) { t.points.clear(); }, "points is empty"},
      {"no names", [](JointTrajectory& t) { t.joint_names.clear(); }, "joint_names is empty"},
  };
  for (const Bad& c : cases) {
    JointTrajectory t = Valid();
    c.edit(t);
    const absl::Status s = ValidateTrajectory(robot(), t);
    EXPECT_EQ(s.code(), absl::StatusCode::kInvalidArgument) << c.name;
    EXPECT_THAT(s.message(), HasSubstr(c.fragment)) << c.name << ": " << s.message();
  }
}

TEST_F(TrajectoryTest, SamplerPassesThroughEveryPointWithItsVelocity) {
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> u(-0.5, 0.5);
  JointTrajectory t;
  t.joint_names = {"arm_joint_1", "arm_joint_2", "arm_joint_3"};
  double time = 0;
  for (int i = 0; i < 6; ++i) {
    TrajectoryPoint p;
    p.time_from_start = time;
    time += 0.3 + (u(rng) + 0.5);
    for (int j = 0; j < 3; ++j) {
      p.positions.push_back(u(rng));
      p.velocities.push_back(i == 0 || i == 5 ? 0.0 : u(rng));
    }
    t.points.push_back(p);
  }
  TrajectorySampler sampler(t);
  EXPECT_DOUBLE_EQ(sampler.duration(), t.points.back().time_from_start);
  for (const TrajectoryPoint& p : t.points) {
    const JointSample s = sampler.Sample(p.time_from_start);
    for (int j = 0; j < 3; ++j) {
      EXPECT_NEAR(s.q[j], p.positions[j], 1e-9);
      EXPECT_NEAR(s.qd[j], p.velocities[j], 1e-6);
    }
  }
  // Continuous in between: tiny steps give tiny changes.
  for (double x = 0; x < sampler.duration(); x += 0.001) {
    EXPECT_LT((sampler.Sample(x + 1e-4).q - sampler.Sample(x).q).norm(), 1e-3);
  }
  // After the end: hold the last point at rest.
  const JointSample end = sampler.Sample(sampler.duration() + 5);
  EXPECT_NEAR(end.q[0], t.points.back().positions[0], 1e-9);
}

}  // namespace
}  // namespace cell::sim
