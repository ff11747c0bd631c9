// The motion adapter's conversions of results (no planner): every core outcome, segment and
// violation fills its response field, and the motion metrics land on the registry.
#include <cctype>
#include <cstring>
#include <iterator>
#include <set>
#include <string>

#include "gmock/gmock.h"
#include "gtest/gtest.h"
#include "prometheus/text_serializer.h"
#include "services/motion/grpc/convert.h"
#include "services/motion/grpc/motion_metrics.h"

namespace cell::motion {
namespace {

namespace mpb = ::cell::motion::v1;
using ::testing::HasSubstr;

// --- Results --------------------------------------------------------------------------------

TEST(ResultsToProto, EveryOutcomeHasItsOwnEnumValueAndLabel) {
  const Outcome all[] = {Outcome::kSuccess,
                         Outcome::kNoIk,
                         Outcome::kStartInCollision,
                         Outcome::kGoalInCollision,
                         Outcome::kNoPath,
                         Outcome::kSingular,
                         Outcome::kCartesianCollision,
                         Outcome::kTimeout,
                         Outcome::kValidationFailed,
                         Outcome::kTimeParameterizationFailed};
  std::set<int> values;
  std::set<std::string> labels;
  for (Outcome o : all) {
    const mpb::PlanOutcome p = OutcomeToProto(o);
    EXPECT_NE(p, mpb::PLAN_OUTCOME_UNSPECIFIED);
    values.insert(p);
    labels.insert(OutcomeLabel(o));
    // The label is the enum name without its prefix, lower case.
    std::string name = mpb::PlanOutcome_Name(p).substr(std::strlen("PLAN_OUTCOME_"));
    for (char& c : name) c = static_cast<char>(std::tolower(c));
    EXPECT_EQ(name, OutcomeLabel(o));
  }
  EXPECT_EQ(values.size(), std::size(all));
  EXPECT_EQ(labels.size(), std::size(all));
}

Plan ExamplePlan() {
  Plan plan;
  plan.outcome = Outcome::kSuccess;
  plan.reason = "ok";
  Segment move;
  move.name = "move";
  move.kind = SegmentKind::kFree;
  move.joint_names = {"a", "b"};
  move.trajectory.t = {0, 0.5};
  move.trajectory.q = {Eigen::Vector2d(0, 0), Eigen::Vector2d(1, 1)};
  move.trajectory.qd = {Eigen::Vector2d(0, 0), Eigen::Vector2d(0, 0)};
  move.trajectory.qdd = {Eigen::Vector2d(0, 0), Eigen::Vector2d(0, 0)};
  move.duration_s = 0.5;
  move.lower_bound_s = 0.4;
  Segment grasp;
  grasp.name = "grasp";
  grasp.kind = SegmentKind::kGripper;
  grasp.gripper = {true, 0.01, 0.05, 40};
  plan.segments = {move, grasp};
  plan.min_clearance = 0.03;
  plan.min_manipulability = 0.02;
  plan.duration_s = 0.5;
  plan.lower_bound_s = 0.4;
  plan.planning_time_s = 0.004;
  return plan;
}

TEST(ResultsToProto, APlanFillsEveryField) {
  Plan plan = ExamplePlan();
  plan.contact.link = "arm_link_5";
  plan.contact.obstacle = "fence_post_3";
  plan.contact.penetration = 0.002;
  plan.failed_segment = "";
  mpb::MotionPlan out;
  PlanToProto(plan, &out);
  EXPECT_EQ(out.outcome(), mpb::PLAN_OUTCOME_SUCCESS);
  EXPECT_EQ(out.reason(), "ok");
  ASSERT_EQ(out.segments_size(), 2);
  EXPECT_EQ(out.segments(0).name(), "move");
  EXPECT_EQ(out.segments(0).kind(), mpb::SEGMENT_KIND_FREE);
  EXPECT_EQ(out.segments(0).trajectory().points_size(), 2);
  EXPECT_DOUBLE_EQ(out.segments(0).duration_s(), 0.5);
  EXPECT_DOUBLE_EQ(out.segments(0).duration_lower_bound_s(), 0.4);
  EXPECT_EQ(out.segments(1).kind(), mpb::SEGMENT_KIND_GRIPPER);
  EXPECT_TRUE(out.segments(1).gripper().close());
  EXPECT_DOUBLE_EQ(out.segments(1).gripper().force(), 40);
  EXPECT_EQ(out.segments(1).trajectory().points_size(), 0);
  EXPECT_EQ(out.contact().obstacle(), "fence_post_3");
  EXPECT_DOUBLE_EQ(out.contact().penetration(), 0.002);
  EXPECT_DOUBLE_EQ(out.min_clearance(), 0.03);
  EXPECT_DOUBLE_EQ(out.min_manipulability(), 0.02);
  EXPECT_DOUBLE_EQ(out.duration_s(), 0.5);
  EXPECT_DOUBLE_EQ(out.duration_lower_bound_s(), 0.4);
  EXPECT_DOUBLE_EQ(out.planning_time_s(), 0.004);
}

TEST(ResultsToProto, IkAndCheckResults) {
  ComputeIkResult ik;
  ik.joint_names = {"a", "b"};
  IkResultOut r;
  r.outcome = Outcome::kGoalInCollision;
  r.solutions.push_back({{0.1, 0.2}, 0.05, 0.3, 1e-5, 1e-4});
  r.contact.link = "palm";
  r.contact.obstacle = "bin";
  ik.results = {r};
  ik.compute_time_s = 0.001;
  mpb::ComputeIkResponse ik_out;
  ComputeIkResultToProto(ik, &ik_out);
  ASSERT_EQ(ik_out.results_size(), 1);
  EXPECT_EQ(ik_out.results(0).outcome(), mpb::PLAN_OUTCOME_GOAL_IN_COLLISION);
  EXPECT_EQ(ik_out.results(0).solutions(0).positions_size(), 2);
  EXPECT_DOUBLE_EQ(ik_out.results(0).solutions(0).manipulability(), 0.05);
  EXPECT_EQ(ik_out.results(0).contact().obstacle(), "bin");
  EXPECT_DOUBLE_EQ(ik_out.compute_time_s(), 0.001);

  CheckTrajectoryResult check;
  Violation v;
  v.kind = ViolationKind::kCollision;
  v.time_s = 0.7;
  v.contact.link = "arm_link_4";
  v.contact.obstacle = "fence_post_1";
  v.contact.penetration = 0.002;
  check.violations.push_back(v);
  Violation limit;
  limit.kind = ViolationKind::kVelocityLimit;
  limit.joint = "arm_joint_2";
  limit.value = 2.5;
  limit.limit = 2.0;
  check.violations.push_back(limit);
  check.min_clearance = -0.002;
  check.states_checked = 120;
  mpb::CheckTrajectoryResponse check_out;
  CheckTrajectoryResultToProto(check, &check_out);
  EXPECT_FALSE(check_out.valid());
  ASSERT_EQ(check_out.violations_size(), 2);
  EXPECT_EQ(check_out.violations(0).kind(), mpb::VIOLATION_KIND_COLLISION);
  EXPECT_DOUBLE_EQ(check_out.violations(0).contact().time_s(), 0.7);
  EXPECT_EQ(check_out.violations(1).kind(), mpb::VIOLATION_KIND_VELOCITY_LIMIT);
  EXPECT_EQ(check_out.violations(1).joint(), "arm_joint_2");
  EXPECT_DOUBLE_EQ(check_out.violations(1).limit(), 2.0);
  EXPECT_EQ(check_out.states_checked(), 120u);
}

// --- Metrics --------------------------------------------------------------------------------

TEST(MotionMetrics, RecordsTimesOutcomesDurationsAndRatios) {
  prometheus::Registry registry;
  MotionMetrics metrics(registry);
  metrics.RecordPlan(request_label::kPlanToJoints, ExamplePlan());
  Plan failed;
  failed.outcome = Outcome::kNoPath;
  metrics.RecordPlan(request_label::kPlanPick, failed);
  CheckTrajectoryResult check;
  check.valid = true;
  metrics.RecordCheck(check);
  const std::string text = prometheus::TextSerializer().Serialize(registry.Collect());
  EXPECT_THAT(text, HasSubstr("cell_motion_planning_seconds_count{request=\"plan_to_joints\"} 1"));
  EXPECT_THAT(text, HasSubstr("cell_motion_outcomes_total{outcome=\"success\",request=\"plan_to_"
                              "joints\"} 1"));
  EXPECT_THAT(text,
              HasSubstr("cell_motion_outcomes_total{outcome=\"no_path\",request=\"plan_pick\"} 1"));
  EXPECT_THAT(text, HasSubstr("cell_motion_outcomes_total{outcome=\"valid\",request=\"check_"
                              "trajectory\"} 1"));
  EXPECT_THAT(text, HasSubstr("cell_motion_trajectory_duration_seconds_sum{request=\"plan_to_"
                              "joints\"} 0.5"));
  EXPECT_THAT(text, HasSubstr("cell_motion_duration_over_lower_bound_sum{request=\"plan_to_"
                              "joints\"} 1.25"));
  // A failed plan has no duration.
  EXPECT_THAT(text, ::testing::Not(HasSubstr(
                        "cell_motion_trajectory_duration_seconds_count{request=\"plan_pick\"}")));
}

}  // namespace
}  // namespace cell::motion
