// Executing a grasp in the simulator and judging it by the ground truth (grasp_exec.h).
#include "tools/cell-bench/grasp_exec.h"

#include <algorithm>
#include <chrono>
#include <limits>
#include <optional>
#include <set>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"

namespace cell::bench::grasp_bench {
namespace {

const char* ExecutionOutcomeName(sim::ExecutionOutcome o) {
  switch (o) {
    case sim::ExecutionOutcome::kRunning:
      return "RUNNING";
    case sim::ExecutionOutcome::kSucceeded:
      return "SUCCEEDED";
    case sim::ExecutionOutcome::kCancelled:
      return "CANCELLED";
    case sim::ExecutionOutcome::kSafetyStop:
      return "SAFETY_STOP";
    case sim::ExecutionOutcome::kWatchdogRetreat:
      return "WATCHDOG_RETREAT";
    case sim::ExecutionOutcome::kTrackingError:
      return "TRACKING_ERROR";
    case sim::ExecutionOutcome::kContactForceLimit:
      return "CONTACT_FORCE_LIMIT";
    case sim::ExecutionOutcome::kObjectLost:
      return "OBJECT_LOST";
    case sim::ExecutionOutcome::kGoalNotReached:
      return "GOAL_NOT_REACHED";
  }
  return "?";
}

const char* GripperOutcomeName(sim::GripperOutcome o) {
  switch (o) {
    case sim::GripperOutcome::kWidthReached:
      return "WIDTH_REACHED";
    case sim::GripperOutcome::kObjectGripped:
      return "OBJECT_GRIPPED";
    case sim::GripperOutcome::kNoObject:
      return "NO_OBJECT";
    case sim::GripperOutcome::kObstructed:
      return "OBSTRUCTED";
  }
  return "?";
}

// The payload ExecuteGrasp declares once the jaws hold the part, cleared when the run ends on
// whatever path (a payload the jaws no longer hold would lift the arm in the next run).
class DeclaredPayload {
 public:
  explicit DeclaredPayload(sim::RobotSim& sim) : sim_(sim) {}
  ~DeclaredPayload() {
    if (declared_) (void)sim_.SetPayload(std::nullopt);  // nullopt is never refused
  }
  DeclaredPayload(const DeclaredPayload&) = delete;
  DeclaredPayload& operator=(const DeclaredPayload&) = delete;

  absl::Status Declare(const sim::Payload& payload) {
    declared_ = true;
    return sim_.SetPayload(payload);
  }
  void Clear() {
    if (declared_) (void)sim_.SetPayload(std::nullopt);  // nullopt is never refused
    declared_ = false;
  }

