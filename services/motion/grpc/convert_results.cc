// Conversions of convert.h for plans, IK results and trajectory checks.
#include "services/motion/grpc/convert.h"

namespace cell::motion {
namespace {

namespace mpb = ::cell::motion::v1;

mpb::SegmentKind SegmentKindToProto(SegmentKind kind) {
  switch (kind) {
    case SegmentKind::kFree:
      return mpb::SEGMENT_KIND_FREE;
    case SegmentKind::kCartesian:
      return mpb::SEGMENT_KIND_CARTESIAN;
    case SegmentKind::kCompliant:
      return mpb::SEGMENT_KIND_COMPLIANT;
    case SegmentKind::kGripper:
      return mpb::SEGMENT_KIND_GRIPPER;
  }
  return mpb::SEGMENT_KIND_UNSPECIFIED;
}

mpb::ViolationKind ViolationKindToProto(ViolationKind kind) {
  switch (kind) {
    case ViolationKind::kCollision:
      return mpb::VIOLATION_KIND_COLLISION;
    case ViolationKind::kPositionLimit:
      return mpb::VIOLATION_KIND_POSITION_LIMIT;
    case ViolationKind::kVelocityLimit:
      return mpb::VIOLATION_KIND_VELOCITY_LIMIT;
    case ViolationKind::kAccelerationLimit:
      return mpb::VIOLATION_KIND_ACCELERATION_LIMIT;
    case ViolationKind::kJerkLimit:
      return mpb::VIOLATION_KIND_JERK_LIMIT;
  }
  return mpb::VIOLATION_KIND_UNSPECIFIED;
}

void SegmentToProto(const Segment& segment, mpb::Segment* out) {
  out->set_name(segment.name);
  out->set_kind(SegmentKindToProto(segment.kind));
  if (segment.kind != SegmentKind::kGripper) {
    TrajectoryToProto(segment.joint_names, segment.trajectory, out->mutable_trajectory());
  } else {
    mpb::GripperCommand* g = out->mutable_gripper();
    g->set_close(segment.gripper.close);
    g->set_width(segment.gripper.width);
    g->set_speed(segment.gripper.speed);
    g->set_force(segment.gripper.force);
  }
  out->set_max_contact_force(segment.max_contact_force);
  out->set_duration_s(segment.duration_s);
  out->set_duration_lower_bound_s(segment.lower_bound_s);
}

}  // namespace

mpb::PlanOutcome OutcomeToProto(Outcome outcome) {
  switch (outcome) {
    case Outcome::kSuccess:
      return mpb::PLAN_OUTCOME_SUCCESS;
    case Outcome::kNoIk:
      return mpb::PLAN_OUTCOME_NO_IK;
    case Outcome::kStartInCollision:
      return mpb::PLAN_OUTCOME_START_IN_COLLISION;
    case Outcome::kGoalInCollision:
      return mpb::PLAN_OUTCOME_GOAL_IN_COLLISION;
    case Outcome::kNoPath:
      return mpb::PLAN_OUTCOME_NO_PATH;
    case Outcome::kSingular:
      return mpb::PLAN_OUTCOME_SINGULAR;
    case Outcome::kCartesianCollision:
      return mpb::PLAN_OUTCOME_CARTESIAN_COLLISION;
    case Outcome::kTimeout:
      return mpb::PLAN_OUTCOME_TIMEOUT;
    case Outcome::kValidationFailed:
      return mpb::PLAN_OUTCOME_VALIDATION_FAILED;
    case Outcome::kTimeParameterizationFailed:
      return mpb::PLAN_OUTCOME_TIME_PARAMETERIZATION_FAILED;
  }
  return mpb::PLAN_OUTCOME_UNSPECIFIED;
}

const char* OutcomeLabel(Outcome outcome) {
  switch (outcome) {
    case Outcome::kSuccess:
      return "success";
    case Outcome::kNoIk:
      return "no_ik";
    case Outcome::kStartInCollision:
      return "start_in_collision";
    case Outcome::kGoalInCollision:
      return "goal_in_collision";
    case Outcome::kNoPath:
      return "no_path";
    case Outcome::kSingular:
      return "singular";
    case Outcome::kCartesianCollision:
      return "cartesian_collision";
    case Outcome::kTimeout:
      return "timeout";
    case Outcome::kValidationFailed:
      return "validation_failed";
    case Outcome::kTimeParameterizationFailed:
      return "time_parameterization_failed";
  }
  return "unspecified";
}

void ContactToProto(const Contact& contact, double time_s, mpb::Contact* out) {
  out->set_link(contact.link);
  out->set_obstacle(contact.obstacle);
  out->set_penetration(contact.penetration);
  out->set_time_s(time_s);
}

void PlanToProto(const Plan& plan, mpb::MotionPlan* out) {
  out->set_outcome(OutcomeToProto(plan.outcome));
  out->set_reason(plan.reason);
  for (const Segment& segment : plan.segments) SegmentToProto(segment, out->add_segments());
  out->set_failed_segment(plan.failed_segment);
  if (!plan.contact.link.empty() || !plan.contact.obstacle.empty()) {
    ContactToProto(plan.contact, 0.0, out->mutable_contact());
  }
  out->set_min_clearance(plan.min_clearance);
  out->set_min_manipulability(plan.min_manipulability);
  out->set_duration_s(plan.duration_s);
  out->set_duration_lower_bound_s(plan.lower_bound_s);
  out->set_planning_time_s(plan.planning_time_s);
}

void ComputeIkResultToProto(const ComputeIkResult& result, mpb::ComputeIkResponse* out) {
  for (const std::string& name : result.joint_names) out->add_joint_names(name);
  for (const IkResultOut& r : result.results) {
    mpb::IkResult* o = out->add_results();
    o->set_outcome(OutcomeToProto(r.outcome));
    for (const IkSolutionOut& s : r.solutions) {
      mpb::IkSolution* so = o->add_solutions();
      so->mutable_positions()->Add(s.positions.begin(), s.positions.end());
      so->set_manipulability(s.manipulability);
      so->set_distance_from_seed(s.distance_from_seed);
      so->set_position_error(s.position_error);
      so->set_rotation_error(s.rotation_error);
    }
    if (!r.contact.link.empty() || !r.contact.obstacle.empty()) {
      ContactToProto(r.contact, 0.0, o->mutable_contact());
    }
  }
  out->set_compute_time_s(result.compute_time_s);
}

void CheckTrajectoryResultToProto(const CheckTrajectoryResult& result,
                                  mpb::CheckTrajectoryResponse* out) {
  out->set_valid(result.valid);
  for (const Violation& v : result.violations) {
    mpb::TrajectoryViolation* o = out->add_violations();
    o->set_kind(ViolationKindToProto(v.kind));
    o->set_time_s(v.time_s);
    if (v.kind == ViolationKind::kCollision)
      ContactToProto(v.contact, v.time_s, o->mutable_contact());
    o->set_joint(v.joint);
    o->set_value(v.value);
    o->set_limit(v.limit);
  }
  out->set_min_clearance(result.min_clearance);
  out->set_states_checked(result.states_checked);
  out->set_check_time_s(result.check_time_s);
}

}  // namespace cell::motion
