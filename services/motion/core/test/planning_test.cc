// The motion planner core on the humanoid in the cell: free-space plans that start and end
// where asked and pass their own exact validation and the dynamics limits; a trajectory that
// clips a fence post by 2 mm between two free states is rejected; a Cartesian line into the
// arm's stretched singularity is refused with SINGULAR; pick and place as named segments;
// malformed requests name their field.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <string>

#include "services/common/model/robot_model.h"
#include "services/motion/core/motion_planner.h"

namespace cell::motion {
namespace {

std::string Root() {
  const char* r = std::getenv("CELL_SOURCE_DIR");
  return r != nullptr ? r : ".";
}

class PlanningTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    MotionPlannerConfig config;
    config.urdf_path = Root() + "/sim/assets/robot/humanoid.urdf";
    config.limits_path = Root() + "/sim/assets/robot/limits.yaml";
    config.cell_path = Root() + "/sim/assets/cell/cell.yaml";
    config.parts_path = Root() + "/sim/assets/parts";
    auto planner = MotionPlanner::Create(config);
    ASSERT_TRUE(planner.ok()) << planner.status();
    planner_ = planner->release();
  }
  static void TearDownTestSuite() { delete planner_; }

  static JointStateIn Named(const std::string& pose, bool arm_only = true) {
    // Named poses of limits.yaml, over the arm group (waist + 7 joints) or every joint.
    static const std::map<std::string, std::vector<double>> kPoses = {
        {"home", {0.0, 0.0, 0.12, 0.0, 0.25, 0.0, 0.0, 0.0, 0.045}},
        {"safe", {0.0, -0.7, 0.3, 0.0, 2.3, 0.0, -1.6, 1.57, 0.02}},
        {"bin_view", {-0.002, 2.620, 0.267, 2.215, 1.397, 0.566, 1.600, 2.348, 0.045}}};
    const std::vector<std::string> names = {"waist_yaw",   "arm_joint_1", "arm_joint_2",
                                            "arm_joint_3", "arm_joint_4", "arm_joint_5",
                                            "arm_joint_6", "arm_joint_7", "finger_left"};
    JointStateIn s;
    const auto& v = kPoses.at(pose);
    for (size_t i = 0; i < names.size(); ++i) {
      if (arm_only && names[i] == "finger_left") continue;
      s.name.push_back(names[i]);
      s.position.push_back(v[i]);
    }
    return s;
  }

  static SceneIn BinStation() {
    SceneIn scene;
    Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
    X.translation() = Eigen::Vector3d(1.6, 1.3, 0.0);
    scene.X_world_base = X;
    return scene;
  }

  static TrajectoryIn ToTrajectoryIn(const Segment& s) {
    TrajectoryIn t;
    t.joint_names = s.joint_names;
    for (size_t i = 0; i < s.trajectory.t.size(); ++i) {
      t.time_from_start.push_back(s.trajectory.t[i]);
      const auto& q = s.trajectory.q[i];
      const auto& v = s.trajectory.qd[i];
      const auto& a = s.trajectory.qdd[i];
      t.positions.emplace_back(q.data(), q.data() + q.size());
      t.velocities.emplace_back(v.data(), v.data() + v.size());
      t.accelerations.emplace_back(a.data(), a.data() + a.size());
    }
    return t;
  }

  static MotionPlanner* planner_;
};
MotionPlanner* PlanningTest::planner_ = nullptr;

TEST_F(PlanningTest, PlanToJointsStartsAndEndsWhereAskedAndValidates) {
  PlanToJointsRequest request;
  request.group = "arm";
  request.start = Named("home", false);
  request.goal = Named("bin_view");
  request.scene = BinStation();
  auto plan = planner_->PlanToJoints(request);
  ASSERT_TRUE(plan.ok()) << plan.status();
  ASSERT_EQ(plan->outcome, Outcome::kSuccess) << plan->reason;
  ASSERT_EQ(plan->segments.size(), 1u);
  const Segment& s = plan->segments[0];
  EXPECT_EQ(s.name, "move");
  ASSERT_FALSE(s.trajectory.q.empty());
  for (size_t j = 0; j < s.joint_names.size(); ++j) {
    EXPECT_NEAR(s.trajectory.q.front()[j], request.start.position[j], 1e-9) << s.joint_names[j];
    EXPECT_NEAR(s.trajectory.q.back()[j], request.goal.position[j], 1e-9) << s.joint_names[j];
  }
  EXPECT_GE(s.duration_s, s.lower_bound_s - 1e-9);
  EXPECT_GT(s.lower_bound_s, 0.0);

  CheckTrajectoryRequest check;
  check.trajectory = ToTrajectoryIn(s);
  check.fixed_joints.name = {"finger_left"};
  check.fixed_joints.position = {0.045};
  check.scene = BinStation();
  check.check_dynamics_limits = true;
  auto result = planner_->CheckTrajectory(check);
  ASSERT_TRUE(result.ok()) << result.status();
  EXPECT_TRUE(result->valid) << result->violations.size() << " violations, first at "
                             << (result->violations.empty() ? 0 : result->violations[0].time_s);
  EXPECT_GT(result->states_checked, 10u);
}

