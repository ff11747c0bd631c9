#pragma once
// Inputs of the `pose` suite: model and scene clouds from files, the reference pose, and the
// small geometry the suite needs around them (mesh sampling, diameter, ADD-S).
//   .pcd  pcl::io::loadPCDFile, organized or not, NaN points dropped, normals when present,
//         viewpoint = the file's sensor origin
//   .ply  a mesh (faces) is sampled like .stl/.obj; a point PLY is read with PCL like a .pcd
//   .stl, .obj (models only) area-uniform surface samples with the faces' normals
// Units: metres, as in the files.

#include <memory>
#include <string>
#include <vector>

#include "Eigen/Geometry"
#include "absl/status/statusor.h"
#include "services/perception/core/cloud.h"

namespace cell::bench::pose {

struct LoadedCloud {
  perception::Cloud cloud;  ///< normals empty when the file has none
  Eigen::Vector3f viewpoint = Eigen::Vector3f::Zero();
  bool from_mesh = false;  ///< sampled from a mesh (closed surface, outward normals)
};

/// INVALID_ARGUMENT naming `option` for a missing or unreadable file, an unsupported extension
/// (meshes .stl/.obj only when `allow_mesh_only_formats`) or a cloud of fewer than 10 points.
absl::StatusOr<LoadedCloud> LoadCloudFile(const std::string& path, const std::string& option,
                                          bool allow_mesh_only_formats);

/// A 4x4 rigid transform, 16 numbers in row order (whitespace or commas). INVALID_ARGUMENT
/// naming --reference when unreadable or not rigid.
absl::StatusOr<Eigen::Isometry3d> LoadReference(const std::string& path);

/// Largest distance between two points (exact up to 4000 points, else over an even subset).
double Diameter(const std::vector<Eigen::Vector3f>& points);

/// ADD-S over fixed model points p (model frame): mean over p of min over q of
/// |X_a p - X_b q|, m. Built once per model (a kd-tree over the points).
class AddSMetric {
 public:
  explicit AddSMetric(const std::vector<Eigen::Vector3f>& model_P);
  ~AddSMetric();
  double operator()(const Eigen::Isometry3d& X_a, const Eigen::Isometry3d& X_b) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace cell::bench::pose
