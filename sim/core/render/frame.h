#pragma once
// One frame of the renderer, band by band (kTile rows): primary rays in 4x4 packets
// (rtcIntersect16, coherent), Perlin stains, shadow rays per light gathered into full packets
// (shadows.h), Lambert + Blinn-Phong shading, colour noise and the hole decision of the sensor
// model. Any thread may take any band; every random draw is keyed by the pixel index, so the
// image does not depend on the thread count. Internal to sim/core/render.
//
// Thread safety: RenderBand may run concurrently for different bands of one FrameInput.

#include <embree3/rtcore.h>

#include <cstdint>
#include <memory>
#include <vector>

#include "Eigen/Core"
#include "sim/core/render/camera_model.h"
#include "sim/core/render/embree_scene.h"
#include "sim/core/render/renderer.h"
#include "sim/core/render/shading.h"
#include "sim/core/render/worker_pool.h"

namespace cell::sim::internal {

constexpr int kTile = 4;  ///< packets are kTile x kTile pixels

/// Unit rays in the optical frame through every pixel, tile by tile in structure-of-arrays
/// form: tile (tx, ty) holds x[16], y[16], z[16] at (ty * tiles_x + tx) * 48, lane
/// k = (v - 4 ty) * 4 + (u - 4 tx); lanes outside the image hold (0, 0, 1).
struct RayTiles {
  int tiles_x = 0, tiles_y = 0;
  std::vector<float> xyz;
};
RayTiles ComputeRayTiles(const CameraModel& camera, WorkerPool& pool);

/// An object's data for one frame, indexed by object id.
struct FrameObject {
  const SceneObject* object = nullptr;
  Eigen::Matrix3f R_WO;
  Eigen::Vector3f albedo, stain_albedo;
  float specular = 0.0f, stain_specular = 0.0f, shininess = 1.0f;
  float stain_threshold = 0.0f;  ///< +inf: no stains
  float inv_stain_scale = 1.0f;
  const FiducialTexture* fiducial = nullptr;  ///< null: no printed marker
  Eigen::Matrix3f R_TO;                       ///< fiducial frame from the object frame
  Eigen::Vector3f p_TO;
  Eigen::Vector3f black_albedo;
};

std::vector<FrameObject> SnapshotObjects(const std::vector<std::unique_ptr<SceneObject>>& objects);

struct FrameInput {
  const CameraModel* camera = nullptr;
  const RayTiles* rays = nullptr;
  Eigen::Matrix3f R_WC;
  Eigen::Vector3f p_WC;
  RTCScene scene = nullptr;
  std::vector<FrameObject> objects;
  std::vector<PreparedLight> lights;
  Eigen::Vector3f ambient;
  const SensorModel* sensor = nullptr;  ///< null: ideal render (no noise, no holes)
  uint64_t seed = 0;
  RgbdImage* image = nullptr;  ///< rgb and object_id are written here
  float* ideal_z = nullptr;    ///< ideal depth along optical z, NaN for misses
  uint8_t* hole = nullptr;     ///< with a sensor: 1 where the sensor drops the depth
};

/// Renders pixel rows [band * kTile, band * kTile + kTile).
void RenderBand(const FrameInput& in, int band);

}  // namespace cell::sim::internal
