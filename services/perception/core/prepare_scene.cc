// PrepareScene: the per-frame scene shared by the estimators, ICP and verification.
#include "services/perception/core/pose_estimator.h"

namespace cell::perception {

PreparedScene PrepareScene(const Cloud& dense_S, float voxel, float grid_cell,
                           const Eigen::Vector3f& viewpoint_S) {
  PreparedScene scene;
  scene.voxel = voxel;
  scene.viewpoint_S = viewpoint_S;
  scene.cloud = VoxelDownsample(dense_S, voxel);
  if (scene.cloud.has_normals()) {
    // Averaged given normals, flipped toward the camera where they face away.
    for (size_t i = 0; i < scene.cloud.size(); ++i) {
      Eigen::Vector3f& n = scene.cloud.normals[i];
      if (n.dot(viewpoint_S - scene.cloud.points[i]) < 0.0f) n = -n;
    }
  } else {
    scene.cloud.normals.clear();
    EstimateNormals(scene.cloud, 2.5f * voxel, viewpoint_S);
  }
  scene.grid = NeighbourGrid(scene.cloud.points, grid_cell);
  return scene;
}

}  // namespace cell::perception
