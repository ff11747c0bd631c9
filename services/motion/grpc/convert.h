#pragma once
// Conversions between the motion API messages (cell.motion.v1, cell.common.v1) and the motion
// core's request and result types (services/motion/core/motion_planner.h), with the validation
// of everything that is malformed at the message level, before the core sees it:
//   - NaN or infinite numbers anywhere (poses, joint values, shapes, options, clouds);
//   - quaternions whose norm is off 1 by more than kUnitQuaternionTolerance (the all-zero
//     default of an unset rotation included; within it they are normalized, as
//     geometry.proto says); an unset Pose where one is required;
//   - shapes with no geometry, non-positive sizes, unknown or missing mesh files;
//   - arrays of the wrong length (JointState, JointTrajectory, PointCloud bytes);
//   - required messages left unset (scene.x_world_base unless scene.moveit_scene_yaml is given,
//     IK targets, Cartesian waypoints, pick and place poses, transfer goal);
//   - option values out of range (scalings outside (0, 1], validation_step outside (0, 0.005],
//     negative tolerances, padding, timeouts, forces) and unknown enum values.
// Every error is INVALID_ARGUMENT naming the proto field path and the value, e.g.
// "scene.objects[1].shapes[0].shape.box.size.y = -0.1 must be > 0". Joint names, joint limits,
// groups, links, frames of the robot and cell, part types and object ids are the core's to
// check (it names the same field paths).
//
// Frames and units as in cell/common/v1/geometry.proto. Thread safety: free functions.

#include <cstdint>
#include <set>
#include <string>
#include <vector>

#include "Eigen/Core"
#include "Eigen/Geometry"
#include "absl/status/statusor.h"
#include "absl/strings/string_view.h"
#include "cell/common/v1/geometry.pb.h"
#include "cell/common/v1/joints.pb.h"
#include "cell/motion/v1/motion.pb.h"
#include "cell/motion/v1/plan.pb.h"
#include "cell/motion/v1/scene.pb.h"
#include "services/common/model/shapes.h"
#include "services/motion/core/motion_planner.h"

