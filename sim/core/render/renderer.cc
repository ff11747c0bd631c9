#include "sim/core/render/renderer.h"

#include <embree3/rtcore.h>

#include <algorithm>
#include <utility>

#include "absl/strings/str_cat.h"
#include "services/common/core/status_macros.h"
#include "sim/core/render/embree_scene.h"
#include "sim/core/render/frame.h"
#include "sim/core/render/sensor_model.h"
#include "sim/core/render/worker_pool.h"

namespace cell::sim {
namespace {

using internal::EmbreeScene;
using internal::FrameInput;

bool SameRays(const CameraModel& a, const CameraModel& b) {
  return a.width == b.width && a.height == b.height && a.fx == b.fx && a.fy == b.fy &&
         a.cx == b.cx && a.cy == b.cy && a.k1 == b.k1 && a.k2 == b.k2 && a.p1 == b.p1 &&
         a.p2 == b.p2 && a.k3 == b.k3;
}

class EmbreeRenderer final : public Renderer {
 public:
  EmbreeRenderer(std::unique_ptr<EmbreeScene> scene, int threads)
      : scene_(std::move(scene)), pool_(threads) {}

  absl::StatusOr<int> AddObject(const model::TriangleMesh& mesh, const Surface& surface) override {
    return scene_->Add(mesh, surface);
  }
  void SetPose(int id, const Eigen::Isometry3d& X_W_object) override {
    scene_->SetPose(id, X_W_object);
  }
  void SetVisible(int id, bool visible) override { scene_->SetVisible(id, visible); }
  void SetSurface(int id, const Surface& surface) override { scene_->SetSurface(id, surface); }

  RgbdImage Render(const CameraModel& camera, const Eigen::Isometry3d& X_W_C,
                   const std::vector<Light>& lights, const SensorModel& sensor,
                   std::mt19937_64& rng) override {
    return RenderFrame(camera, X_W_C, lights, &sensor, rng());
  }

  RgbdImage RenderIdeal(const CameraModel& camera, const Eigen::Isometry3d& X_W_C,
                        const std::vector<Light>& lights) override {
    return RenderFrame(camera, X_W_C, lights, nullptr, 0);
  }

 private:
  struct RayTable {
    CameraModel camera;
    internal::RayTiles rays;
  };

  const internal::RayTiles& Rays(const CameraModel& camera) {
    for (size_t i = 0; i < ray_tables_.size(); ++i) {
      if (SameRays(ray_tables_[i].camera, camera)) {
        if (i != 0) std::swap(ray_tables_[0], ray_tables_[i]);
        return ray_tables_[0].rays;
      }
    }
    constexpr size_t kMaxTables = 4;
    if (ray_tables_.size() == kMaxTables) ray_tables_.pop_back();
    ray_tables_.insert(ray_tables_.begin(),
                       RayTable{camera, internal::ComputeRayTiles(camera, pool_)});
    return ray_tables_[0].rays;
  }

  RgbdImage RenderFrame(const CameraModel& camera, const Eigen::Isometry3d& X_W_C,
                        const std::vector<Light>& lights, const SensorModel* sensor,
                        uint64_t seed) {
    // The camera is configuration validated where it is loaded; a bad one here is a bug.
    CELL_DEMAND(camera.Validate().ok());
    CELL_DEMAND(X_W_C.matrix().allFinite());
    internal::ScopedFastFloat fast_float;
    const int w = camera.width, h = camera.height;
    const size_t n = static_cast<size_t>(w) * h;
    RgbdImage image;
    image.width = w;
    image.height = h;
    image.rgb.resize(3 * n);
    image.depth.resize(n);
    image.object_id.resize(n);
    if (sensor != nullptr) {
      ideal_z_.resize(n);
      hole_.resize(n);
    }

    FrameInput in;
    in.camera = &camera;
    in.rays = &Rays(camera);
    in.R_WC = X_W_C.linear().cast<float>();
    in.p_WC = X_W_C.translation().cast<float>();
    in.scene = scene_->Commit();
    in.objects = internal::SnapshotObjects(scene_->objects());
    in.lights = internal::PrepareLights(lights);
    in.ambient = internal::AmbientColour(
        lights, sensor != nullptr ? sensor->ambient : SensorModel().ambient);
    in.sensor = sensor;
    in.seed = seed;
    in.image = &image;
    in.ideal_z = sensor != nullptr ? ideal_z_.data() : image.depth.data();
    in.hole = sensor != nullptr ? hole_.data() : nullptr;

    const int bands = (h + internal::kTile - 1) / internal::kTile;
    pool_.ParallelFor(bands, [&](int band) { internal::RenderBand(in, band); });
    if (sensor != nullptr) {
      constexpr int kRowsPerTask = 8;
      pool_.ParallelFor((h + kRowsPerTask - 1) / kRowsPerTask, [&](int task) {
        internal::SensorDepthRows(*sensor, camera, ideal_z_.data(), hole_.data(), seed,
                                  task * kRowsPerTask, std::min(h, (task + 1) * kRowsPerTask),
                                  image.depth.data());
      });
    }
    return image;
  }

  std::unique_ptr<EmbreeScene> scene_;
  internal::WorkerPool pool_;
  std::vector<RayTable> ray_tables_;  // most recently used first
  std::vector<float> ideal_z_;        // per-frame scratch of Render()
  std::vector<uint8_t> hole_;
};

}  // namespace

absl::StatusOr<std::unique_ptr<Renderer>> Renderer::Create(int threads) {
  if (threads < 1 || threads > 256) {
    return absl::InvalidArgumentError(
        absl::StrCat("renderer threads = ", threads, " outside [1, 256]"));
  }
  CELL_ASSIGN_OR_RETURN(std::unique_ptr<EmbreeScene> scene, EmbreeScene::Create(threads));
  return std::unique_ptr<Renderer>(new EmbreeRenderer(std::move(scene), threads));
}

}  // namespace cell::sim
