// The detector's scene figures: valid depth in the region of interest and the labelled,
// downsampled scene cloud returned for grasp and motion planning (detector_internal.h).
#include <algorithm>
#include <cmath>

#include "services/perception/core/detector_internal.h"

namespace cell::perception::internal {

double ValidDepthFraction(const OrganizedCloud& cloud, const Intrinsics& K,
                          const Eigen::Isometry3d& X_BC, const BinRegion* bin) {
  int u0 = 0, v0 = 0, u1 = cloud.width - 1, v1 = cloud.height - 1;
  if (bin != nullptr) {
    const Eigen::Isometry3d X_CB = X_BC.inverse();
    double umin = 1e9, vmin = 1e9, umax = -1e9, vmax = -1e9;
    bool any = false;
    for (int c = 0; c < 8; ++c) {
      const Eigen::Vector3d corner(((c & 1) ? 0.5 : -0.5) * bin->inner_size.x(),
                                   ((c & 2) ? 0.5 : -0.5) * bin->inner_size.y(),
                                   (c & 4) ? bin->inner_size.z() : 0.0);
      const std::optional<Eigen::Vector2d> uv = ProjectToPixel(K, X_CB * (bin->X_B_bin * corner));
      if (!uv.has_value()) continue;
      const double u = uv->x(), v = uv->y();
      any = true;
      umin = std::min(umin, u), umax = std::max(umax, u);
      vmin = std::min(vmin, v), vmax = std::max(vmax, v);
    }
    if (!any) return 0.0;
    u0 = std::clamp(static_cast<int>(std::floor(umin)), 0, cloud.width - 1);
    u1 = std::clamp(static_cast<int>(std::ceil(umax)), 0, cloud.width - 1);
    v0 = std::clamp(static_cast<int>(std::floor(vmin)), 0, cloud.height - 1);
    v1 = std::clamp(static_cast<int>(std::ceil(vmax)), 0, cloud.height - 1);
    if (umax < 0 || vmax < 0 || umin >= cloud.width || vmin >= cloud.height) return 0.0;
  }
  long valid = 0, total = 0;
  for (int v = v0; v <= v1; ++v) {
    for (int u = u0; u <= u1; ++u) {
      ++total;
      valid += cloud.valid[static_cast<size_t>(v) * cloud.width + u] ? 1 : 0;
    }
  }
  return total > 0 ? static_cast<double>(valid) / total : 0.0;
}

void LabelledSceneCloud(const Cloud& scene, const std::vector<Instance>& instances,
                        const std::vector<const PartModel*>& models, float voxel, float tolerance,
                        Cloud* out, std::vector<uint32_t>* labels) {
  *out = voxel > 0.0f ? VoxelDownsample(scene, voxel) : scene;
  labels->assign(out->size(), 0);
  // Every instance's model points in B, in one grid; a scene point takes the label of the
  // instance whose surface is nearest, within the tolerance plus most of the model sampling.
  std::vector<Eigen::Vector3f> model_points;
  std::vector<uint32_t> owner;
  float spacing = 0.0f;
  for (size_t i = 0; i < instances.size(); ++i) {
    const PartModel* m = models[i];
    if (m == nullptr) continue;
    const Cloud placed = Transformed(m->points, instances[i].X_BP);
    model_points.insert(model_points.end(), placed.points.begin(), placed.points.end());
    owner.insert(owner.end(), placed.size(), static_cast<uint32_t>(i + 1));
    spacing = std::max(spacing, static_cast<float>(0.04 * m->diameter));
  }
  if (model_points.empty()) return;
  const float reach = tolerance + 0.75f * spacing;
  const NeighbourGrid grid(model_points, reach);
  for (size_t i = 0; i < out->size(); ++i) {
    const int k = grid.Nearest(out->points[i], reach);
    if (k >= 0) (*labels)[i] = owner[k];
  }
}

}  // namespace cell::perception::internal