namespace cell::motion {

/// Largest allowed | |q| - 1 | of a request quaternion. Quaternions within it are normalized
/// (a rounding-level correction); others are INVALID_ARGUMENT, never silently normalized.
inline constexpr double kUnitQuaternionTolerance = 1e-3;
/// Largest ComputeIkRequest.max_solutions and .restarts.
inline constexpr uint32_t kMaxIkSolutions = 100;
inline constexpr uint32_t kMaxIkRestarts = 10000;
/// Octree leaf size range of Occupancy.resolution (0 means configured), m.
inline constexpr double kMinOccupancyResolution = 0.001;
inline constexpr double kMaxOccupancyResolution = 0.1;

/// What request conversion needs from the service's configuration.
struct ConvertContext {
  /// Folders `package://<pkg>/<path>` mesh URIs resolve against, in order: for each folder F,
  /// F/<pkg>/<path>, then F/<path>. Usually the URDF's and the cell description's folders.
  std::vector<std::string> package_roots;
};

// --- Geometry -------------------------------------------------------------------------------

/// X_AB from a set Pose. `field` names it in errors ("goal.x_base_tcp_grasp").
absl::StatusOr<Eigen::Isometry3d> PoseFromProto(const common::v1::Pose& pose,
                                                absl::string_view field);
/// As PoseFromProto, with INVALID_ARGUMENT "<field> is unset" when `has` is false.
absl::StatusOr<Eigen::Isometry3d> RequiredPoseFromProto(bool has, const common::v1::Pose& pose,
                                                        absl::string_view field);
void PoseToProto(const Eigen::Isometry3d& X_AB, common::v1::Pose* out);

/// Shapes placed in an object frame. A capsule becomes its exact union of a cylinder and two
/// spheres (the shared model has no capsule); a mesh URI must name an existing STL, PLY or OBJ
/// file (absolute path or package://). `field` names the repeated field
/// ("scene.objects[0].shapes").
absl::StatusOr<std::vector<model::PlacedShape>> ShapesFromProto(
    const google::protobuf::RepeatedPtrField<common::v1::PlacedShape>& shapes,
    absl::string_view field, const ConvertContext& context);

// --- Joints ---------------------------------------------------------------------------------

/// Names, positions and (empty or parallel) velocities, all finite; efforts, temperatures and
/// the stamp are ignored. Names themselves are the core's to check.
absl::StatusOr<JointStateIn> JointStateFromProto(const common::v1::JointState& state,
                                                 absl::string_view field);
/// A trajectory to check: at least one point, arrays of joint_names' length (velocities and
/// accelerations may be empty per point), finite values, times finite, first 0, strictly
/// increasing.
absl::StatusOr<TrajectoryIn> TrajectoryFromProto(const common::v1::JointTrajectory& trajectory,
                                                 absl::string_view field);
/// Samples of a timed trajectory as JointTrajectory points (positions, velocities,
/// accelerations, time_from_start_s), parallel to `joint_names`.
void TrajectoryToProto(const std::vector<std::string>& joint_names,
                       const TimedTrajectory& trajectory, common::v1::JointTrajectory* out);

// --- Scene and options ----------------------------------------------------------------------

absl::StatusOr<SceneIn> SceneFromProto(const v1::PlanningScene& scene, absl::string_view field,
                                       const ConvertContext& context);
/// Options without the stop predicate (the service sets it from the call). timeout_s is copied
/// as given (0: the service chooses the budget from the call's deadline).
absl::StatusOr<PlanningOptions> PlanningOptionsFromProto(const v1::PlanningOptions& options,
                                                         absl::string_view field);
absl::StatusOr<CartesianOptions> CartesianOptionsFromProto(const v1::CartesianOptions& options,
                                                           absl::string_view field);

// --- Requests -------------------------------------------------------------------------------

absl::StatusOr<PlanToJointsRequest> PlanToJointsFromProto(const v1::PlanToJointsRequest& request,
                                                          const ConvertContext& context);
absl::StatusOr<PlanToPoseRequest> PlanToPoseFromProto(const v1::PlanToPoseRequest& request,
                                                      const ConvertContext& context);
absl::StatusOr<PlanCartesianRequest> PlanCartesianFromProto(const v1::PlanCartesianRequest& request,
                                                            const ConvertContext& context);
absl::StatusOr<PlanPickRequest> PlanPickFromProto(const v1::PlanPickRequest& request,
                                                  const ConvertContext& context);
absl::StatusOr<PlanPlaceRequest> PlanPlaceFromProto(const v1::PlanPlaceRequest& request,
                                                    const ConvertContext& context);
absl::StatusOr<ComputeIkRequest> ComputeIkFromProto(const v1::ComputeIkRequest& request,
                                                    const ConvertContext& context);
absl::StatusOr<CheckTrajectoryRequest> CheckTrajectoryFromProto(
    const v1::CheckTrajectoryRequest& request, const ConvertContext& context);

// --- Results --------------------------------------------------------------------------------

v1::PlanOutcome OutcomeToProto(Outcome outcome);
/// "success", "no_ik", ... (the PlanOutcome name without its prefix, lower case): metric labels.
const char* OutcomeLabel(Outcome outcome);
void ContactToProto(const Contact& contact, double time_s, v1::Contact* out);
/// Every field of MotionPlan.
void PlanToProto(const Plan& plan, v1::MotionPlan* out);
void ComputeIkResultToProto(const ComputeIkResult& result, v1::ComputeIkResponse* out);
void CheckTrajectoryResultToProto(const CheckTrajectoryResult& result,
                                  v1::CheckTrajectoryResponse* out);

namespace internal {

/// An attached object (scene.attached[i], or the part of a pick goal). Its id must be new in
/// `ids` (the ids of the scene's objects and attached objects so far), and is added.
absl::StatusOr<AttachedIn> AttachedFromProto(const v1::AttachedObject& attached,
                                             const std::string& field,
                                             const ConvertContext& context,
                                             std::set<std::string>* ids);

}  // namespace internal

}  // namespace cell::motion
