#pragma once
// What the collision checker checks the robot against: obstacles, occupancy points, bodies
// attached to the robot, allowed pairs and the search padding. Plain values, built per request
// by the planner from the cell description (scene_sources.h), a MoveIt planning scene or the
// request itself.
//
// Frames: everything is in the robot's base frame (the root link of the RobotModel), i.e. the
// planner has already applied X_world_base⁻¹. Units: metres.
// Thread safety: plain values.

#include <string>
#include <utility>
#include <vector>

#include "Eigen/Core"
#include "Eigen/Geometry"
#include "services/common/model/shapes.h"

namespace cell::motion {

/// A rigid obstacle: shapes placed in the obstacle's frame, the frame placed in the base frame.
struct Obstacle {
  std::string name;  ///< unique among the scene's obstacles, e.g. "fence_post_3", "shelf_top"
  Eigen::Isometry3d X_base_obstacle = Eigen::Isometry3d::Identity();
  std::vector<model::PlacedShape> shapes;  ///< X_obstacle_shape
};

/// A body carried by a robot link (a part in the gripper). It collides with obstacles, with
/// other attached bodies and with every robot link except `link` and `touch_links`.
struct AttachedBody {
  std::string id;  ///< unique, distinct from obstacle and link names
  int link = -1;   ///< index into RobotModel::links()
  Eigen::Isometry3d X_link_body = Eigen::Isometry3d::Identity();
  std::vector<model::PlacedShape> shapes;  ///< X_body_shape
  std::vector<std::string> touch_links;    ///< robot links it may touch (the fingers)
};

struct SceneGeometry {
  std::vector<Obstacle> obstacles;
  /// Occupied points (e.g. a point cloud of the bin's contents), base frame. Each point marks
  /// the voxel that contains it, of the grid with edge `occupancy_resolution` aligned with the
  /// base frame's origin and axes, as a solid box (octomap's convention).
  std::vector<Eigen::Vector3d> occupancy_points;
  double occupancy_resolution = 0.005;  ///< m, > 0 when there are points
  std::vector<AttachedBody> attached;
  /// Pairs whose contact is allowed (ignored). Names are robot links, obstacle names, attached
  /// ids, "occupancy" (all occupancy voxels) or "*" (anything). Order within a pair is free.
  std::vector<std::pair<std::string, std::string>> allowed;
  /// Obstacle inflation for the search (CollisionChecker::IsFreePadded), m, >= 0. IsFree never
  /// pads.
  double padding = 0.0;
};

/// The first contact a check found.
struct Contact {
  std::string link;          ///< robot link name, or an attached body's id
  std::string obstacle;      ///< obstacle name, "occupancy", or a robot link / attached id (self)
  double penetration = 0.0;  ///< m, >= 0 (FCL's penetration depth estimate; 0 when unknown)
};

}  // namespace cell::motion
