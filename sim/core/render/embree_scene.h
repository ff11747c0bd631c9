#pragma once
// The Embree side of the renderer: one device, one bottom-level scene (static, high-quality
// BVH) per object holding its triangle geometry, and a top-level scene of instances (dynamic,
// low build quality) whose transforms SetPose updates; the top level is rebuilt lazily before a
// frame when something moved, appeared or disappeared. Instance geometry ids equal object ids.
// Internal to sim/core/render.
//
// Thread safety: not thread-safe; Commit() must precede concurrent ray queries on scene().

#include <embree3/rtcore.h>

#include <memory>
#include <vector>

#include "Eigen/Core"
#include "Eigen/Geometry"
#include "absl/status/statusor.h"
#include "services/common/model/shapes.h"
#include "sim/core/render/perlin.h"
#include "sim/core/render/renderer.h"

namespace cell::sim::internal {

struct SceneObject {
  // Geometry in the object's frame, as given (vertex normals empty when not known).
  std::vector<Eigen::Vector3f> vertices;
  std::vector<Eigen::Vector3i> triangles;
  std::vector<Eigen::Vector3f> face_normals;
  std::vector<Eigen::Vector3f> vertex_normals;
  Eigen::Isometry3d X_W_object = Eigen::Isometry3d::Identity();
  bool visible = true;
  Surface surface;
  std::unique_ptr<StainNoise> stain_noise;
  float stain_threshold = 0.0f;  ///< Fbm above this is stained (+inf: no stains)
  RTCScene blas = nullptr;
  RTCGeometry instance = nullptr;
};

class EmbreeScene {
 public:
  /// INTERNAL when Embree cannot create its device (the message carries Embree's error).
  static absl::StatusOr<std::unique_ptr<EmbreeScene>> Create(int threads);
  ~EmbreeScene();
  EmbreeScene(const EmbreeScene&) = delete;
  EmbreeScene& operator=(const EmbreeScene&) = delete;

  absl::StatusOr<int> Add(const model::TriangleMesh& mesh, const Surface& surface);
  void SetPose(int id, const Eigen::Isometry3d& X_W_object);
  void SetVisible(int id, bool visible);
  void SetSurface(int id, const Surface& surface);

  /// Rebuilds the top level if needed; returns the scene to trace.
  RTCScene Commit();
  const std::vector<std::unique_ptr<SceneObject>>& objects() const { return objects_; }

 private:
  EmbreeScene() = default;
  absl::Status DeviceStatus(const char* what) const;

  RTCDevice device_ = nullptr;
  RTCScene top_ = nullptr;
  bool dirty_ = true;
  std::vector<std::unique_ptr<SceneObject>> objects_;
};

/// INVALID_ARGUMENT naming the field for a surface outside its documented ranges.
absl::Status ValidateSurface(const Surface& surface);
/// The surface with every field clamped into its range (NaN fields take the default).
Surface ClampSurface(const Surface& surface);

}  // namespace cell::sim::internal
