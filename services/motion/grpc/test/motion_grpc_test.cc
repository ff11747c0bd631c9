// The motion service through a real loopback server with the humanoid and the cell of the
// repo: home -> bin_view plans, starts at the start state, ends at the goal and checks valid;
// PlanToPose and PlanCartesian reach their TCP poses; IK of FK(home) finds home; a refused
// request changes nothing; the metrics land on the registry. The budget for timeout_s 0 and
// loading: without a server.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

#include "google/protobuf/util/json_util.h"

#include "services/motion/grpc/test/motion_service_fixture.h"

namespace cell::motion::test {
namespace {

// --- Success --------------------------------------------------------------------------------

TEST_F(MotionServiceTest, PlanToJointsHomeToBinViewStartsAtTheStartEndsAtTheGoalAndChecksValid) {
  auto response = Call(stub(), &mpb::MotionPlanner::Stub::PlanToJoints, HomeToBinView(), Long());
  ASSERT_TRUE(response.ok()) << response.status();
  const mpb::MotionPlan& plan = response->plan();
  ASSERT_EQ(plan.outcome(), mpb::PLAN_OUTCOME_SUCCESS) << plan.reason();
  ASSERT_EQ(plan.segments_size(), 1);
  const mpb::Segment& move = plan.segments(0);
  EXPECT_EQ(move.name(), "move");
  EXPECT_EQ(move.kind(), mpb::SEGMENT_KIND_FREE);
  const cpb::JointTrajectory& t = move.trajectory();
  EXPECT_THAT(std::vector<std::string>(t.joint_names().begin(), t.joint_names().end()),
              ::testing::UnorderedElementsAreArray(world->arm));
  ASSERT_GE(t.points_size(), 2);
  for (const cpb::JointTrajectoryPoint& p : t.points()) {
    ASSERT_EQ(p.positions_size(), t.joint_names_size());
    ASSERT_EQ(p.velocities_size(), t.joint_names_size());
    ASSERT_EQ(p.accelerations_size(), t.joint_names_size());
  }
  EXPECT_EQ(t.points(0).time_from_start_s(), 0.0);
  EXPECT_LT(MaxError(t.points(0).positions(), t.joint_names(), robot(), Named("home")), 1e-9);
  EXPECT_LT(MaxError(t.points(t.points_size() - 1).positions(), t.joint_names(), robot(),
                     Named("bin_view")),
            1e-6);
  for (double v : t.points(0).velocities()) EXPECT_NEAR(v, 0, 1e-9);
  for (double v : t.points(t.points_size() - 1).velocities()) EXPECT_NEAR(v, 0, 1e-9);
  const double end = t.points(t.points_size() - 1).time_from_start_s();
  EXPECT_NEAR(move.duration_s(), end, 1e-9);
  EXPECT_NEAR(plan.duration_s(), end, 1e-9);
  EXPECT_GT(plan.duration_lower_bound_s(), 0);
  EXPECT_LE(plan.duration_lower_bound_s(), plan.duration_s() + 1e-9);
  EXPECT_NEAR(move.duration_lower_bound_s(), plan.duration_lower_bound_s(), 1e-9);
  EXPECT_GT(plan.planning_time_s(), 0);
  EXPECT_GT(plan.min_clearance(), 0);
  EXPECT_EQ(plan.failed_segment(), "");

  // The plan is valid for CheckTrajectory, with the finger held where the start had it.
  mpb::CheckTrajectoryRequest check;
  *check.mutable_trajectory() = t;
  const Eigen::VectorXd home = Named("home");
  const auto& all = robot().actuated_joints();
  for (size_t i = 0; i < all.size(); ++i) {
    if (std::find(t.joint_names().begin(), t.joint_names().end(), all[i]) !=
        t.joint_names().end()) {
      continue;
    }
    check.mutable_fixed_joints()->add_names(all[i]);
    check.mutable_fixed_joints()->add_positions(home[static_cast<int>(i)]);
  }
  *check.mutable_scene() = BinScene();
  check.set_check_dynamics_limits(true);
  auto checked = Call(stub(), &mpb::MotionPlanner::Stub::CheckTrajectory, check, Long());
  ASSERT_TRUE(checked.ok()) << checked.status();
  EXPECT_TRUE(checked->valid()) << checked->ShortDebugString().substr(0, 600);
  EXPECT_EQ(checked->violations_size(), 0);
  EXPECT_GT(checked->states_checked(), 1u);
  EXPECT_GT(checked->min_clearance(), 0);

  // Metrics of both calls are on the registry.
  const std::string text = Scrape();
  EXPECT_THAT(text, HasSubstr("cell_motion_outcomes_total{outcome=\"success\",request=\"plan_to_"
                              "joints\"}"));
  EXPECT_THAT(text, HasSubstr("cell_motion_planning_seconds_count{request=\"plan_to_joints\"}"));
  EXPECT_THAT(text, HasSubstr("cell_motion_trajectory_duration_seconds_count{request=\"plan_to_"
                              "joints\"}"));
  EXPECT_THAT(text, HasSubstr("cell_motion_duration_over_lower_bound_count{request=\"plan_to_"
                              "joints\"}"));
  EXPECT_THAT(text, HasSubstr("cell_motion_outcomes_total{outcome=\"valid\",request=\"check_"
                              "trajectory\"}"));
}

TEST_F(MotionServiceTest, ComputeIkOfTheHomeTcpPoseFindsHome) {
  const Eigen::VectorXd home = Named("home");
  auto X_base_tcp = robot().ForwardKinematics(home, "tcp");
  ASSERT_TRUE(X_base_tcp.ok()) << X_base_tcp.status();
  mpb::ComputeIkRequest r;
  r.set_group("arm");
  *r.mutable_seed() = FullState(home);
  ToProto(*X_base_tcp, r.add_targets()->mutable_x_base_tip());
  *r.mutable_scene() = BinScene();
  auto response = Call(stub(), &mpb::MotionPlanner::Stub::ComputeIk, r, Long());
  ASSERT_TRUE(response.ok()) << response.status();
  ASSERT_EQ(response->results_size(), 1);
  const mpb::IkResult& result = response->results(0);
  ASSERT_EQ(result.outcome(), mpb::PLAN_OUTCOME_SUCCESS);
  ASSERT_GE(result.solutions_size(), 1);
  const mpb::IkSolution& s = result.solutions(0);
  ASSERT_EQ(s.positions_size(), response->joint_names_size());
  EXPECT_LT(s.distance_from_seed(), 1e-3);
  EXPECT_LE(s.position_error(), 1e-4);
  EXPECT_LE(s.rotation_error(), 1e-3);
  EXPECT_GT(s.manipulability(), 0);
  // The solution reaches the target by the robot model's own FK.
  Eigen::VectorXd q = home;
  const auto& all = robot().actuated_joints();
  for (int j = 0; j < response->joint_names_size(); ++j) {
    const auto it = std::find(all.begin(), all.end(), response->joint_names(j));
    ASSERT_NE(it, all.end()) << response->joint_names(j);
    q[static_cast<int>(it - all.begin())] = s.positions(j);
  }
  EXPECT_LT((q - home).norm(), 1e-3);
  auto X = robot().ForwardKinematics(q, "tcp");
  ASSERT_TRUE(X.ok());
  EXPECT_LT((X->translation() - X_base_tcp->translation()).norm(), 1e-4);
  EXPECT_THAT(Scrape(), HasSubstr("cell_motion_outcomes_total{outcome=\"success\",request=\""
                                  "compute_ik\"}"));
}

// A target's own seed: the same pose asked twice, once from the request's seed (home) and once
// seeded 0.3 rad away on every arm joint; each answer is sorted by distance from its own seed.
// Bad seeds (wrong count, NaN, outside a joint limit) are refused naming the field.
TEST_F(MotionServiceTest, ComputeIkTargetsCarryTheirOwnSeeds) {
  const Eigen::VectorXd home = Named("home");
  auto X_base_tcp = robot().ForwardKinematics(home, "tcp");
  ASSERT_TRUE(X_base_tcp.ok()) << X_base_tcp.status();
  mpb::ComputeIkRequest r;
  r.set_group("arm");
  *r.mutable_seed() = FullState(home);
  ToProto(*X_base_tcp, r.add_targets()->mutable_x_base_tip());
  mpb::IkTarget* seeded = r.add_targets();
  ToProto(*X_base_tcp, seeded->mutable_x_base_tip());
  auto first = Call(stub(), &mpb::MotionPlanner::Stub::ComputeIk, r, Long());
  ASSERT_TRUE(first.ok()) << first.status();
  const auto& all = robot().actuated_joints();
  std::vector<double> seed;
  for (const std::string& name : first->joint_names()) {
    const int j = static_cast<int>(std::find(all.begin(), all.end(), name) - all.begin());
    seed.push_back(home[j] + (home[j] + 0.3 < robot().FindJoint(name)->limits.upper ? 0.3 : -0.3));
  }
  for (double v : seed) seeded->add_seed_positions(v);
  auto response = Call(stub(), &mpb::MotionPlanner::Stub::ComputeIk, r, Long());
  ASSERT_TRUE(response.ok()) << response.status();
  ASSERT_EQ(response->results_size(), 2);
  for (int t = 0; t < 2; ++t) {
    ASSERT_EQ(response->results(t).outcome(), mpb::PLAN_OUTCOME_SUCCESS) << t;
    ASSERT_GE(response->results(t).solutions_size(), 1) << t;
  }
  const mpb::IkSolution& from_seed = response->results(1).solutions(0);
  double d = 0;
  for (int j = 0; j < from_seed.positions_size(); ++j) {
    d += std::pow(from_seed.positions(j) - seed[static_cast<size_t>(j)], 2);
  }
  EXPECT_NEAR(from_seed.distance_from_seed(), std::sqrt(d), 1e-6);
  EXPECT_LT(response->results(0).solutions(0).distance_from_seed(), 1e-3);

  mpb::ComputeIkRequest short_seed = r;
  short_seed.mutable_targets(1)->mutable_seed_positions()->RemoveLast();
  auto refused = Call(stub(), &mpb::MotionPlanner::Stub::ComputeIk, short_seed, Long());
  EXPECT_EQ(refused.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_THAT(std::string(refused.status().message()), HasSubstr("targets[1].seed_positions"));
  mpb::ComputeIkRequest nan_seed = r;
  nan_seed.mutable_targets(1)->set_seed_positions(2, std::nan(""));
  refused = Call(stub(), &mpb::MotionPlanner::Stub::ComputeIk, nan_seed, Long());
  EXPECT_EQ(refused.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_THAT(std::string(refused.status().message()), HasSubstr("targets[1].seed_positions[2]"));
  mpb::ComputeIkRequest outside = r;
  outside.mutable_targets(1)->set_seed_positions(0, 50.0);
  refused = Call(stub(), &mpb::MotionPlanner::Stub::ComputeIk, outside, Long());
  EXPECT_EQ(refused.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_THAT(std::string(refused.status().message()), HasSubstr("targets[1].seed_positions[0]"));
}

// A target's own jaw opening: points where the left finger's box is with the jaws open at
// home (90 mm) block the home pose at the seed's opening and at an explicit 90 mm, not with the
// jaws at 20 mm; a negative opening is refused naming the field.
TEST_F(MotionServiceTest, ComputeIkTargetsCheckTheirOwnJawOpening) {
  const Eigen::VectorXd home = Named("home");
  auto X_base_tcp = robot().ForwardKinematics(home, "tcp");
  auto X_base_finger = robot().ForwardKinematics(home, "finger_left_link");
  ASSERT_TRUE(X_base_tcp.ok() && X_base_finger.ok());
  const Eigen::Vector3d centre = *X_base_finger * Eigen::Vector3d(0, 0.006, 0.035);
  std::string xyz;
  int n = 0;
  for (double dx = -0.003; dx <= 0.0031; dx += 0.003) {
    for (double dy = -0.003; dy <= 0.0031; dy += 0.003) {
      for (double dz = -0.003; dz <= 0.0031; dz += 0.003) {
        const Eigen::Vector3f p = (centre + Eigen::Vector3d(dx, dy, dz)).cast<float>();
        xyz.append(reinterpret_cast<const char*>(p.data()), 3 * sizeof(float));
        ++n;
      }
    }
  }
  mpb::ComputeIkRequest r;
  r.set_group("arm");
  *r.mutable_seed() = FullState(home);
  *r.mutable_scene() = BinScene();
  common::v1::PointCloud* cloud = r.mutable_scene()->mutable_occupancy()->mutable_cloud();
  cloud->set_frame("base");
  cloud->set_num_points(static_cast<uint32_t>(n));
  cloud->set_xyz(xyz);
  for (const double width : {0.0, 0.09, 0.02}) {
    mpb::IkTarget* t = r.add_targets();
    ToProto(*X_base_tcp, t->mutable_x_base_tip());
    t->set_gripper_width(width);
  }
  auto response = Call(stub(), &mpb::MotionPlanner::Stub::ComputeIk, r, Long());
  ASSERT_TRUE(response.ok()) << response.status();
  ASSERT_EQ(response->results_size(), 3);
  EXPECT_EQ(response->results(0).outcome(), mpb::PLAN_OUTCOME_GOAL_IN_COLLISION);
  EXPECT_EQ(response->results(1).outcome(), mpb::PLAN_OUTCOME_GOAL_IN_COLLISION);
  ASSERT_EQ(response->results(2).outcome(), mpb::PLAN_OUTCOME_SUCCESS);
  EXPECT_LT(response->results(2).solutions(0).distance_from_seed(), 1e-3);

  mpb::ComputeIkRequest negative = r;
  negative.mutable_targets(1)->set_gripper_width(-0.01);
  auto refused = Call(stub(), &mpb::MotionPlanner::Stub::ComputeIk, negative, Long());
  EXPECT_EQ(refused.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_THAT(std::string(refused.status().message()), HasSubstr("targets[1].gripper_width"));
}

// The planner reuses a scene it built for a request with the same scene (the grasp planner's
// reachability calls): the same IK asked with a free scene, with points around the gripper,
// with those points' label ignored, and free again, answers each scene as itself.
TEST_F(MotionServiceTest, ComputeIkAnswersEachSceneAsItselfWhenScenesRepeat) {
  const Eigen::VectorXd home = Named("home");
  auto X_base_tcp = robot().ForwardKinematics(home, "tcp");
  ASSERT_TRUE(X_base_tcp.ok()) << X_base_tcp.status();
  mpb::ComputeIkRequest free_scene;
  free_scene.set_group("arm");
  *free_scene.mutable_seed() = FullState(home);
  ToProto(*X_base_tcp, free_scene.add_targets()->mutable_x_base_tip());
  *free_scene.mutable_scene() = BinScene();
  mpb::ComputeIkRequest blocked = free_scene;
  std::string xyz, labels;
  int n = 0;
  for (double dx = -0.07; dx <= 0.07; dx += 0.01) {
    for (double dy = -0.07; dy <= 0.07; dy += 0.01) {
      for (double dz = -0.07; dz <= 0.07; dz += 0.01) {
        const Eigen::Vector3f p =
            (X_base_tcp->translation() + Eigen::Vector3d(dx, dy, dz)).cast<float>();
        xyz.append(reinterpret_cast<const char*>(p.data()), 3 * sizeof(float));
        const uint32_t label = 7;
        labels.append(reinterpret_cast<const char*>(&label), sizeof label);
        ++n;
      }
    }
  }
  common::v1::PointCloud* cloud = blocked.mutable_scene()->mutable_occupancy()->mutable_cloud();
  cloud->set_frame("base");
  cloud->set_num_points(static_cast<uint32_t>(n));
  cloud->set_xyz(xyz);
  cloud->set_labels(labels);
  mpb::ComputeIkRequest ignored = blocked;
  ignored.mutable_scene()->mutable_occupancy()->add_ignore_labels(7);
  const std::vector<std::pair<const mpb::ComputeIkRequest*, mpb::PlanOutcome>> sequence = {
      {&free_scene, mpb::PLAN_OUTCOME_SUCCESS},
      {&blocked, mpb::PLAN_OUTCOME_GOAL_IN_COLLISION},
      {&ignored, mpb::PLAN_OUTCOME_SUCCESS},
      {&blocked, mpb::PLAN_OUTCOME_GOAL_IN_COLLISION},
      {&free_scene, mpb::PLAN_OUTCOME_SUCCESS}};
  for (size_t i = 0; i < sequence.size(); ++i) {
    auto response = Call(stub(), &mpb::MotionPlanner::Stub::ComputeIk, *sequence[i].first, Long());
    ASSERT_TRUE(response.ok()) << i << ": " << response.status();
    ASSERT_EQ(response->results_size(), 1);
    EXPECT_EQ(response->results(0).outcome(), sequence[i].second) << "request " << i;
  }
}

TEST_F(MotionServiceTest, PlanToPoseAndPlanCartesianReachTheirTcpPoses) {
  // 5 cm above the tcp at home, then straight back down.
  auto X_home = robot().ForwardKinematics(Named("home"), "tcp");
  ASSERT_TRUE(X_home.ok()) << X_home.status();
  Eigen::Isometry3d X_up = *X_home;
  X_up.translation().z() += 0.05;
  mpb::PlanToPoseRequest pose;
  pose.set_group("arm");
  *pose.mutable_start() = FullState(Named("home"));
  ToProto(X_up, pose.mutable_x_base_tip());
  *pose.mutable_scene() = BinScene();
  pose.mutable_options()->set_timeout_s(20);
  auto to_pose = Call(stub(), &mpb::MotionPlanner::Stub::PlanToPose, pose, Long());
  ASSERT_TRUE(to_pose.ok()) << to_pose.status();
  ASSERT_EQ(to_pose->plan().outcome(), mpb::PLAN_OUTCOME_SUCCESS) << to_pose->plan().reason();
  ASSERT_EQ(to_pose->plan().segments_size(), 1);
  const cpb::JointTrajectory& t = to_pose->plan().segments(0).trajectory();
  ASSERT_GE(t.points_size(), 2);
  Eigen::VectorXd q_up = Named("home");
  const auto& all = robot().actuated_joints();
  for (int j = 0; j < t.joint_names_size(); ++j) {
    const auto it = std::find(all.begin(), all.end(), t.joint_names(j));
    ASSERT_NE(it, all.end());
    q_up[static_cast<int>(it - all.begin())] = t.points(t.points_size() - 1).positions(j);
  }
  auto X_end = robot().ForwardKinematics(q_up, "tcp");
  ASSERT_TRUE(X_end.ok());
  EXPECT_LT((X_end->translation() - X_up.translation()).norm(), 1e-3);

  mpb::PlanCartesianRequest cartesian;
  cartesian.set_group("arm");
  *cartesian.mutable_start() = FullState(q_up);
  ToProto(*X_home, cartesian.add_waypoints());
  *cartesian.mutable_scene() = BinScene();
  cartesian.mutable_options()->set_timeout_s(20);
  auto line = Call(stub(), &mpb::MotionPlanner::Stub::PlanCartesian, cartesian, Long());
  ASSERT_TRUE(line.ok()) << line.status();
  ASSERT_EQ(line->plan().outcome(), mpb::PLAN_OUTCOME_SUCCESS) << line->plan().reason();
  EXPECT_DOUBLE_EQ(line->fraction(), 1.0);
  ASSERT_EQ(line->plan().segments_size(), 1);
  EXPECT_EQ(line->plan().segments(0).kind(), mpb::SEGMENT_KIND_CARTESIAN);
  EXPECT_GT(line->plan().min_manipulability(), 0);
}

TEST_F(MotionServiceTest, ARefusedRequestChangesNothing) {
  auto first = Call(stub(), &mpb::MotionPlanner::Stub::PlanToJoints, HomeToBinView(), Long());
  ASSERT_TRUE(first.ok()) << first.status();
  mpb::PlanToJointsRequest bad = HomeToBinView();
  bad.mutable_scene()->mutable_x_world_base()->mutable_rotation()->set_w(2);
  ExpectInvalidPlan(bad, {"scene.x_world_base.rotation"});
  auto second = Call(stub(), &mpb::MotionPlanner::Stub::PlanToJoints, HomeToBinView(), Long());
  ASSERT_TRUE(second.ok()) << second.status();
  // Same seed, same plan: nothing of the refused request stayed behind.
  first->mutable_plan()->clear_planning_time_s();
  second->mutable_plan()->clear_planning_time_s();
  EXPECT_EQ(first->plan().SerializeAsString(), second->plan().SerializeAsString());
}

// --- Deadlines and loading ------------------------------------------------------------------

TEST(PlanningBudget, ZeroMeansTheConfiguredBudgetCutBeforeTheDeadline) {
  const Clock::time_point now = Clock::now();
  auto budget = internal::PlanningBudget(0, 1e9, Clock::time_point::max(), now);
  ASSERT_TRUE(budget.ok());
  EXPECT_EQ(*budget, 0);  // no deadline: the configured budget
  budget = internal::PlanningBudget(0, 1e9, now + std::chrono::seconds(2), now);
  ASSERT_TRUE(budget.ok());
  EXPECT_NEAR(*budget, 1.8, 1e-6);  // 10 % margin
  budget = internal::PlanningBudget(0, 1e9, now + std::chrono::seconds(60), now);
  ASSERT_TRUE(budget.ok());
  EXPECT_NEAR(*budget, 59.5, 1e-6);  // margin at most 0.5 s
  budget = internal::PlanningBudget(0, 1e9, now + std::chrono::milliseconds(10), now);
  ASSERT_TRUE(budget.ok());
  EXPECT_NEAR(*budget, 1e-3, 1e-9);  // never 0, which would mean "configured"
  budget = internal::PlanningBudget(3, 1e9, now + std::chrono::seconds(2), now);
  ASSERT_TRUE(budget.ok());
  EXPECT_EQ(*budget, 3);  // the request's own budget; the deadline stops it through `stop`
  budget = internal::PlanningBudget(0, 1e9, now - std::chrono::milliseconds(1), now);
  EXPECT_EQ(budget.status().code(), absl::StatusCode::kDeadlineExceeded);
  budget = internal::PlanningBudget(0, 2.0, now + std::chrono::seconds(60), now);
  ASSERT_TRUE(budget.ok());
  EXPECT_NEAR(*budget, 2.0, 1e-9);  // the configured budget when the deadline is far
}

TEST(MotionServiceLoading, EveryRpcIsUnavailableUntilThePlannerIsAttached) {
  prometheus::Registry registry;
  MotionService service(registry);
  grpc::ServerContext context;
  mpb::PlanToJointsResponse response;
  mpb::PlanToJointsRequest request;
  EXPECT_EQ(service.PlanToJoints(&context, &request, &response).error_code(),
            grpc::StatusCode::UNAVAILABLE);
  const mpb::ComputeIkRequest ik_request;
  mpb::ComputeIkResponse ik;
  EXPECT_EQ(service.ComputeIk(&context, &ik_request, &ik).error_code(),
            grpc::StatusCode::UNAVAILABLE);
}

}  // namespace
}  // namespace cell::motion::test

namespace cell::motion::test {
namespace {

// The README's grpcurl example of PlanToJoints, parsed from README.md as grpcurl would (protobuf
// JSON), plans successfully: the documentation matches the API.
TEST_F(MotionServiceTest, ReadmePlanToJointsExampleWorks) {
  const char* root = std::getenv("CELL_SOURCE_DIR");
  std::ifstream in(std::string(root != nullptr ? root : ".") + "/README.md");
  ASSERT_TRUE(in.good()) << "README.md not found";
  const std::string readme((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  const std::string marker = "cell.motion.v1.MotionPlanner/PlanToJoints";
  const size_t call = readme.find(marker);
  ASSERT_NE(call, std::string::npos) << "the README has no PlanToJoints example";
  const size_t begin = readme.rfind("-d '", call);
  ASSERT_NE(begin, std::string::npos);
  const size_t end = readme.find('\'', begin + 4);
  ASSERT_LT(end, call);
  mpb::PlanToJointsRequest request;
  const auto parsed = google::protobuf::util::JsonStringToMessage(
      readme.substr(begin + 4, end - begin - 4), &request);
  ASSERT_TRUE(parsed.ok()) << parsed.ToString();
  auto response = Call(stub(), &mpb::MotionPlanner::Stub::PlanToJoints, request, Long());
  ASSERT_TRUE(response.ok()) << response.status();
  EXPECT_EQ(response->plan().outcome(), mpb::PLAN_OUTCOME_SUCCESS) << response->plan().reason();
  EXPECT_GT(response->plan().duration_s(), response->plan().duration_lower_bound_s());
}

}  // namespace
}  // namespace cell::motion::test