// A measured start a little past a joint limit (a motion that ended on the limit settles a few
// mrad beyond it) is taken as on the limit, as MoveIt's start_state_max_bounds_error; further
// out it is refused naming the joint.
TEST_F(PlanningTest, AStartJustPastAJointLimitIsTakenAsOnIt) {
  PlanToJointsRequest request;
  request.group = "arm";
  request.start = Named("home", false);
  request.goal = Named("bin_view");
  request.scene = BinStation();
  const auto it = std::find(request.start.name.begin(), request.start.name.end(), "arm_joint_4");
  ASSERT_NE(it, request.start.name.end());
  const size_t j4 = static_cast<size_t>(it - request.start.name.begin());
  request.start.position[j4] = -0.004;  // arm_joint_4's limits are [0, 2.4]
  auto plan = planner_->PlanToJoints(request);
  ASSERT_TRUE(plan.ok()) << plan.status();
  ASSERT_EQ(plan->outcome, Outcome::kSuccess) << plan->reason;
  const Segment& s = plan->segments[0];
  const auto k = std::find(s.joint_names.begin(), s.joint_names.end(), "arm_joint_4");
  ASSERT_NE(k, s.joint_names.end());
  EXPECT_EQ(s.trajectory.q.front()[k - s.joint_names.begin()], 0.0) << "clamped onto the limit";

  request.start.position[j4] = -0.2;
  plan = planner_->PlanToJoints(request);
  ASSERT_FALSE(plan.ok());
  EXPECT_EQ(plan.status().code(), absl::StatusCode::kInvalidArgument);
  const std::string field = "start.positions[" + std::to_string(j4) + "] (arm_joint_4)";
  EXPECT_NE(std::string(plan.status().message()).find(field), std::string::npos) << plan.status();
}

TEST_F(PlanningTest, SameSeedSamePlan) {
  PlanToJointsRequest request;
  request.group = "arm";
  request.start = Named("safe", false);
  request.goal = Named("bin_view");
  request.scene = BinStation();
  auto a = planner_->PlanToJoints(request);
  auto b = planner_->PlanToJoints(request);
  ASSERT_TRUE(a.ok() && b.ok());
  ASSERT_EQ(a->outcome, Outcome::kSuccess) << a->reason;
  ASSERT_EQ(b->outcome, Outcome::kSuccess) << b->reason;
  ASSERT_EQ(a->free_path.size(), b->free_path.size());
  for (size_t i = 0; i < a->free_path.size(); ++i) {
    EXPECT_EQ((a->free_path[i] - b->free_path[i]).norm(), 0.0);
  }
}

TEST_F(PlanningTest, GoalInCollisionIsAnOutcomeNamingThePair) {
  PlanToJointsRequest request;
  request.group = "arm";
  request.start = Named("home", false);
  request.goal = Named("bin_view");
  request.scene = BinStation();
  // A box around the bin view's camera position.
  ObjectIn box;
  box.id = "operator_cart";
  box.frame = "world";
  box.X_frame_object.translation() = Eigen::Vector3d(2.03, 1.2, 1.6);
  model::PlacedShape shape;
  shape.shape.type = model::ShapeType::kBox;
  shape.shape.size = Eigen::Vector3d(0.4, 0.4, 0.3);
  box.shapes.push_back(shape);
  request.scene.objects.push_back(box);
  auto plan = planner_->PlanToJoints(request);
  ASSERT_TRUE(plan.ok()) << plan.status();
  EXPECT_EQ(plan->outcome, Outcome::kGoalInCollision) << plan->reason;
  EXPECT_EQ(plan->contact.obstacle, "operator_cart");
  EXPECT_NE(plan->reason.find("operator_cart"), std::string::npos) << plan->reason;
  EXPECT_TRUE(plan->segments.empty());
}

