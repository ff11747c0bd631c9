#pragma once
// Internal: the robot's companion limits file (limits.yaml), read for RobotModel::Load.
//
//   joints:        # every actuated joint, nothing else
//     <name>: {acceleration: rad/s² or m/s², jerk: rad/s³ or m/s³}
//   groups:        # planning groups, actuated joints only
//     <group>: [<joint>, ...]
//   named_poses:   # every actuated joint, inside its position limits
//     <pose>: {<joint>: value, ...}
//
// Thread safety: free function.

#include <map>
#include <string>
#include <vector>

#include "Eigen/Core"
#include "absl/status/statusor.h"
#include "services/common/model/robot_model.h"

namespace cell::model::internal {

struct LimitsFile {
  std::map<std::string, std::pair<double, double>> acceleration_jerk;  ///< by joint
  std::map<std::string, double> armature;                              ///< by joint, when given
  std::map<std::string, std::vector<std::string>> groups;
  std::map<std::string, Eigen::VectorXd> named_poses;  ///< over `actuated`, in that order
};

/// `joints` are the model's joints (for limits and for naming mimic joints in errors);
/// `actuated` their actuated subset in q order.
absl::StatusOr<LimitsFile> ReadLimitsFile(const std::string& path, const std::vector<Joint>& joints,
                                          const std::vector<std::string>& actuated);

}  // namespace cell::model::internal
