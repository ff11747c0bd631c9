#pragma once
// Conversions between the simulator's API messages (cell.robot.v1, cell.sim.v1, cell.common.v1)
// and the core's value types (sim/core/sim_types.h), with the validation of everything that
// came from the network and that the core does not check itself. Errors are INVALID_ARGUMENT
// naming the field and the value (NOT_FOUND for unknown ids where the API says so,
// UNIMPLEMENTED for valid requests the simulator cannot honour yet).
//
// Frames and units as in cell/common/v1/geometry.proto. Thread safety: free functions.

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "Eigen/Core"
#include "Eigen/Geometry"
#include "absl/status/statusor.h"
#include "absl/strings/string_view.h"
#include "cell/common/v1/geometry.pb.h"
#include "cell/common/v1/joints.pb.h"
#include "cell/common/v1/safety.pb.h"
#include "cell/common/v1/sensors.pb.h"
#include "cell/robot/v1/robot.pb.h"
#include "cell/sim/v1/faults.pb.h"
#include "cell/sim/v1/sim.pb.h"
#include "services/common/model/cell_description.h"
#include "services/common/model/part_library.h"
#include "services/common/model/robot_model.h"
#include "sim/core/controller.h"
#include "sim/core/sim_types.h"
#include "sim/core/trajectory.h"