// A start state that touches an obstacle by a little (a stop against the bin) is left by a
// short "<segment>_escape" segment first; deeper than 3 mm it stays START_IN_COLLISION.
TEST_F(PlanningTest, AStartTouchingAnObstacleByALittleEscapesFirst) {
  PlanToJointsRequest request;
  request.group = "arm";
  request.start = Named("bin_view", false);
  request.goal = Named("home");
  request.scene = BinStation();
  // A slab coming down on the arm at bin_view (its top at z_top, world).
  ObjectIn slab;
  slab.id = "operator_cart";
  slab.frame = "world";
  model::PlacedShape shape;
  shape.shape.type = model::ShapeType::kBox;
  shape.shape.size = Eigen::Vector3d(0.4, 0.4, 0.3);
  slab.shapes.push_back(shape);
  auto plan_with_top_at = [&](double z_top) {
    request.scene.objects = {slab};
    request.scene.objects[0].X_frame_object.translation() =
        Eigen::Vector3d(2.03, 1.2, z_top - 0.15);
    return planner_->PlanToJoints(request);
  };
  // A plain plan (one "move") while the slab is clear of the arm. From above in 10 mm steps to
  // the first height where it is not, then back up and down in 0.5 mm steps: the first height
  // that is not plain there touches the arm by at most 0.5 mm.
  auto plain = [&](double z) {
    auto p = plan_with_top_at(z);
    EXPECT_TRUE(p.ok()) << p.status();
    return p.ok() && p->outcome == Outcome::kSuccess && p->segments.size() == 1;
  };
  ASSERT_TRUE(plain(2.6)) << "the slab's top at 2.6 m is above the arm";
  double coarse = -1;
  for (double z = 2.6; z > 1.0 && coarse < 0; z -= 0.01) {
    if (!plain(z)) coarse = z;
  }
  ASSERT_GT(coarse, 0) << "the slab never reached the arm at bin_view";
  double touch = coarse;
  for (double z = coarse + 0.01; z >= coarse; z -= 0.0005) {
    if (!plain(z)) {
      touch = z;
      break;
    }
  }
  auto deep = plan_with_top_at(touch - 0.01);
  ASSERT_TRUE(deep.ok());
  EXPECT_EQ(deep->outcome, Outcome::kStartInCollision) << "10 mm deep: no escape";
  EXPECT_EQ(deep->contact.obstacle, "operator_cart");
  auto shallow = plan_with_top_at(touch - 0.001);  // 1-1.5 mm deep
  ASSERT_TRUE(shallow.ok()) << shallow.status();
  ASSERT_EQ(shallow->outcome, Outcome::kSuccess) << shallow->reason;
  ASSERT_EQ(shallow->segments.size(), 2u);
  EXPECT_EQ(shallow->segments[0].name, "move_escape");
  EXPECT_EQ(shallow->segments[1].name, "move");
  // The escape starts where the arm is and the move goes on from where the escape ends.
  const Segment& e = shallow->segments[0];
  const Segment& m = shallow->segments[1];
  EXPECT_LT((e.trajectory.q.back() - m.trajectory.q.front()).norm(), 1e-9);
  EXPECT_LT((e.trajectory.q.back() - e.trajectory.q.front()).norm(), 0.2 + 1e-9);
}

struct BadCase {
  std::string name;
  std::function<void(PlanToJointsRequest&)> mutate;
  std::string fragment;
};

