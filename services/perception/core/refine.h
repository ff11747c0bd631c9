#pragma once
// ICP refinement of a pose hypothesis: point-to-plane ICP (Chen & Medioni 1992; Low 2004's
// linearization) of the model's camera-facing points against the prepared scene, with a
// correspondence distance that shrinks geometrically from `max_correspondence` to
// `final_correspondence` over the first half of the iterations. The threshold applies to the
// point-to-plane distance; the nearest scene point is searched within max(threshold,
// scene.voxel), since on a voxelized scene the right neighbour can be a voxel away along the
// surface. Correspondences whose normals differ by more than 37° are dropped. The scene
// points near the hypothesis are copied into a small grid once per call.
//
// Units metres; model in P, scene in S, poses X_SP.
// Thread safety: pure function.

#include "Eigen/Geometry"
#include "services/perception/core/cloud.h"
#include "services/perception/core/pose_estimator.h"

namespace cell::perception {

struct IcpParams {
  int max_iterations = 30;
  float max_correspondence = 0.010f;    ///< m, first iteration
  float final_correspondence = 0.003f;  ///< m, last iterations
  /// Model points whose normal faces away from the camera (n · (viewpoint - p) <= 0) are left
  /// out: the camera cannot have seen them.
  bool visible_side_only = true;
  double convergence_translation = 1e-5;  ///< m per iteration
  double convergence_rotation = 1e-5;     ///< rad per iteration
};

struct IcpResult {
  Eigen::Isometry3d X_SP = Eigen::Isometry3d::Identity();
  double rmse = 0.0;   ///< m, over the final inliers (point-to-plane)
  int inliers = 0;     ///< model points within final_correspondence (point-to-plane) of the scene
  int candidates = 0;  ///< model points considered (camera-facing)
  int iterations = 0;
  bool converged = false;
  /// 6x6 information matrix J^T J of the last iteration (rotation first), for uncertainty.
  Eigen::Matrix<double, 6, 6> information = Eigen::Matrix<double, 6, 6>::Zero();
};

IcpResult RefineIcp(const Cloud& model_P, const PreparedScene& scene,
                    const Eigen::Isometry3d& X_SP_initial, const IcpParams& params);

}  // namespace cell::perception
