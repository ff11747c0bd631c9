#pragma once
// The `pose` suite's library baselines, each set up as its own example does:
//  pcl_ppf     PCL's apps/src/ppf_object_recognition.cpp: scene planes of >= 50000 points
//              removed (RANSAC, 0.05 m, 1000 iterations), voxel grid 0.02 m and normals
//              (radius 0.05 m) on model and scene, PPFEstimation + PPFHashMapSearch(12°,
//              0.05 m) on the model, PPFRegistration (scene reference sampling rate 10,
//              clustering 0.2 m / 30°), then pcl::IterativeClosestPoint on the result (max
//              correspondence 0.02 m = one leaf, 50 iterations). (A voxel of 0.01 m with
//              0.05 m clustering took over 15 minutes per trial on PCL's milk scene.)
//  opencv_ppf  OpenCV's ppf_load_match sample: computeNormalsPC3d (6 neighbours) on model and
//              scene, PPF3DDetector(0.025, 0.05) trained on the model, match(scene, 1/40, 0.05),
//              ICP(100, 0.005, 2.5, 8) on the 2 best poses; the one with the lowest ICP
//              residual is the answer.
// Training (model side) is not timed, like our model building; Run times everything done on
// the scene, including its subsampling and normals. Units metres.

#include <memory>
#include <string>
#include <vector>

#include "Eigen/Geometry"

namespace cell::bench::pose {

struct BaselineResult {
  bool found = false;
  Eigen::Isometry3d X_SM = Eigen::Isometry3d::Identity();  ///< model in the scene
  double ms = 0.0;                                         ///< wall, scene side
  std::string error;                                       ///< library exception, if any
};

class Baseline {
 public:
  virtual ~Baseline() = default;
  /// Trains on the model points (in the model's frame M); `viewpoint_M` orients its normals.
  virtual std::string Train(const std::vector<Eigen::Vector3f>& model_M,
                            const Eigen::Vector3f& viewpoint_M) = 0;
  /// Finds the trained model in the scene (points in S).
  virtual BaselineResult Run(const std::vector<Eigen::Vector3f>& scene_S,
                             const Eigen::Vector3f& viewpoint_S) = 0;
};

/// "pcl_ppf" or "opencv_ppf"; null for another name.
std::unique_ptr<Baseline> MakeBaseline(const std::string& name);

}  // namespace cell::bench::pose
