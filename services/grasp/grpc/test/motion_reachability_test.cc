// MotionReachability against the real motion service (in process, loopback): a reachable pose
// and one above it on the same IK branch in one ComputeIk call, an unreachable pose, the scene
// cloud as occupancy (colliding unless the query's label is ignored), UNAVAILABLE naming the
// address when nothing listens, DEADLINE_EXCEEDED without a call once the deadline passed.
#include "services/grasp/grpc/motion_reachability.h"

#include "services/grasp/grpc/test/grasp_service_fixture.h"

namespace cell::grasp::test {
namespace {

using Clock = std::chrono::system_clock;

class MotionReachabilityTest : public ::testing::Test {
 protected:
  void SetUp() override { ASSERT_TRUE(World::Get().error.empty()) << World::Get().error; }

  /// The TCP at the bin_view posture.
  Eigen::Isometry3d BinViewTcp() const {
    auto X = Models::Get().robot->ForwardKinematics(station_.q, "tcp");
    EXPECT_TRUE(X.ok()) << X.status();
    return X.value_or(Eigen::Isometry3d::Identity());
  }

  MotionReachability Bound(const cpb::PointCloud* cloud = nullptr,
                           std::vector<uint32_t> fallback = {},
                           Clock::time_point deadline = Clock::now() + std::chrono::minutes(2)) {
    MotionReachabilityOptions options;
    options.motion_address = World::Get().motion.server->address();
    return MotionReachability(*World::Get().motion_stub, options, start_, scene_, cloud,
                              std::move(fallback), deadline);
  }

  /// Points on a 5 mm grid filling a box of `size` centred at `p_T` in the TCP frame.
  cpb::PointCloud BoxAround(const Eigen::Isometry3d& X_B_T, const Eigen::Vector3d& p_T,
                            const Eigen::Vector3d& size, uint32_t label) const {
    SceneCloud cloud;
    for (double x = -size.x() / 2; x <= size.x() / 2; x += 0.005) {
      for (double y = -size.y() / 2; y <= size.y() / 2; y += 0.005) {
        for (double z = -size.z() / 2; z <= size.z() / 2; z += 0.005) {
          cloud.points.push_back((X_B_T * (p_T + Eigen::Vector3d(x, y, z))).cast<float>());
          cloud.labels.push_back(label);
        }
      }
    }
    cpb::PointCloud out;
    SceneCloudToProto(cloud, &out);
    return out;
  }

