// Every malformed request kind of motion.proto's common errors, through a real loopback
// server: INVALID_ARGUMENT with a message naming the field and the value.
#include <algorithm>
#include <chrono>
#include <string>
#include <vector>

#include "services/motion/grpc/test/motion_service_fixture.h"

namespace cell::motion::test {
namespace {

// --- Malformed requests: one per kind of motion.proto's common errors -----------------------

TEST_F(MotionServiceTest, UnknownJointNameInTheStartState) {
  mpb::PlanToJointsRequest r = HomeToBinView();
  r.mutable_start()->set_names(3, "arm_joint_99");
  ExpectInvalidPlan(r, {"start.name", "arm_joint_99"});
}

TEST_F(MotionServiceTest, GoalMissingAJointOfTheGroup) {
  mpb::PlanToJointsRequest r = HomeToBinView();
  r.mutable_goal()->mutable_names()->RemoveLast();
  r.mutable_goal()->mutable_positions()->RemoveLast();
  ExpectInvalidPlan(r, {"goal", world->arm.back()});
}

TEST_F(MotionServiceTest, WrongNumberOfPositions) {
  mpb::PlanToJointsRequest r = HomeToBinView();
  r.mutable_start()->mutable_positions()->RemoveLast();
  ExpectInvalidPlan(r, {"start.positions has 8 values for 9 names"});
}

TEST_F(MotionServiceTest, NaNJointPosition) {
  mpb::PlanToJointsRequest r = HomeToBinView();
  r.mutable_goal()->set_positions(2, kNaN);
  ExpectInvalidPlan(r, {"goal.positions[2]", "is not finite"});
}

TEST_F(MotionServiceTest, NaNInAPose) {
  mpb::PlanToJointsRequest r = HomeToBinView();
  r.mutable_scene()->mutable_x_world_base()->mutable_translation()->set_x(kNaN);
  ExpectInvalidPlan(r, {"scene.x_world_base.translation.x = nan"});
}

TEST_F(MotionServiceTest, NonUnitQuaternion) {
  mpb::PlanToPoseRequest r;
  r.set_group("arm");
  *r.mutable_start() = FullState(Named("home"));
  *r.mutable_scene() = BinScene();
  cpb::Pose* pose = r.mutable_x_base_tip();
  pose->mutable_translation()->set_x(0.5);
  pose->mutable_rotation()->set_w(0.9);
  ExpectInvalid(&mpb::MotionPlanner::Stub::PlanToPose, r, {"x_base_tip.rotation", "norm 0.9"});
}

TEST_F(MotionServiceTest, GoalOutsideTheJointLimits) {
  mpb::PlanToJointsRequest r = HomeToBinView();
  const model::Joint* joint = robot().FindJoint(r.goal().names(1));
  ASSERT_NE(joint, nullptr);
  r.mutable_goal()->set_positions(1, joint->limits.upper + 0.1);
  ExpectInvalidPlan(r, {"goal.position", r.goal().names(1), "limits"});
}

TEST_F(MotionServiceTest, UnknownGroup) {
  mpb::PlanToJointsRequest r = HomeToBinView();
  r.set_group("left_arm");
  ExpectInvalidPlan(r, {"group", "left_arm"});
}

TEST_F(MotionServiceTest, UnknownTipLink) {
  mpb::ComputeIkRequest r;
  r.set_group("arm");
  r.set_tip_link("tool0");
  *r.mutable_seed() = FullState(Named("home"));
  cpb::Pose* pose = r.add_targets()->mutable_x_base_tip();
  pose->mutable_translation()->set_x(0.5);
  pose->mutable_rotation()->set_w(1);
  ExpectInvalid(&mpb::MotionPlanner::Stub::ComputeIk, r, {"tip_link", "tool0"});
}

TEST_F(MotionServiceTest, UnknownAttachedLink) {
  mpb::PlanToJointsRequest r = HomeToBinView();
  mpb::AttachedObject* a = r.mutable_scene()->add_attached();
  a->set_id("held_part");
  a->set_link("hand");
  a->set_part_type("bracket");
  a->mutable_pose()->mutable_rotation()->set_w(1);
  ExpectInvalidPlan(r, {"scene.attached[0].link", "hand"});
}

TEST_F(MotionServiceTest, UnknownObjectFrame) {
  mpb::PlanToJointsRequest r = HomeToBinView();
  mpb::CollisionObject* o = r.mutable_scene()->add_objects();
  o->set_id("cart");
  o->set_frame("station/bin");
  o->mutable_pose()->mutable_rotation()->set_w(1);
  cpb::PlacedShape* s = o->add_shapes();
  s->mutable_shape()->mutable_sphere()->set_radius(0.1);
  s->mutable_pose()->mutable_rotation()->set_w(1);
  ExpectInvalidPlan(r, {"scene.objects[0].frame", "station/bin"});
}

TEST_F(MotionServiceTest, UnsetXWorldBase) {
  mpb::PlanToJointsRequest r = HomeToBinView();
  r.mutable_scene()->clear_x_world_base();
  ExpectInvalidPlan(r, {"scene.x_world_base is unset"});
}

TEST_F(MotionServiceTest, MalformedSceneShape) {
  mpb::PlanToJointsRequest r = HomeToBinView();
  mpb::CollisionObject* o = r.mutable_scene()->add_objects();
  o->set_id("cart");
  o->set_frame("world");
  o->mutable_pose()->mutable_rotation()->set_w(1);
  cpb::PlacedShape* s = o->add_shapes();
  s->mutable_shape()->mutable_box()->mutable_size()->set_x(0.2);
  s->mutable_pose()->mutable_rotation()->set_w(1);
  ExpectInvalidPlan(r, {"scene.objects[0].shapes[0].shape.box.size.y = 0"});
}

TEST_F(MotionServiceTest, OptionsOutOfRange) {
  mpb::PlanToJointsRequest r = HomeToBinView();
  r.mutable_options()->set_velocity_scaling(1.5);
  ExpectInvalidPlan(r, {"options.velocity_scaling = 1.5"});
  r = HomeToBinView();
  r.mutable_options()->set_validation_step(0.01);
  ExpectInvalidPlan(r, {"options.validation_step = 0.01"});
  r = HomeToBinView();
  r.mutable_options()->set_timeout_s(-1);
  ExpectInvalidPlan(r, {"options.timeout_s = -1"});
  r = HomeToBinView();
  r.mutable_scene()->set_padding(-0.01);
  ExpectInvalidPlan(r, {"scene.padding = -0.01"});
  r = HomeToBinView();
  r.mutable_options()->set_planner(static_cast<mpb::PlannerType>(99));
  ExpectInvalidPlan(r, {"options.planner = 99"});
}

TEST_F(MotionServiceTest, EmptyTargetsAndWaypoints) {
  mpb::ComputeIkRequest ik;
  ik.set_group("arm");
  *ik.mutable_seed() = FullState(Named("home"));
  ExpectInvalid(&mpb::MotionPlanner::Stub::ComputeIk, ik, {"targets is empty"});
  mpb::PlanCartesianRequest cartesian;
  cartesian.set_group("arm");
  *cartesian.mutable_start() = FullState(Named("home"));
  *cartesian.mutable_scene() = BinScene();
  ExpectInvalid(&mpb::MotionPlanner::Stub::PlanCartesian, cartesian, {"waypoints is empty"});
}

TEST_F(MotionServiceTest, MalformedTrajectory) {
  mpb::CheckTrajectoryRequest r;
  *r.mutable_scene() = BinScene();
  cpb::JointTrajectory* t = r.mutable_trajectory();
  const cpb::JointState home = FullState(Named("home"));
  *t->mutable_joint_names() = home.names();
  for (double s : {0.0, 0.5, 0.5}) {
    cpb::JointTrajectoryPoint* p = t->add_points();
    p->set_time_from_start_s(s);
    *p->mutable_positions() = home.positions();
  }
  ExpectInvalid(&mpb::MotionPlanner::Stub::CheckTrajectory, r,
                {"trajectory.points[2].time_from_start_s = 0.5", "strictly increasing"});
  t->mutable_points(2)->set_time_from_start_s(1.0);
  t->mutable_points(1)->mutable_positions()->RemoveLast();
  ExpectInvalid(&mpb::MotionPlanner::Stub::CheckTrajectory, r,
                {"trajectory.points[1].positions has 8 values for 9 joint_names"});
  *t->mutable_points(1)->mutable_positions() = home.positions();
  t->set_joint_names(0, "no_such_joint");
  ExpectInvalid(&mpb::MotionPlanner::Stub::CheckTrajectory, r, {"no_such_joint"});
}

TEST_F(MotionServiceTest, PickAndPlaceRequestsAreCheckedToo) {
  auto X_home = robot().ForwardKinematics(Named("home"), "tcp");
  ASSERT_TRUE(X_home.ok()) << X_home.status();
  mpb::PlanPickRequest pick;
  pick.set_group("arm");
  *pick.mutable_start() = FullState(Named("home"));
  mpb::PickGoal* g = pick.mutable_goal();
  ToProto(*X_home, g->mutable_x_base_tcp_pregrasp());
  ToProto(*X_home, g->mutable_x_base_tcp_grasp());
  ToProto(*X_home, g->mutable_x_base_tcp_lift());
  *g->mutable_transfer_goal() = ArmState(Named("home"));
  g->set_open_width(0.08);
  g->mutable_part()->set_id("held_part");
  g->mutable_part()->set_part_type("gizmo");
  ToProto(Eigen::Isometry3d::Identity(), g->mutable_part()->mutable_pose());
  *pick.mutable_scene() = BinScene();
  ExpectInvalid(&mpb::MotionPlanner::Stub::PlanPick, pick, {"goal.part.part_type", "gizmo"});
  g->mutable_x_base_tcp_lift()->mutable_rotation()->set_x(0.5);
  ExpectInvalid(&mpb::MotionPlanner::Stub::PlanPick, pick, {"goal.x_base_tcp_lift.rotation"});

  mpb::PlanPlaceRequest place;
  place.set_group("arm");
  *place.mutable_start() = FullState(Named("home"));
  mpb::PlaceGoal* p = place.mutable_goal();
  ToProto(*X_home, p->mutable_x_base_tcp_preplace());
  ToProto(*X_home, p->mutable_x_base_tcp_place());
  ToProto(*X_home, p->mutable_x_base_tcp_retreat());
  p->set_max_insertion_force(20);
  p->set_attached_object_id("held_part");
  *place.mutable_scene() = BinScene();
  ExpectInvalid(&mpb::MotionPlanner::Stub::PlanPlace, place, {"held_part"});
  p->set_max_insertion_force(-1);
  ExpectInvalid(&mpb::MotionPlanner::Stub::PlanPlace, place, {"goal.max_insertion_force = -1"});
}

}  // namespace
}  // namespace cell::motion::test
