// CellObstacles; the MoveIt scene and request loaders are in moveit_scene.cc.
#include "services/motion/core/scene_sources.h"

#include <algorithm>
#include <cmath>

namespace cell::motion {

std::vector<Obstacle> CellObstacles(const model::CellDescription& cell,
                                    const Eigen::Isometry3d& X_W_base, double door_opening) {
  const Eigen::Isometry3d X_base_W = X_W_base.inverse();
  std::vector<Obstacle> out;
  for (const model::Solid& solid : cell.solids) {
    if (solid.shapes.empty()) continue;
    Eigen::Isometry3d X_W_solid = solid.X_W_solid;
    if (!cell.door.solid.empty() && solid.name == cell.door.solid) {
      Eigen::Vector3d direction = cell.door.open_direction_W;
      if (direction.norm() > 0) direction.normalize();
      const double opening = std::clamp(std::isfinite(door_opening) ? door_opening : 0.0, 0.0,
                                        std::max(0.0, cell.door.travel));
      X_W_solid = Eigen::Translation3d(direction * opening) * X_W_solid;
    }
    out.push_back({solid.name, X_base_W * X_W_solid, solid.shapes});
  }
  return out;
}

}  // namespace cell::motion