 private:
  sim::RobotSim& sim_;
  bool declared_ = false;
};

// The part in the gripper now ("" none; the first one if several).
std::string HeldPart(const sim::RobotSim& sim) {
  for (const sim::PartTruthValue& p : sim.Truth().parts) {
    if (p.location == sim::PartLocationKind::kGripper) return p.id;
  }
  return "";
}

// The target's true pose in the tcp frame against the one the grasp assumes, up to the part's
// rotational symmetries (the detector reports any of the symmetric poses).
std::optional<ExecResult::InHand> InHandError(const sim::RobotSim& sim, const std::string& target,
                                              const model::PartType& part,
                                              const Eigen::Isometry3d& X_T_P,
                                              const std::string& after) {
  for (const sim::PartTruthValue& p : sim.Truth().parts) {
    if (p.id != target || p.location != sim::PartLocationKind::kGripper) continue;
    std::optional<ExecResult::InHand> best;
    for (const Eigen::Matrix3d& R_sym : model::SymmetryRotations(part)) {
      Eigen::Isometry3d S = Eigen::Isometry3d::Identity();
      S.linear() = R_sym;
      const Eigen::Isometry3d err = X_T_P.inverse() * p.X_tcp_part * S;
      ExecResult::InHand h;
      h.after = after;
      h.shift_mm = 1e3 * err.translation().norm();
      h.rot_deg = Eigen::AngleAxisd(err.linear()).angle() * 180.0 / M_PI;
      if (!best || h.rot_deg + h.shift_mm < best->rot_deg + best->shift_mm) best = h;
    }
    return best;
  }
  return std::nullopt;
}

motion::JointStateIn ArmPose(const model::RobotModel& robot, const std::string& group,
                             const Eigen::VectorXd& q) {
  motion::JointStateIn s;
  const auto& names = robot.actuated_joints();
  for (const std::string& j : robot.groups().at(group)) {
    const auto it = std::find(names.begin(), names.end(), j);
    s.name.push_back(j);
    s.position.push_back(q[static_cast<int>(it - names.begin())]);
  }
  return s;
}

sim::JointTrajectory ToSim(const motion::Segment& s) {
  sim::JointTrajectory t;
  t.joint_names = s.joint_names;
  const motion::TimedTrajectory& tr = s.trajectory;
  for (size_t i = 0; i < tr.t.size(); ++i) {
    sim::TrajectoryPoint p;
    p.time_from_start = tr.t[i];
    p.positions.assign(tr.q[i].data(), tr.q[i].data() + tr.q[i].size());
    if (i < tr.qd.size()) p.velocities.assign(tr.qd[i].data(), tr.qd[i].data() + tr.qd[i].size());
    if (i < tr.qdd.size()) {
      p.accelerations.assign(tr.qdd[i].data(), tr.qdd[i].data() + tr.qdd[i].size());
    }
    t.points.push_back(std::move(p));
  }
  return t;
}

// Runs one trajectory to its end; "" when it succeeded, else why not.
std::string RunTrajectory(sim::RobotSim& sim, const sim::JointTrajectory& t,
                          const ExecOptions& options) {
  sim::ExecutionOptions eo;
  eo.speed_scaling = options.speed_scaling;
  absl::StatusOr<std::string> id = sim.StartTrajectory(t, eo);
  if (!id.ok()) return absl::StrCat("refused: ", id.status().message());
  uint64_t sequence = 0;
  while (true) {
    auto p = sim.WaitProgress(*id, sequence, [] { return false; });
    if (!p.ok()) return absl::StrCat("progress: ", p.status().message());
    if (!p->has_value()) return "progress ended";
    sequence = (*p)->sequence;
    if (!(*p)->done) continue;
    if ((*p)->outcome == sim::ExecutionOutcome::kSucceeded) return "";
    return absl::StrCat(ExecutionOutcomeName((*p)->outcome), ": ", (*p)->message);
  }
}

}  // namespace

const char* FailureName(Failure f) {
  switch (f) {
    case Failure::kNone:
      return "ok";
    case Failure::kNoGrasp:
      return "no grasp";
    case Failure::kPlanning:
      return "planning failed";
    case Failure::kExecution:
      return "execution failed";
    case Failure::kNotHeldAfterLift:
      return "not held after lift";
    case Failure::kWrongPart:
      return "wrong part";
    case Failure::kDroppedTransfer:
      return "dropped during transfer";
    case Failure::kDroppedHold:
      return "dropped during hold";
    case Failure::kCollision:
      return "collision";
  }
  return "?";
}

TrueMatch NearestTruePart(const sim::GroundTruth& truth, const Eigen::Vector3d& p_B) {
  TrueMatch best;
  best.distance = std::numeric_limits<double>::infinity();
  const Eigen::Isometry3d X_BW = truth.X_W_base.inverse();
  for (const sim::PartTruthValue& p : truth.parts) {
    if (p.location != sim::PartLocationKind::kBin) continue;
    const double d = ((X_BW * p.X_W_part).translation() - p_B).norm();
    if (d < best.distance) best = {p.id, d};
  }
  if (best.id.empty()) best.distance = 0.0;
  return best;
}

int ClaimTargetPoints(const std::vector<Eigen::Vector3f>& model_points_P,
                      const Eigen::Isometry3d& X_B_P, uint32_t label, double margin,
                      grasp::SceneCloud* cloud_B) {
  if (model_points_P.empty() || cloud_B->labels.size() != cloud_B->points.size()) return 0;
  Eigen::Vector3f lo = model_points_P.front(), hi = lo;
  for (const Eigen::Vector3f& p : model_points_P) {
    lo = lo.cwiseMin(p);
    hi = hi.cwiseMax(p);
  }
  const float m = static_cast<float>(margin);
  lo.array() -= m;
  hi.array() += m;
  const Eigen::Isometry3f X_PB = X_B_P.inverse().cast<float>();
  int changed = 0;
  for (size_t i = 0; i < cloud_B->points.size(); ++i) {
    if (cloud_B->labels[i] == label) continue;
    const Eigen::Vector3f p = X_PB * cloud_B->points[i];
    if ((p.array() < lo.array()).any() || (p.array() > hi.array()).any()) continue;
    for (const Eigen::Vector3f& q : model_points_P) {
      if ((q - p).squaredNorm() <= m * m) {
        cloud_B->labels[i] = label;
        ++changed;
        break;
      }
    }
  }
  return changed;
}

grasp::Candidate AnnotationCandidate(const model::PartType& part,
                                     const model::GraspAnnotation& annotation,
                                     const Eigen::Isometry3d& X_B_P, double approach, double lift,
                                     double open_margin, double force) {
  grasp::Candidate c;
  c.part_type = part.name;
  c.name = annotation.name;
  c.source = grasp::Source::kAnnotation;
  c.X_B_T_grasp = X_B_P * annotation.X_P_tcp;
  c.X_B_T_pregrasp = c.X_B_T_grasp * Eigen::Translation3d(0, 0, -approach);
  c.X_B_T_lift = Eigen::Translation3d(0, 0, lift) * c.X_B_T_grasp;
  c.X_T_P = annotation.X_P_tcp.inverse();
  c.grasp_width = annotation.width;
  c.open_width = annotation.width + open_margin;
  c.grip_force = force;
  return c;
}

absl::StatusOr<ExecResult> ExecuteGrasp(sim::RobotSim& sim, const motion::MotionPlanner& planner,
                                        const grasp::Candidate& grasp,
                                        const Eigen::Vector3d& p_B_target, const ExecScene& scene,
                                        const ExecOptions& options) {
  const model::RobotModel& robot = sim.robot();
  const auto pose = robot.named_poses().find(options.transfer_pose);
  if (pose == robot.named_poses().end()) {
    return absl::InvalidArgumentError(
        absl::StrCat("transfer pose \"", options.transfer_pose, "\" is not a named pose"));
  }
  if (robot.groups().count(options.group) == 0) {
    return absl::InvalidArgumentError(absl::StrCat("group \"", options.group, "\" unknown"));
  }
  const model::PartType* part = sim.parts().Find(grasp.part_type);
  if (part == nullptr) {
    return absl::InvalidArgumentError(
        absl::StrCat("part_type \"", grasp.part_type, "\" is not in the simulator's part library"));
  }
  ExecResult out;
  const sim::GroundTruth before = sim.Truth();
  out.target = NearestTruePart(before, p_B_target);
  const std::set<std::string> pairs_before(before.collision_pairs.begin(),
                                           before.collision_pairs.end());
  const double t_start = before.sim_time;

  // The request, as the cell would send it to the motion service.
  const sim::RobotSnapshot now = sim.Snapshot();
  motion::PlanPickRequest r;
  r.group = options.group;
  r.start.name = now.joint_names;
  r.start.position.assign(now.q.data(), now.q.data() + now.q.size());
  r.goal.X_base_tcp_pregrasp = grasp.X_B_T_pregrasp;
  r.goal.X_base_tcp_grasp = grasp.X_B_T_grasp;
  r.goal.X_base_tcp_lift = grasp.X_B_T_lift;
  r.goal.transfer_goal = ArmPose(robot, options.group, pose->second);
  r.goal.open_width = grasp.open_width;
  const double speed = options.close_speed;
  r.goal.close = motion::GripperAction{true, grasp.grasp_width, speed, grasp.grip_force};
  r.goal.part.id = "held_part";
  r.goal.part.link = "tcp";
  r.goal.part.part_type = grasp.part_type;
  r.goal.part.X_link_object = grasp.X_T_P;
  r.goal.part.touch_links = {"finger_left_link", "finger_right_link"};
  if (grasp.cloud_label != 0) r.goal.part_cloud_labels = {grasp.cloud_label};
  r.scene.X_world_base = scene.X_world_base;
  r.scene.occupancy.frame = "base";
  for (const Eigen::Vector3f& p : scene.cloud_B.points) {
    r.scene.occupancy.points.push_back(p.cast<double>());
  }
  if (scene.cloud_B.labels.size() == scene.cloud_B.points.size()) {
    r.scene.occupancy.labels = scene.cloud_B.labels;
  }
  r.options = options.planning;
  const auto t0 = std::chrono::steady_clock::now();
  absl::StatusOr<motion::Plan> plan = planner.PlanPick(r);
  out.plan_ms =
      std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  if (!plan.ok()) return plan.status();
  out.plan_outcome = plan->outcome;
  out.plan_timing = plan->timing;
  if (plan->outcome != motion::Outcome::kSuccess) {
    out.failure = Failure::kPlanning;
    out.failed_segment = plan->failed_segment;
    out.reason = absl::StrCat("planning failed at segment ", plan->failed_segment, ": ",
                              motion::OutcomeName(plan->outcome), ": ", plan->reason);
    return out;
  }
  out.plan_duration_s = plan->duration_s;

  // Run the segments; the judge looks after the lift and after the transfer.
  bool gripped = false;  // after the grasp segment
  DeclaredPayload payload(sim);
  for (const motion::Segment& s : plan->segments) {
    SegmentRun run;
    run.name = s.name;
    const double t_seg = sim.sim_time();
    if (s.kind == motion::SegmentKind::kGripper) {
      sim::GripperCommand g;
      g.action = s.gripper.close ? sim::GripperAction::kClose : sim::GripperAction::kOpen;
      // A grip closes fully with the force limit (see the header); an opening goes to its width.
      g.width = s.gripper.close ? 0.0 : s.gripper.width;
      g.speed = s.gripper.speed > 0 ? s.gripper.speed : speed;
      g.force = s.gripper.close && s.gripper.force > 0 ? s.gripper.force : grasp.grip_force;
      absl::StatusOr<sim::GripperResult> result = sim.Gripper(g, [] { return false; });
      if (!result.ok()) {
        out.failure = Failure::kExecution;
        out.failed_segment = s.name;
        out.reason =
            absl::StrCat("gripper segment ", s.name, " refused: ", result.status().message());
        run.outcome = "refused";
        out.segments.push_back(run);
        break;
      }
      run.outcome = absl::StrFormat("%s at %.1f mm", GripperOutcomeName(result->outcome),
                                    result->width * 1e3);
      gripped = s.gripper.close;
      // A grip that holds: tell the controller what the tool now carries (the part at the
      // candidate's X_T_P), as a robot program sets its payload after the grip.
      if (!gripped) payload.Clear();
      // Only the target: another part in the jaws has another pose in the hand.
      if (gripped && result->object_held && HeldPart(sim) == out.target.id) {
        if (const absl::Status st = payload.Declare(sim::PartPayload(*part, grasp.X_T_P));
            !st.ok()) {
          out.failure = Failure::kExecution;
          out.failed_segment = s.name;
          out.reason = absl::StrCat("payload after segment ", s.name, " refused: ", st.message());
        }
      }
    } else {
      const std::string error = RunTrajectory(sim, ToSim(s), options);
      run.outcome = error.empty() ? "SUCCEEDED" : error;
      if (!error.empty()) {
        out.failure = Failure::kExecution;
        out.failed_segment = s.name;
        out.reason = absl::StrCat("execution of segment ", s.name, ": ", error);
      }
    }
    run.sim_s = sim.sim_time() - t_seg;
    out.segments.push_back(run);
    if (s.name == "lift") out.held_after_lift = HeldPart(sim);
    if (s.name == "transfer") out.held_after_transfer = HeldPart(sim);
    const std::string after = s.kind == motion::SegmentKind::kGripper
                                  ? (s.gripper.close ? "close" : "")
                                  : (s.name == "lift" || s.name == "transfer" ? s.name : "");
    if (!after.empty()) {
      if (auto h = InHandError(sim, out.target.id, *part, grasp.X_T_P, after)) {
        out.in_hand.push_back(*h);
      }
    }
    if (out.failure != Failure::kNone) break;
  }
  if (out.failure == Failure::kNone) {
    sim.AdvanceForTest(options.hold_s);
    out.held_after_hold = HeldPart(sim);
    if (auto h = InHandError(sim, out.target.id, *part, grasp.X_T_P, "hold")) {
      out.in_hand.push_back(*h);
    }
  }
  const sim::GroundTruth after = sim.Truth();
  for (const std::string& p : after.collision_pairs) {
    if (pairs_before.count(p) == 0) out.new_collisions.push_back(p);
  }
  const bool collided = after.robot_collisions != before.robot_collisions;
  for (const sim::PartTruthValue& p : after.parts) {
    if (p.id != out.target.id) continue;
    out.target_location = sim::PartLocationName(p.location);
    for (const sim::PartTruthValue& b : before.parts) {
      if (b.id == p.id)
        out.target_moved = (p.X_W_part.translation() - b.X_W_part.translation()).norm();
    }
  }
  out.sim_s = after.sim_time - t_start;

  const std::string& target = out.target.id;
  if (out.failure == Failure::kNone) {
    if (out.held_after_lift != target) {
      out.failure = out.held_after_lift.empty() ? Failure::kNotHeldAfterLift : Failure::kWrongPart;
    } else if (out.held_after_transfer != target) {
      out.failure = Failure::kDroppedTransfer;
    } else if (out.held_after_hold != target) {
      out.failure = Failure::kDroppedHold;
    } else if (collided) {
      out.failure = Failure::kCollision;
    }
    if (out.failure == Failure::kWrongPart) {
      out.reason = absl::StrCat("wrong part: ", out.held_after_lift, " held, target ", target);
    } else if (out.failure == Failure::kCollision) {
      out.reason = absl::StrCat("collision: ", after.robot_collisions - before.robot_collisions,
                                " robot contacts");
      for (const std::string& p : out.new_collisions) absl::StrAppend(&out.reason, "; ", p);
    } else if (out.failure != Failure::kNone) {
      out.reason = absl::StrFormat("%s (target %s: %s, moved %.0f mm)", FailureName(out.failure),
                                   target, out.target_location, out.target_moved * 1e3);
    }
  }
  if (collided && out.failure != Failure::kCollision && out.failure != Failure::kNone) {
    absl::StrAppend(&out.reason, "; also ", after.robot_collisions - before.robot_collisions,
                    " robot contacts");
  }
  return out;
}

}  // namespace cell::bench::grasp_bench
