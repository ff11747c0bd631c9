// Conversions of convert.h for the results: grasps, rejections, placements.
#include <cctype>
#include <string>

#include "absl/strings/str_cat.h"
#include "services/grasp/grpc/convert.h"

namespace cell::grasp {

v1::RejectionReason RejectionToProto(Rejection rejection) {
  switch (rejection) {
    case Rejection::kNone:
      return v1::REJECTION_REASON_UNSPECIFIED;
    case Rejection::kCollisionBinWall:
      return v1::REJECTION_REASON_COLLISION_BIN_WALL;
    case Rejection::kCollisionBinRim:
      return v1::REJECTION_REASON_COLLISION_BIN_RIM;
    case Rejection::kCollisionNeighbour:
      return v1::REJECTION_REASON_COLLISION_NEIGHBOUR;
    case Rejection::kCollisionScene:
      return v1::REJECTION_REASON_COLLISION_SCENE;
    case Rejection::kCollisionApproach:
      return v1::REJECTION_REASON_COLLISION_APPROACH;
    case Rejection::kCollisionClosing:
      return v1::REJECTION_REASON_COLLISION_CLOSING;
    case Rejection::kWidthOutOfStroke:
      return v1::REJECTION_REASON_WIDTH_OUT_OF_STROKE;
    case Rejection::kFrictionCone:
      return v1::REJECTION_REASON_FRICTION_CONE;
    case Rejection::kSlipTorque:
      return v1::REJECTION_REASON_SLIP_TORQUE;
    case Rejection::kUnreachable:
      return v1::REJECTION_REASON_UNREACHABLE;
    case Rejection::kTransferBlocked:
      return v1::REJECTION_REASON_TRANSFER_BLOCKED;
    case Rejection::kPoseUncertain:
      return v1::REJECTION_REASON_POSE_UNCERTAIN;
    case Rejection::kLowScore:
      return v1::REJECTION_REASON_LOW_SCORE;
    case Rejection::kCollisionTarget:
      return v1::REJECTION_REASON_COLLISION_TARGET;
  }
  return v1::REJECTION_REASON_UNSPECIFIED;
}

std::string RejectionLabel(Rejection rejection) {
  std::string label = RejectionName(rejection);
  for (char& c : label) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return label;
}

v1::GraspSource SourceToProto(Source source) {
  switch (source) {
    case Source::kAnnotation:
      return v1::GRASP_SOURCE_ANNOTATION;
    case Source::kModelSampled:
      return v1::GRASP_SOURCE_MODEL_SAMPLED;
    case Source::kModelFree:
      return v1::GRASP_SOURCE_MODEL_FREE;
  }
  return v1::GRASP_SOURCE_UNSPECIFIED;
}

const char* SourceLabel(Source source) {
  switch (source) {
    case Source::kAnnotation:
      return "annotation";
    case Source::kModelSampled:
      return "model_sampled";
    case Source::kModelFree:
      return "model_free";
  }
  return "unspecified";
}

void GraspToProto(const Candidate& c, int index, double close_speed, v1::Grasp* out) {
  out->set_grasp_id(absl::StrCat("g", index));
  out->set_instance_id(c.instance_id);
  out->set_part_type(c.part_type);
  out->set_cloud_label(c.cloud_label);
  out->set_source(SourceToProto(c.source));
  PoseToProto(c.X_B_T_pregrasp, out->mutable_x_base_tcp_pregrasp());
  PoseToProto(c.X_B_T_grasp, out->mutable_x_base_tcp_grasp());
  PoseToProto(c.X_B_T_lift, out->mutable_x_base_tcp_lift());
  PoseToProto(c.X_T_P, out->mutable_x_tcp_part());
  out->set_open_width(c.open_width);
  out->set_grasp_width(c.grasp_width);
  out->set_grip_force(c.grip_force);
  out->set_close_speed(close_speed);
  out->set_score(c.score);
  v1::ScoreTerms* t = out->mutable_terms();
  t->set_antipodality(c.terms.antipodality);
  t->set_friction_margin(c.terms.friction_margin);
  t->set_slip_margin(c.terms.slip_margin);
  t->set_clearance(c.terms.clearance);
  t->set_reachability(c.terms.reachability);
  t->set_pickability(c.terms.pickability);
  out->mutable_grasp_joint_positions()->Assign(c.grasp_joint_positions.begin(),
                                               c.grasp_joint_positions.end());
}

void RejectedToProto(const Candidate& c, v1::RejectedGrasp* out) {
  out->set_instance_id(c.instance_id);
  out->set_source(SourceToProto(c.source));
  PoseToProto(c.X_B_T_grasp, out->mutable_x_base_tcp_grasp());
  out->set_reason(RejectionToProto(c.rejection));
  out->set_detail(c.detail);
}

void PlanGraspsOutToProto(const PlanGraspsOut& result, double close_speed,
                          v1::PlanGraspsResponse* out) {
  out->set_outcome(result.ok ? v1::GRASP_OUTCOME_OK : v1::GRASP_OUTCOME_NO_GRASP);
  out->set_message(result.message);
  for (size_t i = 0; i < result.grasps.size(); ++i) {
    GraspToProto(result.grasps[i], static_cast<int>(i), close_speed, out->add_grasps());
  }
  out->set_candidates_generated(result.candidates_generated);
  for (const auto& [reason, count] : result.rejection_counts) {
    if (count == 0) continue;
    v1::RejectionCount* rc = out->add_rejection_counts();
    rc->set_reason(RejectionToProto(reason));
    rc->set_count(count);
  }
  for (const Candidate& c : result.rejected) RejectedToProto(c, out->add_rejected());
  out->set_planning_time_s(result.planning_time_s);
}

void PlacementOutToProto(const PlacementOut& result, v1::PlanPlacementResponse* out) {
  out->set_outcome(result.ok ? v1::PLACEMENT_OUTCOME_OK : v1::PLACEMENT_OUTCOME_NO_PLACEMENT);
  out->set_message(result.message);
  for (Rejection r : result.reasons) out->add_reasons(RejectionToProto(r));
  if (!result.ok) return;
  v1::Placement* p = out->mutable_placement();
  PoseToProto(result.X_B_T_preplace, p->mutable_x_base_tcp_preplace());
  PoseToProto(result.X_B_T_place, p->mutable_x_base_tcp_place());
  PoseToProto(result.X_B_T_retreat, p->mutable_x_base_tcp_retreat());
  PoseToProto(result.X_B_P, p->mutable_x_base_part());
  p->mutable_insertion_direction()->set_x(result.insertion_direction_B.x());
  p->mutable_insertion_direction()->set_y(result.insertion_direction_B.y());
  p->mutable_insertion_direction()->set_z(result.insertion_direction_B.z());
  p->set_insertion_distance(result.insertion_distance);
  p->set_max_insertion_force(result.max_insertion_force);
  p->set_release_width(result.release_width);
  p->set_seat_clearance(result.seat_clearance);
}

}  // namespace cell::grasp