  const BinStation station_ = BinStation::Get();
  const cpb::JointState start_ = station_.Start();
  const mpb::PlanningScene scene_ = station_.Scene();
};

TEST_F(MotionReachabilityTest, APoseAndOneAboveItAreReachedOnOneBranchInOneCall) {
  const Eigen::Isometry3d X = BinViewTcp();
  const Eigen::Isometry3d above = Eigen::Translation3d(0, 0, 0.05) * X;
  MotionReachability reach = Bound();
  auto answers = reach.Solve({{X, -1}, {above, 0}});
  ASSERT_TRUE(answers.ok()) << answers.status();
  ASSERT_EQ(answers->size(), 2u);
  EXPECT_EQ(reach.calls(), 1);
  const auto& arm = Models::Get().robot->groups().at("arm");
  for (const Reachability::Answer& a : *answers) {
    EXPECT_TRUE(a.reachable);
    EXPECT_FALSE(a.in_collision);
    EXPECT_EQ(a.positions.size(), arm.size());
    EXPECT_GT(a.manipulability, 0);
  }
  // The start is a solution of its own TCP pose: the nearest one is (almost) the seed.
  const auto& names = Models::Get().robot->actuated_joints();
  double worst = 0, step = 0;
  for (size_t j = 0; j < arm.size(); ++j) {
    const int i = static_cast<int>(std::find(names.begin(), names.end(), arm[j]) - names.begin());
    worst = std::max(worst, std::abs((*answers)[0].positions[j] - station_.q[i]));
    step += std::pow((*answers)[1].positions[j] - (*answers)[0].positions[j], 2);
  }
  EXPECT_LT(worst, 1e-2);
  EXPECT_LT(std::sqrt(step), MotionReachabilityOptions().max_branch_distance);
}

TEST_F(MotionReachabilityTest, APoseOutOfReachIsNotReachableAndNotInCollision) {
  const Eigen::Isometry3d far = Eigen::Translation3d(3.0, 0, 0) * BinViewTcp();
  MotionReachability reach = Bound();
  auto answers = reach.Solve({{BinViewTcp(), -1}, {far, -1}});
  ASSERT_TRUE(answers.ok()) << answers.status();
  EXPECT_TRUE((*answers)[0].reachable);
  EXPECT_FALSE((*answers)[1].reachable);
  EXPECT_FALSE((*answers)[1].in_collision);
  EXPECT_TRUE((*answers)[1].positions.empty());
}

TEST_F(MotionReachabilityTest, TheSceneCloudCollidesUnlessItsLabelIsTheTarget) {
  const Eigen::Isometry3d X = BinViewTcp();
  // A block of points where the palm is (behind the fingers, 0.1 m up the approach axis).
  const cpb::PointCloud cloud = BoxAround(X, {0, 0, -0.1}, {0.03, 0.03, 0.03}, 9);
  {
    MotionReachability reach = Bound(&cloud);
    auto answers = reach.Solve({{X, -1}});
    ASSERT_TRUE(answers.ok()) << answers.status();
    EXPECT_FALSE((*answers)[0].reachable);
    EXPECT_TRUE((*answers)[0].in_collision);
  }
  {
    MotionReachability reach = Bound(&cloud);
    Reachability::Query q{X, -1};
    q.cloud_label = 9;  // the part being grasped: its points are ignored
    auto answers = reach.Solve({q});
    ASSERT_TRUE(answers.ok()) << answers.status();
    EXPECT_TRUE((*answers)[0].reachable);
  }
  {
    // Without labels on the queries, the request's targets are ignored.
    MotionReachability reach = Bound(&cloud, {9});
    auto answers = reach.Solve({{X, -1}});
    ASSERT_TRUE(answers.ok()) << answers.status();
    EXPECT_TRUE((*answers)[0].reachable);
  }
}

TEST_F(MotionReachabilityTest, NothingListeningIsUnavailableNamingTheAddress) {
  auto stub = mpb::MotionPlanner::NewStub(common::MakeChannel("127.0.0.1:1"));
  MotionReachabilityOptions options;
  options.motion_address = "127.0.0.1:1";
  MotionReachability reach(*stub, options, start_, scene_, nullptr, {},
                           Clock::now() + std::chrono::seconds(30));
  auto answers = reach.Solve({{BinViewTcp(), -1}});
  ASSERT_FALSE(answers.ok());
  EXPECT_EQ(answers.status().code(), absl::StatusCode::kUnavailable) << answers.status();
  EXPECT_THAT(std::string(answers.status().message()), HasSubstr("127.0.0.1:1"));
}

TEST_F(MotionReachabilityTest, APassedDeadlineMakesNoCall) {
  MotionReachability reach = Bound(nullptr, {}, Clock::now() - std::chrono::seconds(1));
  auto answers = reach.Solve({{BinViewTcp(), -1}});
  ASSERT_FALSE(answers.ok());
  EXPECT_EQ(answers.status().code(), absl::StatusCode::kDeadlineExceeded) << answers.status();
  EXPECT_EQ(reach.calls(), 0);
}

TEST_F(MotionReachabilityTest, AQuerySeededFromALaterOneIsRefused) {
  MotionReachability reach = Bound();
  auto answers = reach.Solve({{BinViewTcp(), 0}});
  ASSERT_FALSE(answers.ok());
  EXPECT_EQ(answers.status().code(), absl::StatusCode::kInternal);
  EXPECT_EQ(reach.calls(), 0);
}

TEST_F(MotionReachabilityTest, MotionsOwnErrorsComeBackNamed) {
  cpb::JointState bad = start_;
  bad.add_names("no_such_joint");
  bad.add_positions(0);
  MotionReachabilityOptions options;
  options.motion_address = World::Get().motion.server->address();
  MotionReachability reach(*World::Get().motion_stub, options, bad, scene_, nullptr, {},
                           Clock::now() + std::chrono::minutes(1));
  auto answers = reach.Solve({{BinViewTcp(), -1}});
  ASSERT_FALSE(answers.ok());
  EXPECT_EQ(answers.status().code(), absl::StatusCode::kInvalidArgument) << answers.status();
  EXPECT_THAT(std::string(answers.status().message()), HasSubstr("motion service: "));
  EXPECT_THAT(std::string(answers.status().message()), HasSubstr("no_such_joint"));
}

}  // namespace
}  // namespace cell::grasp::test
