#pragma once
// The parallel-jaw gripper: validation of a model from a request, the robot's own gripper read
// from its URDF (one description for the simulator, the planner and grasp planning), and the
// gripper's shapes placed at a TCP pose and opening (grasp_types.h for the frames).
#include <string>
#include <vector>

#include "Eigen/Geometry"
#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "services/common/model/robot_model.h"
#include "services/grasp/core/grasp_types.h"

namespace cell::grasp {

/// INVALID_ARGUMENT naming `field` + ".width_max" etc. for: empty name, width_min < 0,
/// width_max <= width_min, force_max <= 0, speed_max <= 0, no palm or no finger shape,
/// non-positive shape sizes, non-finite poses, pad_length or pad_width <= 0, friction < 0.
absl::Status ValidateGripper(const Gripper& gripper, const std::string& field);

struct GripperFromRobotOptions {
  std::string name = "parallel_90";
  std::string flange_link = "arm_link_7";
  std::string tcp_link = "tcp";
  /// The actuated finger joint (prismatic; its child is the left finger link, its frame the
  /// finger's contact face at opening 0). The jaw gap is 2 q.
  std::string finger_joint = "finger_left";
  /// Links rigidly attached to the hand whose collision shapes form the palm and housing.
  std::vector<std::string> housing_links = {"palm", "camera_link"};
  double friction_coefficient = 0.0;  ///< 0: the part material's
};

/// Reads the gripper from the robot: stroke 2·(finger upper limit), force from the finger
/// joint's effort, speed from its velocity limit (×2, both jaws), X_flange_tcp, housing shapes
/// in T, finger shapes in L, the pad (length along T z, width along T x, centre) from the
/// finger's collision box. NOT_FOUND naming the link or joint when missing.
absl::StatusOr<Gripper> GripperFromRobot(const model::RobotModel& robot,
                                         const GripperFromRobotOptions& options = {});

/// The gripper's shapes at a TCP pose X_A_T and opening `width` (between the pads), in A.
struct PlacedGripper {
  std::vector<model::PlacedShape> palm;   ///< X_A_shape
  std::vector<model::PlacedShape> left;   ///< X_A_shape
  std::vector<model::PlacedShape> right;  ///< X_A_shape (mirrored finger)
};
PlacedGripper PlaceGripper(const Gripper& gripper, const Eigen::Isometry3d& X_A_T, double width);

/// X_T_L: the left finger frame at opening `width` (right: y → -y, see PlaceGripper).
Eigen::Isometry3d LeftFingerPose(const Gripper& gripper, double width);

}  // namespace cell::grasp
