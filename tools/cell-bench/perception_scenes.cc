// Simulated bins and their ground truth for `cell-bench perception`.
#include "tools/cell-bench/perception_scenes.h"

#include <algorithm>
#include <cmath>

#include "absl/strings/str_cat.h"
#include "services/common/core/status_macros.h"
#include "services/perception/core/overlay.h"

namespace cell::bench::perception_bench {

perception::Intrinsics ToIntrinsics(const sim::CameraModel& c) {
  perception::Intrinsics K;
  K.width = c.width;
  K.height = c.height;
  K.fx = c.fx;
  K.fy = c.fy;
  K.cx = c.cx;
  K.cy = c.cy;
  if (c.k1 != 0 || c.k2 != 0 || c.p1 != 0 || c.p2 != 0 || c.k3 != 0) {
    K.distortion = {c.k1, c.k2, c.p1, c.p2, c.k3};
  }
  return K;
}

absl::StatusOr<std::unique_ptr<SceneSource>> SceneSource::Create(const std::string& root, int parts,
                                                                 uint64_t seed) {
  sim::RobotSimOptions options;
  options.urdf_path = root + "/sim/assets/robot/humanoid.urdf";
  options.limits_path = root + "/sim/assets/robot/limits.yaml";
  options.cell_path = root + "/sim/assets/cell/cell.yaml";
  options.parts_dir = root + "/sim/assets/parts";
  options.randomization_path = root + "/sim/config/randomization.yaml";
  options.start_thread = false;
  options.seed = seed;
  options.default_parts = {{"bracket", parts}};
  std::unique_ptr<SceneSource> s(new SceneSource());
  CELL_ASSIGN_OR_RETURN(s->sim_, sim::RobotSim::Create(options));
  const model::PartType* bracket = s->sim_->parts().Find("bracket");
  if (bracket == nullptr) return absl::NotFoundError("no part type 'bracket' in the part library");
  CELL_ASSIGN_OR_RETURN(s->mesh_, model::LoadMesh(bracket->mesh_ply));
  if (s->sim_->robot().named_poses().count("bin_view") == 0) {
    return absl::NotFoundError("the robot has no named pose 'bin_view'");
  }
  // The renderer's object ids: robot links with a visual, then cell solids with shapes, then
  // the parts in record order (RobotSim::BuildRenderSceneLocked); checked per scene.
  for (const model::Link& link : s->sim_->robot().links())
    s->first_part_object_ += !link.visual.empty();
  for (const model::Solid& solid : s->sim_->cell().solids) {
    s->first_part_object_ += !solid.shapes.empty();
  }
  s->parts_ = parts;
  s->seed_ = seed;
  return s;
}

absl::StatusOr<BenchScene> SceneSource::Make(int index) {
  BenchScene scene;
  scene.index = index;
  scene.seed = seed_ + static_cast<uint64_t>(index);
  sim::ResetCommand reset;
  reset.seed = scene.seed;
  reset.parts = {{"bracket", parts_}};
  reset.start_station = "cnc";
  CELL_RETURN_IF_ERROR(sim_->Reset(reset).status());
  // Walk to the bin: the base stops centimetres off, the odometry believes it is on station.
  CELL_ASSIGN_OR_RETURN(const sim::WalkResult walk, sim_->Walk("bin", 1.0, [] { return false; }));
  if (walk.outcome != sim::WalkOutcome::kArrived) {
    return absl::InternalError(
        absl::StrCat("scene ", index, ": the walk to the bin did not arrive"));
  }
  // An evaluation set-up: the arm put at bin_view directly (planning it is the motion bench's).
  CELL_RETURN_IF_ERROR(sim_->TeleportArm(sim_->robot().named_poses().at("bin_view")));
  sim_->AdvanceForTest(0.5);
  CELL_RETURN_IF_ERROR(Capture(&scene));
  return scene;
}

absl::StatusOr<BenchScene> SceneSource::ShakeAndLook(const BenchScene& before,
                                                     sim::RobotSim::ShakeResult* shake) {
  CELL_ASSIGN_OR_RETURN(*shake, sim_->ShakeBin(sim::ShakeParams{}, [] { return false; }));
  BenchScene scene;
  scene.index = before.index;
  scene.seed = before.seed;
  scene.look = before.look + 1;
  CELL_RETURN_IF_ERROR(Capture(&scene));
  return scene;
}

absl::Status SceneSource::Capture(BenchScene* out) {
  BenchScene& scene = *out;
  CELL_ASSIGN_OR_RETURN(const sim::RgbdCapture capture, sim_->CaptureRgbd());
  const sim::GroundTruth truth = sim_->Truth();  // same instant: nothing stepped in between

  scene.image.width = capture.image.width;
  scene.image.height = capture.image.height;
  scene.image.depth = capture.image.depth;
  scene.image.rgb = capture.image.rgb;
  scene.intrinsics = ToIntrinsics(truth.true_camera);
  scene.X_BC = truth.X_base_C_true;
  scene.depth_min = static_cast<float>(truth.true_camera.min_depth);
  scene.depth_max = static_cast<float>(truth.true_camera.max_depth);
  const model::Bin& bin = sim_->cell().bin;
  scene.bin_prior.X_B_bin = truth.X_W_base_odometry.inverse() * bin.X_W_bin;
  scene.bin_prior.inner_size = bin.inner_size;
  scene.bin_prior.wall_thickness = bin.wall_thickness;
  scene.X_B_bin_true = truth.X_W_base.inverse() * bin.X_W_bin;
  scene.stop_error_m =
      (truth.X_W_base.translation() - truth.X_W_base_odometry.translation()).head<2>().norm();

  std::vector<int> record_index;
  const Eigen::Isometry3d X_BW = truth.X_W_base.inverse();
  for (size_t i = 0; i < truth.parts.size(); ++i) {
    const sim::PartTruthValue& p = truth.parts[i];
    if (p.location != sim::PartLocationKind::kBin || p.type != "bracket") continue;
    TruePart t;
    t.id = p.id;
    t.X_BP = X_BW * p.X_W_part;
    scene.parts.push_back(t);
    record_index.push_back(static_cast<int>(i));
  }
  CELL_RETURN_IF_ERROR(MeasureVisibility(capture.image.object_id, first_part_object_, record_index,
                                         mesh_, scene.intrinsics, scene.X_BC.inverse(),
                                         &scene.parts));
  scene.object_id = capture.image.object_id;
  return absl::OkStatus();
}

absl::Status MeasureVisibility(const std::vector<int32_t>& object_id, int first_part_object,
                               const std::vector<int>& record_index,
                               const model::TriangleMesh& mesh, const perception::Intrinsics& K,
                               const Eigen::Isometry3d& X_CB, std::vector<TruePart>* parts) {
  const size_t pixels = static_cast<size_t>(K.width) * static_cast<size_t>(K.height);
  if (object_id.size() != pixels || record_index.size() != parts->size()) {
    return absl::InvalidArgumentError(
        absl::StrCat("object ids: ", object_id.size(), " values for ", K.width, "x", K.height));
  }
  for (size_t k = 0; k < parts->size(); ++k) {
    TruePart& part = (*parts)[k];
    const int32_t id = first_part_object + record_index[k];
    const std::vector<uint8_t> alone = perception::ProjectSilhouette(mesh, K, X_CB * part.X_BP);
    int visible = 0, visible_inside = 0, alone_count = 0;
    for (size_t i = 0; i < pixels; ++i) {
      alone_count += alone[i];
      if (object_id[i] != id) continue;
      ++visible;
      visible_inside += alone[i];
    }
    part.object_id = id;
    part.visible_pixels = visible;
    part.alone_pixels = alone_count;
    part.visible_fraction =
        alone_count > 0 ? std::min(1.0, static_cast<double>(visible) / alone_count) : 0.0;
    // The part's id must cover (nearly only) its own silhouette; a shifted id mapping would not.
    if (visible >= 100 && visible_inside < 0.8 * visible) {
      return absl::InternalError(absl::StrCat(
          part.id, ": only ", visible_inside, " of its ", visible, " object-id pixels (id ", id,
          ") fall inside its projected silhouette: the render object ids no longer follow the "
          "part records"));
    }
  }
  return absl::OkStatus();
}

}  // namespace cell::bench::perception_bench
