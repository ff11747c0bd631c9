#pragma once
// Internal: the MotionPlanner's immutable model and the per-request problem it builds (group,
// start state, scene, collision checker, limits), shared by the files implementing the RPCs.
#include <chrono>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "services/common/model/cell_description.h"
#include "services/common/model/part_library.h"
#include "services/common/model/robot_model.h"
#include "services/motion/core/collision_checker.h"
#include "services/motion/core/ik.h"
#include "services/motion/core/kinematics.h"
#include "services/motion/core/motion_planner.h"
#include "services/motion/core/robot_collision_model.h"
#include "services/motion/core/scene_cache.h"
#include "services/motion/core/srdf.h"
#include "services/motion/core/state_checker.h"
#include "services/motion/core/time_parameterization.h"

namespace cell::motion {

struct MotionPlanner::Impl {
  MotionPlannerConfig config;
  std::unique_ptr<model::RobotModel> robot;
  std::unique_ptr<Kinematics> kinematics;
  std::unique_ptr<RobotCollisionModel> collision_model;
  std::optional<model::CellDescription> cell;
  std::optional<model::PartLibrary> parts;
  std::optional<Srdf> srdf;
  std::vector<int> gripper_joints;  ///< q indices of the "gripper" group (prismatic fingers)
  /// Links that no joint moves (the walking base): they stand on the floor, so their contact
  /// with the cell's floor solids is allowed.
  std::vector<std::string> root_fixed_links;
  /// The last scenes built, reused by requests with the same scene (scene_cache.h).
  std::unique_ptr<internal::SceneCache> scene_cache = std::make_unique<internal::SceneCache>();
};

namespace internal {

using Clock = std::chrono::steady_clock;
inline double Since(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}

/// Everything one planning request needs, built and checked from the request.
struct Problem {
  std::vector<int> group;
  std::vector<std::string> group_names;
  Eigen::VectorXd q_start;  ///< full actuated q
  Eigen::VectorXd v_start;  ///< group velocities (zero when at rest)
  SceneGeometry scene;
  std::shared_ptr<const CollisionChecker> checker;  ///< shared with the scene cache
  KinematicLimits limits;                           ///< group, scaled
  double validation_step = 0.005;
  double timeout_s = 1.0;
  uint64_t seed = 1;
  PlannerKind planner = PlannerKind::kRrtConnect;
  bool skip_smoothing = false;
  std::function<bool()> stop;
  Clock::time_point t0;
  Eigen::Isometry3d X_world_base = Eigen::Isometry3d::Identity();
};

/// Checks and converts a request's group, start state, scene and options.
absl::StatusOr<Problem> BuildProblem(const MotionPlanner::Impl& impl, const std::string& group,
                                     const JointStateIn& start, const SceneIn& scene,
                                     const PlanningOptions& options);

/// Group positions from a named joint state covering the group (field path for errors).
/// Positions within `bounds_tolerance` outside a joint's limits are clamped onto them.
absl::StatusOr<Eigen::VectorXd> GroupPositions(const MotionPlanner::Impl& impl,
                                               const std::vector<int>& group,
                                               const JointStateIn& state, const std::string& field,
                                               double bounds_tolerance = 1e-9);

/// Index of a link or frame ("" means "tcp"), INVALID_ARGUMENT naming `field`.
absl::StatusOr<int> TipLink(const MotionPlanner::Impl& impl, const std::string& name,
                            const std::string& field);

/// Converts scene geometry and builds the checker (INVALID_ARGUMENT for bad input).
absl::StatusOr<SceneGeometry> BuildScene(const MotionPlanner::Impl& impl, const SceneIn& scene,
                                         Eigen::Isometry3d* X_world_base);
absl::Status AttachObject(const MotionPlanner::Impl& impl, const AttachedIn& in,
                          const std::string& field, SceneGeometry* scene);

/// State checkers over the problem's group: exact (unpadded) and search (padded).
StateChecker ExactChecker(const MotionPlanner::Impl& impl, const Problem& problem,
                          const Eigen::VectorXd& q_template);
StateChecker SearchChecker(const MotionPlanner::Impl& impl, const Problem& problem,
                           const Eigen::VectorXd& q_template);

/// "link arm_link_5 with fence_post_3, 4.1 mm".
std::string DescribeContact(const Contact& contact);

/// Time-parameterizes a group path (FREE: few waypoints with blends; CARTESIAN: dense) and
/// validates the result against the exact geometry at the problem's validation step. Falls
/// back to smaller blends, then to stopping at every waypoint, when a blended corner collides.
/// On failure sets plan outcome/reason.
bool MakeSegment(const MotionPlanner::Impl& impl, const Problem& problem,
                 const Eigen::VectorXd& q_template, const std::vector<Eigen::VectorXd>& path,
                 PathKind kind, const std::string& name, SegmentKind segment_kind, Plan* plan,
                 Segment* segment);

/// Free-space segment from the problem's start (q_template carries the other joints) to a
/// group goal; validates start and goal first. Adds the segment to `plan` or sets its outcome.
/// `budget_s` (> 0) caps the search time of this segment below what is left of the request.
/// `via_group`, when given, is a hint for goals in tight spots (a pre-grasp inside a bin): if
/// the straight edge via -> goal is free, the search goes to `via` (in the open) and the path
/// ends with that edge.
bool PlanFreeSegment(const MotionPlanner::Impl& impl, const Problem& problem,
                     const Eigen::VectorXd& q_from_full, const Eigen::VectorXd& goal_group,
                     const std::string& name, Plan* plan, double budget_s = 0.0,
                     const Eigen::VectorXd* via_group = nullptr);

/// Deepest start-state contact PlanFreeSegment escapes from, m.
inline constexpr double kMaxEscapePenetration = 0.003;
/// A start state that touches a named obstacle (not the robot, a held part or the scene's
/// points) by at most kMaxEscapePenetration: a short free segment "<name>_escape" (added to
/// `plan`) to the first collision-free state found within 0.02, 0.05, 0.1 or 0.2 rad (fixed
/// seed), moving with only that obstacle allowed to touch; returns the full state it ends in.
/// nullopt (nothing added) when the contact is not of that kind or no such state is found.
std::optional<Eigen::VectorXd> EscapeStart(const MotionPlanner::Impl& impl, const Problem& problem,
                                           const Eigen::VectorXd& q_from_full,
                                           const Contact& contact, const std::string& name,
                                           Plan* plan);

/// The group positions of a retreat from `q_full` (at tip pose X) by `distance` m along the
/// unit direction `dir` (base frame), by IK continuing from q_full; nullopt when none.
std::optional<Eigen::VectorXd> RetreatVia(const MotionPlanner::Impl& impl, const Problem& problem,
                                          const Eigen::VectorXd& q_full, int tip,
                                          const Eigen::Vector3d& dir, double distance);

/// Cartesian straight-line segment(s) from q_from_full through the waypoints. `fraction`
/// reached is reported. Adds the segment or sets the outcome.
bool PlanCartesianSegment(const MotionPlanner::Impl& impl, const Problem& problem,
                          const Eigen::VectorXd& q_from_full, int tip,
                          const std::vector<Eigen::Isometry3d>& waypoints,
                          const CartesianOptions& options, const std::string& name,
                          SegmentKind kind, double max_contact_force, Plan* plan, double* fraction);

/// Distinct collision-free IK solutions (full q) for a pose, from the seed with random restarts
/// and from every named pose of the robot, nearest to `seed_full` first, at most `max`.
/// `*any_ik` tells whether any solution was found before the collision filter.
std::vector<Eigen::VectorXd> IkCandidates(const MotionPlanner::Impl& impl, const Problem& problem,
                                          const Eigen::VectorXd& seed_full, int tip,
                                          const Eigen::Isometry3d& X_base_tip, double pos_tol,
                                          double rot_tol, int max, Contact* last_contact,
                                          bool* any_ik);

/// The problem with another scene (its own checker); INVALID_ARGUMENT for a bad scene.
absl::StatusOr<Problem> WithScene(const MotionPlanner::Impl& impl, const Problem& problem,
                                  const SceneIn& scene);

/// End of the plan's last trajectory (full q), or `q` when the plan has none.
Eigen::VectorXd PlanEnd(const Problem& problem, const Plan& plan, const Eigen::VectorXd& q);

void FinishPlan(const Problem& problem, Plan* plan);

/// Positions of the gripper joints for a width (m); q unchanged when the robot has none.
void SetGripperWidth(const MotionPlanner::Impl& impl, double width, Eigen::VectorXd* q);

}  // namespace internal
}  // namespace cell::motion
