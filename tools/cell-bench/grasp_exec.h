#pragma once
// A grasp executed in the simulator and judged by its ground truth, for `cell-bench grasp`.
//
// Plan: MotionPlanner::PlanPick from the robot's current state with the candidate's pre-grasp,
// grasp and lift poses, the transfer goal a named carry pose of limits.yaml ("safe": the held
// part hangs beside the body), the part attached at the candidate's X_T_P, and the scene as the
// robot knows it (X_world_base as it believes it, the scene cloud as occupancy; the target's
// points ignored from the descend on, PlanPick's part_cloud_labels).
// Run: every segment in order in the RobotSim: trajectories with StartTrajectory + WaitProgress,
// gripper segments with RobotSim::Gripper. The simulated jaws are a force-limited position
// servo, so a grip commands the fully closed width with the candidate's grip force (closing to
// the contact width would press with no force); opening commands the candidate's open width.
// A grip that holds declares the part (its library mass and com at the candidate's X_T_P) as
// the robot's payload (RobotSim::SetPayload), so every segment, loaded or not, runs with the
// robot's default goal tolerance; the payload is cleared when the run ends, on every path.
// Then the arm holds the transfer pose for `hold_s`.
// Judge (sim::RobotSim::Truth): the target is the true part nearest the detected position; the
// grasp succeeds when that part is in the gripper after the lift, after the transfer and after
// the hold, and the robot touched nothing (robot_collisions unchanged).
//
// Thread safety: none; one simulator and one planner per caller.
#include <string>
#include <vector>

#include "Eigen/Geometry"
#include "absl/status/statusor.h"
#include "services/common/model/part_library.h"
#include "services/grasp/core/grasp_types.h"
#include "services/motion/core/motion_planner.h"
#include "sim/core/robot_sim.h"

namespace cell::bench::grasp_bench {

enum class Failure {
  kNone,
  kNoGrasp,    ///< the planner returned no grasp (set by the caller)
  kPlanning,   ///< PlanPick failed (failed_segment, outcome)
  kExecution,  ///< the robot refused or aborted a segment
  kNotHeldAfterLift,
  kWrongPart,        ///< another part is in the gripper
  kDroppedTransfer,  ///< held after the lift, not after the transfer
  kDroppedHold,      ///< held after the transfer, not after the hold
  kCollision,        ///< the robot touched the workstation
};
const char* FailureName(Failure f);  ///< "no grasp", "planning failed", ...

struct ExecOptions {
  std::string group = "arm";
  std::string transfer_pose = "safe";  ///< named pose of limits.yaml
  double hold_s = 1.0;                 ///< sim seconds at the transfer pose
  motion::PlanningOptions planning;    ///< timeout and seed of PlanPick
  double speed_scaling = 1.0;          ///< of every trajectory, (0, 1]
  /// Jaw speed, m/s: the planner's configured close_speed (a Candidate carries none).
  double close_speed = 0.05;
};

/// Where the robot stands as it believes it, and what it saw.
struct ExecScene {
  Eigen::Isometry3d X_world_base = Eigen::Isometry3d::Identity();  ///< the odometry's
  grasp::SceneCloud cloud_B;  ///< labelled scene cloud in the base frame
};

struct TrueMatch {
  std::string id;         ///< "part-07", "" when no part is in the bin
  double distance = 0.0;  ///< m, detected to true position
};

/// The true part (location kBin) nearest p_B (base frame, the robot's true base).
TrueMatch NearestTruePart(const sim::GroundTruth& truth, const Eigen::Vector3d& p_B);

struct SegmentRun {
  std::string name;
  std::string outcome;  ///< "SUCCEEDED", gripper outcome, or the error
  double sim_s = 0.0;
};

struct ExecResult {
  Failure failure = Failure::kNone;
  std::string reason;  ///< "planning failed at segment lift: CARTESIAN_COLLISION: ..."
  std::string failed_segment;
  motion::Outcome plan_outcome = motion::Outcome::kNoPath;
  double plan_ms = 0.0;          ///< PlanPick wall time
  double plan_duration_s = 0.0;  ///< planned motion time
  motion::PlanTiming plan_timing;
  TrueMatch target;
  std::string held_after_lift, held_after_transfer, held_after_hold;  ///< part ids, "" none
  /// Where the truth has the target when it is not in the gripper ("bin", "floor", ...), with
  /// how far it moved from its place before the pick, m.
  std::string target_location;
  double target_moved = 0.0;
  std::vector<std::string> new_collisions;  ///< collision pairs that appeared
  std::vector<SegmentRun> segments;
  double sim_s = 0.0;  ///< sim time of the execution
  /// The target's true pose in the hand against the grasp's X_T_P (what a placement assumes):
  /// position and rotation error after the close, the lift, the transfer and the hold (empty
  /// when the target was not in the jaws then).
  struct InHand {
    std::string after;  ///< "close", "lift", "transfer", "hold"
    double shift_mm = 0.0, rot_deg = 0.0;
  };
  std::vector<InHand> in_hand;
};

/// Plans, runs and judges `grasp`, aiming at the part detected at p_B_target. Errors
/// (INVALID_ARGUMENT from PlanPick's request checks, an unknown transfer pose, a part type
/// missing from the simulator's library) are returned;
/// every failure of the pick itself is an ExecResult.
absl::StatusOr<ExecResult> ExecuteGrasp(sim::RobotSim& sim, const motion::MotionPlanner& planner,
                                        const grasp::Candidate& grasp,
                                        const Eigen::Vector3d& p_B_target, const ExecScene& scene,
                                        const ExecOptions& options);

/// Gives `label` to every point of `cloud_B` within `margin` of the model points
/// `model_points_P` placed at X_B_P: the target's own points that the labelled cloud gave to an
/// overlapping (rejected) instance, and the neighbours' points touching it, which PlanPick would
/// otherwise see inside the held part at the start of the lift. Returns how many changed.
int ClaimTargetPoints(const std::vector<Eigen::Vector3f>& model_points_P,
                      const Eigen::Isometry3d& X_B_P, uint32_t label, double margin,
                      grasp::SceneCloud* cloud_B);

/// A candidate from part annotation `annotation` at X_B_P (tests and harness checks): pre-grasp
/// `approach` back along T's z, lift `lift` straight up in B, open at the annotated width plus
/// `open_margin`, grip force `force` N, closing speed 0.05 m/s.
grasp::Candidate AnnotationCandidate(const model::PartType& part,
                                     const model::GraspAnnotation& annotation,
                                     const Eigen::Isometry3d& X_B_P, double approach = 0.08,
                                     double lift = 0.12, double open_margin = 0.012,
                                     double force = 80.0);

}  // namespace cell::bench::grasp_bench
