// Names and the total score of grasp_types.h.
#include "services/grasp/core/grasp_types.h"

namespace cell::grasp {

const char* RejectionName(Rejection r) {
  switch (r) {
    case Rejection::kNone:
      return "NONE";
    case Rejection::kCollisionBinWall:
      return "COLLISION_BIN_WALL";
    case Rejection::kCollisionBinRim:
      return "COLLISION_BIN_RIM";
    case Rejection::kCollisionNeighbour:
      return "COLLISION_NEIGHBOUR";
    case Rejection::kCollisionScene:
      return "COLLISION_SCENE";
    case Rejection::kCollisionApproach:
      return "COLLISION_APPROACH";
    case Rejection::kCollisionClosing:
      return "COLLISION_CLOSING";
    case Rejection::kWidthOutOfStroke:
      return "WIDTH_OUT_OF_STROKE";
    case Rejection::kFrictionCone:
      return "FRICTION_CONE";
    case Rejection::kSlipTorque:
      return "SLIP_TORQUE";
    case Rejection::kUnreachable:
      return "UNREACHABLE";
    case Rejection::kTransferBlocked:
      return "TRANSFER_BLOCKED";
    case Rejection::kPoseUncertain:
      return "POSE_UNCERTAIN";
    case Rejection::kLowScore:
      return "LOW_SCORE";
    case Rejection::kCollisionTarget:
      return "COLLISION_TARGET";
  }
  return "UNKNOWN";
}

double TotalScore(const ScoreTerms& t, const ScoreWeights& w) {
  return w.antipodality * t.antipodality + w.friction_margin * t.friction_margin +
         w.slip_margin * t.slip_margin + w.clearance * t.clearance +
         w.reachability * t.reachability + w.pickability * t.pickability;
}

}  // namespace cell::grasp
