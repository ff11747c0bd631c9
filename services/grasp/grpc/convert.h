#pragma once
// Conversions between the grasp API messages (cell.grasp.v1, with cell.perception.v1 parts and
// cell.common.v1 geometry) and the grasp core's value types (services/grasp/core), with the
// validation of everything malformed at the message level before the core sees it. Every error
// is INVALID_ARGUMENT naming the proto field path and the value, e.g.
// "parts[2].part_type = 'foo' is not in the part library (it has bracket, flange)":
//   - PlanGrasps: at least one part; each with an instance id (unique), a part type of the
//     library, x_base_part set, finite, a unit quaternion (within kUnitQuaternionTolerance,
//     then normalized), pickability in [0, 1], finite non-negative pose deviations; target ids
//     naming parts, none twice; the scene cloud in frame "base" (or ""), its byte arrays of
//     num_points' length, finite points, and not empty when options.model_free_fallback needs
//     it; the gripper set (a configured gripper_id, or a model with a palm and a finger that
//     ValidateGripper accepts); the bin set with x_base_bin, positive inner sizes and wall
//     thickness, a non-negative clearance; a known station_id (when the cell is known); start
//     and carry_posture with parallel finite arrays; when reachability runs, scene.x_world_base
//     set and scene.occupancy unset (the planner adds the scene cloud); options in range.
//   - PlanPlacement: a part type of the library, x_tcp_part set and valid, grasp_width finite,
//     >= 0 and within the gripper's stroke, the target set (fixture: the cell's fixture id and
//     x_base_fixture; conveyor: x_base_conveyor and a release height in [0, kMaxDistance]), the
//     gripper as above, options in range, scene.x_world_base when reachability runs.
//
// Frames and units as in cell/common/v1/geometry.proto: every pose and cloud is in the robot
// base frame B. Thread safety: free functions.

#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include "Eigen/Geometry"
#include "absl/status/statusor.h"
#include "absl/strings/string_view.h"
#include "cell/common/v1/geometry.pb.h"
#include "cell/common/v1/joints.pb.h"
#include "cell/common/v1/sensors.pb.h"
#include "cell/grasp/v1/grasp.pb.h"
#include "cell/grasp/v1/gripper.pb.h"
#include "cell/grasp/v1/placement.pb.h"
#include "cell/perception/v1/detection.pb.h"
#include "services/common/model/cell_description.h"
#include "services/common/model/part_library.h"
#include "services/common/model/robot_model.h"
#include "services/grasp/core/grasp_types.h"
#include "services/grasp/core/placement.h"
#include "services/grasp/core/planner.h"

