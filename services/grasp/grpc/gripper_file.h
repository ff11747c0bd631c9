#pragma once
// Grippers defined in the service's configuration (key `grippers_file`) besides the robot's own
// one read from its URDF: a YAML file
//   grippers:
//     - name: parallel_85                       # unique, the GripperSelection.gripper_id
//       width_min: 0.0                          # m
//       width_max: 0.085                        # m
//       force_max: 100                          # N
//       speed_max: 0.1                          # m/s
//       x_flange_tcp: {xyz: [0, 0, 0.15], rpy: [0, 0, 0]}
//       palm: [{type: box, size: [0.07, 0.13, 0.07], pose: {xyz: [0, 0, -0.07]}}]   # in T
//       finger: [{type: box, size: [0.02, 0.012, 0.07], pose: {xyz: [0, 0.006, -0.015]}}]  # in L
//       pad_length: 0.07                        # m, along T's z
//       pad_width: 0.02                         # m, along T's x
//       pad_center_z: -0.015                    # optional, m; default the first finger shape's z
//       friction_coefficient: 0                 # optional; 0 = the part material's
// Shapes as in cell.yaml (box, cylinder, sphere; meshes are refused by ValidateGripper). Every
// gripper is validated (grasp::ValidateGripper, naming "grippers[i].<key>").
//
// Thread safety: free functions.
#include <string>
#include <vector>

#include "absl/status/statusor.h"
#include "services/grasp/core/grasp_types.h"

namespace cell::grasp {

/// INVALID_ARGUMENT naming the key path and line for anything malformed or a name used twice;
/// NOT_FOUND when the file does not exist.
absl::StatusOr<std::vector<Gripper>> LoadGrippersFile(const std::string& path);

}  // namespace cell::grasp