TEST_F(PlanningTest, MalformedRequestsNameTheField) {
  const std::vector<BadCase> cases = {
      {"unknown group", [](auto& r) { r.group = "legs"; }, "group"},
      {"unknown joint", [](auto& r) { r.start.name[2] = "knee"; }, "start.names[2]"},
      {"missing joint",
       [](auto& r) {
         r.goal.name.pop_back();
         r.goal.position.pop_back();
       },
       "arm_joint_7"},
      {"count", [](auto& r) { r.goal.position.pop_back(); }, "goal.positions"},
      {"nan", [](auto& r) { r.start.position[1] = NAN; }, "start.positions[1]"},
      {"limits", [](auto& r) { r.goal.position[0] = 9.0; }, "goal.positions[0]"},
      {"no base", [](auto& r) { r.scene.X_world_base.reset(); }, "scene.x_world_base"},
      {"scaling", [](auto& r) { r.options.velocity_scaling = 1.5; }, "options.velocity_scaling"},
      {"step", [](auto& r) { r.options.validation_step = 0.01; }, "options.validation_step"},
      {"frame",
       [](auto& r) {
         ObjectIn o;
         o.id = "x";
         o.frame = "camera";
         model::PlacedShape s;
         s.shape.size = Eigen::Vector3d::Constant(0.1);
         o.shapes.push_back(s);
         r.scene.objects.push_back(o);
       },
       "scene.objects[0].frame"},
      {"articulation", [](auto& r) { r.scene.articulations["garage_door"] = 0.1; }, "garage_door"},
  };
  for (const BadCase& c : cases) {
    PlanToJointsRequest request;
    request.group = "arm";
    request.start = Named("home");
    request.goal = Named("bin_view");
    request.scene = BinStation();
    c.mutate(request);
    auto plan = planner_->PlanToJoints(request);
    ASSERT_FALSE(plan.ok()) << c.name;
    EXPECT_EQ(plan.status().code(), absl::StatusCode::kInvalidArgument) << c.name;
    EXPECT_NE(plan.status().message().find(c.fragment), std::string::npos)
        << c.name << ": " << plan.status().message();
  }
}

}  // namespace
}  // namespace cell::motion

namespace cell::motion {
namespace {

// The arm reaching forward (bin view posture) sweeps its waist past fence_post_3, the post on
// the east edge of the operator opening, with the robot standing inside the fence facing the
// post. The stand-off where the sweep just touches the post is found by bisection; 2 mm closer
// the trajectory clips the post between its two (free) end points and must be rejected, 2 mm
// farther it must pass.
class FencePostTest : public PlanningTest {
 protected:
  static SceneIn Facing(double base_y) {
    SceneIn scene;
    Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
    X.linear() = Eigen::AngleAxisd(-M_PI / 2, Eigen::Vector3d::UnitZ()).toRotationMatrix();
    X.translation() = Eigen::Vector3d(2.8, base_y, 0.0);
    scene.X_world_base = X;
    return scene;
  }
  static CheckTrajectoryRequest Sweep(double base_y, double step) {
    CheckTrajectoryRequest r;
    JointStateIn view = Named("bin_view");
    r.trajectory.joint_names = view.name;
    for (double waist : {-0.5, 0.5}) {
      std::vector<double> q = view.position;
      q[0] = waist;
      r.trajectory.positions.push_back(q);
      r.trajectory.time_from_start.push_back(waist < 0 ? 0.0 : 2.0);
    }
    r.fixed_joints.name = {"finger_left"};
    r.fixed_joints.position = {0.045};
    r.scene = Facing(base_y);
    r.validation_step = step;
    return r;
  }
  static bool Valid(double base_y, double step) {
    auto result = planner_->CheckTrajectory(Sweep(base_y, step));
    EXPECT_TRUE(result.ok()) << result.status();
    return result.ok() && result->valid;
  }
};

TEST_F(FencePostTest, ClippingAPostBy2mmIsRejected) {
  double lo = 0.4, hi = 1.3;  // lo collides (the robot stands in the fence), hi is free
  ASSERT_FALSE(Valid(lo, 0.0005));
  ASSERT_TRUE(Valid(hi, 0.0005));
  while (hi - lo > 2e-5) {
    const double mid = (lo + hi) / 2;
    (Valid(mid, 0.0005) ? hi : lo) = mid;
  }
  // 2 mm into the post: rejected at the default 5 mm step, naming the post.
  auto clipped = planner_->CheckTrajectory(Sweep(hi - 0.002, 0.0));
  ASSERT_TRUE(clipped.ok()) << clipped.status();
  EXPECT_FALSE(clipped->valid);
  ASSERT_FALSE(clipped->violations.empty());
  EXPECT_EQ(clipped->violations[0].kind, ViolationKind::kCollision);
  EXPECT_EQ(clipped->violations[0].contact.obstacle, "fence_post_3");
  EXPECT_GT(clipped->violations[0].time_s, 0.0);
  EXPECT_LT(clipped->violations[0].time_s, 2.0);
  // Its two end points are free: only the motion between them clips the post.
  for (int end = 0; end < 2; ++end) {
    CheckTrajectoryRequest one = Sweep(hi - 0.002, 0.0);
    one.trajectory.positions = {one.trajectory.positions[end]};
    one.trajectory.time_from_start = {0.0};
    auto r = planner_->CheckTrajectory(one);
    ASSERT_TRUE(r.ok()) << r.status();
    EXPECT_TRUE(r->valid) << "end point " << end;
  }
  // 2 mm clear: valid.
  auto clear = planner_->CheckTrajectory(Sweep(hi + 0.002, 0.0));
  ASSERT_TRUE(clear.ok());
  EXPECT_TRUE(clear->valid);
}

TEST_F(PlanningTest, CartesianLineIntoTheStretchedArmIsSingular) {
  // From home with the elbow bent to 1.3 rad, straight down: the elbow straightens and the
  // arm reaches its stretched singularity before the end of the line.
  PlanCartesianRequest request;
  request.group = "arm";
  request.start = Named("home", false);
  request.start.position[4] = 1.3;  // elbow bent, forearm forward
  // In the open floor between the loading table and the west fence, facing the south fence.
  Eigen::Isometry3d X_world_base = Eigen::Isometry3d::Identity();
  X_world_base.linear() = Eigen::AngleAxisd(-M_PI / 2, Eigen::Vector3d::UnitZ()).matrix();
  X_world_base.translation() = Eigen::Vector3d(1.3, 1.1, 0.0);
  request.scene.X_world_base = X_world_base;
  model::RobotModel robot = *model::RobotModel::Load(Root() + "/sim/assets/robot/humanoid.urdf",
                                                     Root() + "/sim/assets/robot/limits.yaml");
  Eigen::VectorXd q = robot.named_poses().at("home");
  q[4] = 1.3;
  Eigen::Isometry3d X = *robot.ForwardKinematics(q, "tcp");
  X.translation().z() -= 0.6;
  request.waypoints = {X};
  double fraction = -1;
  auto plan = planner_->PlanCartesian(request, &fraction);
  ASSERT_TRUE(plan.ok()) << plan.status();
  EXPECT_EQ(plan->outcome, Outcome::kSingular)
      << OutcomeName(plan->outcome) << ": " << plan->reason;
  EXPECT_GT(fraction, 0.0);
  EXPECT_LT(fraction, 1.0);
  EXPECT_TRUE(plan->segments.empty());
  // The same line stopping 5 cm down is fine.
  X.translation().z() += 0.55;
  request.waypoints = {X};
  plan = planner_->PlanCartesian(request, &fraction);
  ASSERT_TRUE(plan.ok());
  EXPECT_EQ(plan->outcome, Outcome::kSuccess) << plan->reason;
  EXPECT_DOUBLE_EQ(fraction, 1.0);
}

}  // namespace
}  // namespace cell::motion