namespace cell::grasp {

/// Largest allowed | |q| - 1 | of a request quaternion (as the motion and perception adapters).
/// Quaternions within it are normalized; others, the all-zero default included, are refused.
inline constexpr double kUnitQuaternionTolerance = 1e-3;
/// Largest GraspOptions.max_grasps.
inline constexpr uint32_t kMaxGrasps = 1000;
/// Largest GraspOptions.max_rejected_reported.
inline constexpr uint32_t kMaxRejectedReported = 10000;
/// Largest approach, lift, retreat distance and release height or margin of a request, m.
inline constexpr double kMaxDistance = 1.0;

/// What request conversion checks against: the service's immutable model.
struct ConvertContext {
  const model::PartLibrary* parts = nullptr;                 ///< required
  const std::map<std::string, Gripper>* grippers = nullptr;  ///< configured, by name; may be null
  const model::CellDescription* cell = nullptr;  ///< stations and fixture; null: not checked
  /// The robot (forward kinematics of the carry posture) and the configured carry posture
  /// (actuated order); null: no carry orientation for the slip check.
  const model::RobotModel* robot = nullptr;
  const Eigen::VectorXd* carry_default = nullptr;
  std::string tcp_link = "tcp";  ///< the gripper's TCP frame in the robot model
};

/// The TCP's orientation in the carry posture: the configured one (context.carry_default; else
/// the request's start state) with the request's carry_posture joints (by name) over it, by the
/// robot's forward kinematics of context.tcp_link; none without a robot or a posture.
/// INVALID_ARGUMENT naming carry_posture.names[i] for a joint the robot does not have.
absl::StatusOr<std::optional<Eigen::Matrix3d>> CarryOrientation(
    const common::v1::JointState& posture, const common::v1::JointState& start,
    const ConvertContext& context);

// --- Geometry -------------------------------------------------------------------------------

/// X_AB from a Pose. `field` names it in errors ("parts[0].x_base_part").
absl::StatusOr<Eigen::Isometry3d> PoseFromProto(const common::v1::Pose& pose,
                                                absl::string_view field);
/// As PoseFromProto, with INVALID_ARGUMENT "<field> is unset" when `has` is false.
absl::StatusOr<Eigen::Isometry3d> RequiredPoseFromProto(bool has, const common::v1::Pose& pose,
                                                        absl::string_view field);
void PoseToProto(const Eigen::Isometry3d& X_AB, common::v1::Pose* out);

/// Gripper shapes: box, sphere, cylinder, and a capsule as its exact union of a cylinder and
/// two spheres; meshes are refused (the gripper checks use primitives). `field` names the
/// repeated field ("gripper.model.palm").
absl::StatusOr<std::vector<model::PlacedShape>> ShapesFromProto(
    const google::protobuf::RepeatedPtrField<common::v1::PlacedShape>& shapes,
    absl::string_view field);
void ShapesToProto(const std::vector<model::PlacedShape>& shapes,
                   google::protobuf::RepeatedPtrField<common::v1::PlacedShape>* out);

/// The scene cloud (positions and labels; normals and colours are not used). `field` names it.
absl::StatusOr<SceneCloud> SceneCloudFromProto(const common::v1::PointCloud& cloud,
                                               absl::string_view field);
/// Packed float32 / uint32 little-endian, frame "base".
void SceneCloudToProto(const SceneCloud& cloud, common::v1::PointCloud* out);

/// Parallel, finite arrays (names, positions, velocities when given); names are the motion
/// service's to check.
absl::Status CheckJointState(const common::v1::JointState& state, absl::string_view field);

// --- Gripper, bin, parts --------------------------------------------------------------------

/// A full gripper model, validated by ValidateGripper under `field` ("gripper.model"). The pad
/// is the first finger shape: pad_center_z is its centre's z in L (which has T's orientation).
absl::StatusOr<Gripper> GripperFromProto(const v1::GripperModel& model, absl::string_view field);
void GripperToProto(const Gripper& gripper, v1::GripperModel* out);
/// The gripper of a request: gripper_id resolved among the configured grippers, or the model.
absl::StatusOr<Gripper> GripperSelectionFromProto(bool has, const v1::GripperSelection& selection,
                                                  absl::string_view field,
                                                  const ConvertContext& context);
absl::StatusOr<Bin> BinFromProto(bool has, const v1::BinModel& bin, absl::string_view field);
void BinToProto(const Bin& bin, v1::BinModel* out);
/// A detected part; pickable when perception's rejection is NONE (or unset).
absl::StatusOr<PartIn> PartInFromProto(const perception::v1::PartInstance& part,
                                       absl::string_view field, const ConvertContext& context);
/// The fields PartIn keeps; a part that is not pickable gets rejection LOW_SCORE (PartIn keeps
/// no reason).
void PartInToProto(const PartIn& part, perception::v1::PartInstance* out);

// --- Requests -------------------------------------------------------------------------------

/// Everything of PlanGrasps but `reachability` and `stop` (the service sets them from the call
/// and options.skip_reachability).
absl::StatusOr<PlanGraspsIn> PlanGraspsFromProto(const v1::PlanGraspsRequest& request,
                                                 const ConvertContext& context);
/// Everything of PlanPlacement but `reachability`; request.part points into context.parts.
absl::StatusOr<GraspPlanner::PlacementIn> PlanPlacementFromProto(
    const v1::PlanPlacementRequest& request, const ConvertContext& context);

// --- Results --------------------------------------------------------------------------------

v1::RejectionReason RejectionToProto(Rejection rejection);
/// "collision_bin_wall", "unreachable", ...: metric labels.
std::string RejectionLabel(Rejection rejection);
v1::GraspSource SourceToProto(Source source);
/// "annotation", "model_sampled", "model_free": metric labels.
const char* SourceLabel(Source source);

/// One returned grasp, id "g<index>"; `close_speed` is the configured closing speed.
void GraspToProto(const Candidate& grasp, int index, double close_speed, v1::Grasp* out);
void RejectedToProto(const Candidate& rejected, v1::RejectedGrasp* out);
/// Every field of the response.
void PlanGraspsOutToProto(const PlanGraspsOut& result, double close_speed,
                          v1::PlanGraspsResponse* out);
/// Every field of the response but planning_time_s (the service measures it).
void PlacementOutToProto(const PlacementOut& result, v1::PlanPlacementResponse* out);

}  // namespace cell::grasp