namespace cell::sim {

/// Id of the robot's only camera (eye-in-hand, on the flange).
inline constexpr char kWristCameraId[] = "wrist";
/// Name of the camera's and the gripper's mount frame in the APIs.
inline constexpr char kFlangeFrame[] = "flange";
/// Metres per unit of IMAGE_ENCODING_DEPTH_U16_MM images.
inline constexpr double kDepthScaleU16 = 0.001;

// --- Geometry and time ----------------------------------------------------------------------

/// X_AB from a Pose; `field` names it in errors. Quaternions within 1e-3 of unit norm are
/// normalized, others (the all-zero default too) and non-finite values are INVALID_ARGUMENT.
absl::StatusOr<Eigen::Isometry3d> PoseFromProto(const common::v1::Pose& pose,
                                                absl::string_view field);
void PoseToProto(const Eigen::Isometry3d& X_AB, common::v1::Pose* out);
/// Robot (sim) time and the wall clock now.
void StampToProto(double robot_time_s, common::v1::Stamp* out);

// --- Robot model ----------------------------------------------------------------------------

/// The gripper's joints: the limits file's "gripper" group, or "finger_left" without one.
bool IsGripperJoint(const model::RobotModel& robot, const std::string& joint);
/// Indices into RobotModel::actuated_joints() of the arm and waist joints (all but the
/// gripper's), the joints of every JointState and trajectory of the Robot API.
std::vector<int> ArmJointIndices(const model::RobotModel& robot);
/// The link the wrist camera and the gripper are mounted on ("flange" in the APIs): a link
/// named "flange", else the first link above "camera_optical" whose joint moves.
std::string FlangeLink(const model::RobotModel& robot);
/// X_flange_frame of a frame rigidly attached to the flange (e.g. "tcp", "camera_optical").
Eigen::Isometry3d FlangeToFrame(const model::RobotModel& robot, const std::string& frame);
/// Hex SHA-256 of the concatenated contents of `paths`; NOT_FOUND for an unreadable file.
absl::StatusOr<std::string> Sha256OfFiles(const std::vector<std::string>& paths);

/// Joints, gripper, stations and safe pose of the static robot description (cameras, digest
/// and timing are filled by the caller).
void RobotDescriptionToProto(const model::RobotModel& robot, const model::CellDescription& cell,
                             robot::v1::GetRobotInfoResponse* out);

// --- State ----------------------------------------------------------------------------------

common::v1::SafetyStatus SafetyStatusOf(const SafetySnapshot& safety);
void SafetyStateToProto(const SafetySnapshot& safety, double sim_time,
                        common::v1::SafetyState* out);
/// JointState of the arm joints from full actuated vectors (`temperature` may be empty).
void ArmJointStateToProto(const model::RobotModel& robot, const Eigen::VectorXd& q,
                          const Eigen::VectorXd& qd, const Eigen::VectorXd& tau,
                          const Eigen::VectorXd& temperature, double sim_time,
                          common::v1::JointState* out);
/// `trajectory_id` and `dynamics_model_id` are the adapter's records (the snapshot has none).
/// The payload's mass comes from the snapshot.
void RobotStateToProto(const RobotSnapshot& snapshot, const model::RobotModel& robot,
                       const std::string& trajectory_id, const std::string& dynamics_model_id,
                       uint64_t sequence, robot::v1::RobotState* out);

// --- Motion ---------------------------------------------------------------------------------

/// The trajectory as the core takes it, after the checks the core leaves to the adapter
/// (accelerations within the limits). Names, counts, NaN, positions, velocities and times are
/// checked by the core (ValidateTrajectory).
absl::StatusOr<JointTrajectory> TrajectoryFromProto(const common::v1::JointTrajectory& trajectory,
                                                    const model::RobotModel& robot);
/// Id, speed scaling (0 → 1), tolerances, feedforward, progress rate (0 → 50 Hz).
/// UNIMPLEMENTED for `compliance` (the simulator tracks stiffly).
absl::StatusOr<ExecutionOptions> ExecutionOptionsFromProto(
    const robot::v1::ExecuteTrajectoryRequest& request);
void ProgressToProto(const ExecutionProgress& progress, robot::v1::ExecuteTrajectoryProgress* out);

absl::StatusOr<GripperCommand> GripperCommandFromProto(const robot::v1::GripperRequest& request);
void GripperResultToProto(const GripperResult& result, robot::v1::GripperResponse* out);
void WalkResultToProto(const WalkResult& result, const std::string& message, double sim_time,
                       robot::v1::WalkResponse* out);

/// The identified friction model per actuated joint (RobotModel order), or nullopt when the
/// request removes it. Joints without an entry keep their nominal (URDF) damping.
absl::StatusOr<std::optional<std::vector<JointFrictionModel>>> DynamicsModelFromProto(
    const robot::v1::SetDynamicsModelRequest& request, const model::RobotModel& robot);
/// The declared payload, or nullopt for mass 0 (no payload). INVALID_ARGUMENT for an
/// inertia_com of other than 0 or 6 values, or p_tcp_com/inertia_com given with mass 0; the
/// values themselves are checked by RobotSim::SetPayload.
absl::StatusOr<std::optional<Payload>> PayloadFromProto(
    const robot::v1::SetPayloadRequest& request);

// --- Camera ---------------------------------------------------------------------------------

/// UNSPECIFIED → DEPTH_F32_M; INVALID_ARGUMENT naming `depth_encoding` for non-depth values.
absl::StatusOr<common::v1::ImageEncoding> DepthEncodingFromProto(common::v1::ImageEncoding e);
void IntrinsicsToProto(const CameraModel& camera, common::v1::CameraIntrinsics* out);
/// Intrinsics and Brown-Conrady (or no) distortion; `base` supplies the depth range.
absl::StatusOr<CameraModel> IntrinsicsFromProto(const common::v1::CameraIntrinsics& intrinsics,
                                                const CameraModel& base, absl::string_view field);
void CameraCalibrationToProto(const CameraModel& camera, const Eigen::Isometry3d& X_flange_C,
                              common::v1::CameraCalibration* out);
/// The frame of a capture: colour RGB8 (unless depth_only), depth as float metres (NaN holes)
/// or uint16 millimetres (0 holes, depth_scale 0.001), nominal intrinsics and X_base_camera,
/// X_base_flange and the joint state at exposure.
void RgbdFrameToProto(const RgbdCapture& capture, const model::RobotModel& robot,
                      common::v1::ImageEncoding depth_encoding, bool depth_only, uint64_t frame_id,
                      common::v1::RgbdFrame* out);

// --- Machine IO -----------------------------------------------------------------------------

robot::v1::DoorState DoorStateToProto(DoorMotion door);
robot::v1::MachiningState MachiningStateToProto(Machining machining);
void ConveyorStateToProto(const MachineSnapshot& machine, double belt_speed,
                          robot::v1::ConveyorState* out);

// --- SimControl -----------------------------------------------------------------------------

/// Seed, randomization (preset plus overrides; `configured` is the preset CONFIG), parts and
/// start station. INVALID_ARGUMENT naming the field; NOT_FOUND naming `start_station_id`.
/// `effective` receives the randomization the episode will use.
absl::StatusOr<ResetCommand> ResetCommandFromProto(const sim::v1::ResetRequest& request,
                                                   const RandomizationConfig& configured,
                                                   const model::PartLibrary& parts,
                                                   const model::CellDescription& cell,
                                                   RandomizationConfig* effective);
/// The randomization as YAML with the keys of sim/config/randomization.yaml.
std::string RandomizationYaml(const RandomizationConfig& config);

/// Type, parameters (which must match the type) and timing. NOT_FOUND naming `camera_id` or
/// `joint_name` for unknown ones.
absl::StatusOr<FaultCommand> FaultFromProto(const sim::v1::InjectFaultRequest& request,
                                            const model::RobotModel& robot);

absl::StatusOr<TimeMode> TimeModeFromProto(const sim::v1::SetTimeModeRequest& request);
sim::v1::TimeMode TimeModeToProto(TimeMode mode);

/// Parts with location and stage, counts per location, base poses, the true camera
/// (X_flange_C_true: its true mounting), collisions. `machining_running` marks the part in
/// the fixture as MACHINING.
void GroundTruthToProto(const GroundTruth& truth, bool machining_running,
                        const Eigen::Isometry3d& X_flange_C_true,
                        sim::v1::GetGroundTruthResponse* out);

namespace internal {

/// Index of `name` in `names`, -1 when absent.
int IndexOf(const std::vector<std::string>& names, const std::string& name);
/// INVALID_ARGUMENT "<field> = <value> is not finite" for NaN and infinities.
absl::Status CheckFinite(absl::string_view field, double value);

}  // namespace internal
}  // namespace cell::sim