namespace cell::motion {
namespace {

// The call's deadline enters the core as a stop predicate. RRT* (which would refine for its
// whole 60 s budget) ends once the predicate turns true, here after 200 polls, with the best
// path it has; a search stopped before it has any path is TIMEOUT, saying it was stopped.
TEST_F(PlanningTest, StopPredicateEndsPlanning) {
  PlanToJointsRequest request;
  request.group = "arm";
  request.start = Named("home", false);
  request.goal = Named("bin_view");
  request.scene = BinStation();
  request.options.planner = PlannerKind::kRrtStar;
  request.options.timeout_s = 60;
  int polls = 0;
  request.options.stop = [&polls] { return ++polls > 200; };
  auto plan = planner_->PlanToJoints(request);
  ASSERT_TRUE(plan.ok()) << plan.status();
  EXPECT_TRUE(plan->outcome == Outcome::kSuccess || plan->outcome == Outcome::kTimeout)
      << OutcomeName(plan->outcome) << ": " << plan->reason;
  EXPECT_GT(polls, 200);
  EXPECT_LT(plan->planning_time_s, 30.0);  // far below the 60 s budget

  request.options.planner = PlannerKind::kRrtConnect;
  request.options.stop = [] { return true; };
  plan = planner_->PlanToJoints(request);
  ASSERT_TRUE(plan.ok()) << plan.status();
  EXPECT_EQ(plan->outcome, Outcome::kTimeout) << OutcomeName(plan->outcome);
  EXPECT_NE(plan->reason.find("stopped"), std::string::npos) << plan->reason;
  EXPECT_TRUE(plan->segments.empty());
}

}  // namespace
}  // namespace cell::motion
