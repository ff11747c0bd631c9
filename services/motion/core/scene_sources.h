#pragma once
// Where the collision world comes from: the cell description (cell.yaml, the same file the
// simulator builds its Bullet world from, so the planner cannot miss a solid the simulator
// has) and MoveIt planning-scene YAML as MotionBenchMaker writes it (scenes and requests).
//
// Frames: obstacles in the robot's base frame. Units: metres, radians.
// Thread safety: pure functions.

#include <map>
#include <string>
#include <vector>

#include "Eigen/Geometry"
#include "absl/status/statusor.h"
#include "services/common/model/cell_description.h"
#include "services/motion/core/scene_geometry.h"

namespace cell::motion {

/// Every solid of the cell that has shapes, one obstacle per solid named as the solid, in the
/// base frame of a robot standing at X_W_base. The door solid is moved from its closed pose
/// along door.open_direction_W by `door_opening` m (clamped to [0, door.travel], as the
/// simulator does).
std::vector<Obstacle> CellObstacles(const model::CellDescription& cell,
                                    const Eigen::Isometry3d& X_W_base, double door_opening);

/// Parses a MoveIt planning scene (moveit_msgs/PlanningScene as YAML):
/// world.collision_objects[] with id, optional header.frame_id, optional object pose,
/// primitives[] (box [x, y, z]; sphere [radius]; cylinder and cone [height, radius], a cone
/// covered by its cylinder) with primitive_poses[] (relative to the object pose when given);
/// fixed_frame_transforms[] (frames objects may be given in); the robot's pose from
/// robot_state.multi_dof_joint_state (the virtual joint; identity when absent); and
/// allowed_collision_matrix (entry_names / entry_values, default_entry_names /
/// default_entry_values) as allowed pairs. Positions are [x, y, z] or {x, y, z}; orientations
/// [x, y, z, w] or {x, y, z, w} (normalized). A frame_id may be "", the planning frame
/// ("world"), a fixed frame or `base_link` (the robot's root). INVALID_ARGUMENT naming the key
/// path and value (e.g. "world.collision_objects[2].primitives[0].dimensions: cylinder needs
/// [height, radius], got 3 values") for malformed or unsupported content (meshes, planes,
/// octomaps, operations other than ADD).
absl::StatusOr<SceneGeometry> LoadMoveItScene(const std::string& yaml_text,
                                              const std::string& base_link = "");

/// A MoveIt motion plan request (moveit_msgs/MotionPlanRequest YAML) with joint goals.
struct MoveItRequest {
  std::string group;                    ///< group_name
  std::map<std::string, double> start;  ///< start_state.joint_state: joint -> position
  std::map<std::string, double> goal;   ///< goal_constraints[0].joint_constraints
  double allowed_planning_time = 0;     ///< s
};

/// INVALID_ARGUMENT naming the key path for malformed content or goals that are not joint
/// constraints.
absl::StatusOr<MoveItRequest> LoadMoveItRequest(const std::string& yaml_text);

}  // namespace cell::motion
