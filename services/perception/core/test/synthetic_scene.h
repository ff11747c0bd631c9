#pragma once
// Synthetic scenes for the pose tests: meshes sampled area-uniformly, seen from a pinhole
// camera through a z-buffer of densely sampled surface points (only what the camera sees).

#include <cstdint>
#include <random>
#include <vector>

#include "Eigen/Geometry"
#include "services/common/model/shapes.h"
#include "services/perception/core/cloud.h"
#include "services/perception/core/pose_estimator.h"
#include "services/perception/core/refine.h"

namespace cell::perception::testing {

/// `count` points area-uniformly on the mesh with the faces' (outward) normals.
Cloud SampleMesh(const model::TriangleMesh& mesh, int count, uint32_t seed);

/// The largest distance between two vertices (brute force over the convex-hull-free set).
double MeshDiameter(const model::TriangleMesh& mesh);

struct SceneObject {
  const Cloud* dense_P = nullptr;  ///< densely sampled surface in its own frame
  Eigen::Isometry3d X_CP = Eigen::Isometry3d::Identity();  ///< pose in the camera frame
};

struct Camera {
  int width = 640, height = 480;
  double fx = 525.0, fy = 525.0, cx = 319.5, cy = 239.5;
};

/// The visible points (camera frame C, z forward) of the objects: each sample occludes
/// `splat`×`splat` pixels; a pixel shows the nearest unoccluded sample projecting into it, as
/// the point where its ray meets the sample's tangent plane, plus Gaussian depth noise `noise`.
Cloud RenderVisible(const std::vector<SceneObject>& objects, const Camera& camera, int splat,
                    double noise, std::mt19937* rng);

/// A square of side `size` (m) in the plane z = 0 of its frame, normal +z, `count` points.
Cloud SamplePlane(double size, int count, uint32_t seed);

/// The largest distance between two points (brute force).
double CloudDiameter(const std::vector<Eigen::Vector3f>& points);

/// ICP of the first `screen` hypotheses for `screen_iterations`, then a full ICP of the one
/// with the most inliers; returns false when there is no hypothesis.
bool RefineBest(const Cloud& model_P, const PreparedScene& scene,
                const std::vector<PoseHypothesis>& hypotheses, int screen, int screen_iterations,
                IcpResult* best);

/// ADD-S (mean closest-point distance between the model under the two poses), m.
double AddS(const Cloud& model_P, const Eigen::Isometry3d& X_a, const Eigen::Isometry3d& X_b);

/// Uniform random rotation (Shoemake).
Eigen::Matrix3d RandomRotation(std::mt19937* rng);

}  // namespace cell::perception::testing
