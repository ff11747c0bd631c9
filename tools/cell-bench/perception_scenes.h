#pragma once
// Simulated bins for `cell-bench perception`: one in-process RobotSim, reset per scene (seed +
// scene index), the robot walked from the CNC station to the bin station (so its odometry is
// off the true base by the walking stop error), the arm put at the named pose "bin_view", and
// one RGB-D capture with the sensor model (stains, holes, noise). With it the ground truth:
// the true camera (intrinsics and X_base_C: a perfect calibration is assumed), the bin prior
// the robot believes (X_base_odometry⁻¹ · X_W_bin) and every part in the bin in the TRUE base
// frame, with the fraction of it the frame shows.
//
// Visible fraction of a part = its pixels in the capture's object-id image / its pixels when
// seen alone from the same camera. "Alone" is the part's mesh projected through the true
// camera (perception::ProjectSilhouette: pixel centres inside projected triangles), which is
// what the ray-cast renderer covers for an unoccluded object; the object ids of the parts are
// the renderer's, in part-record order after the robot links and the cell solids, and are
// checked against the silhouettes on every scene (INTERNAL when they disagree).
//
// Thread safety: SceneSource is not thread-safe.

#include <memory>
#include <string>
#include <vector>

#include "Eigen/Geometry"
#include "absl/status/statusor.h"
#include "services/common/model/shapes.h"
#include "services/perception/core/scene.h"
#include "sim/core/robot_sim.h"

namespace cell::bench::perception_bench {

struct TruePart {
  std::string id;                                          ///< "part-07"
  Eigen::Isometry3d X_BP = Eigen::Isometry3d::Identity();  ///< true base frame
  int object_id = -1;                                      ///< the renderer's object id of the part
  int visible_pixels = 0;                                  ///< in the capture's object-id image
  int alone_pixels = 0;                                    ///< silhouette seen alone
  double visible_fraction = 0.0;                           ///< [0, 1]
};

struct BenchScene {
  int index = 0;
  uint64_t seed = 0;
  perception::RgbdImage image;                             ///< depth (m, NaN holes) and RGB
  perception::Intrinsics intrinsics;                       ///< the true camera
  Eigen::Isometry3d X_BC = Eigen::Isometry3d::Identity();  ///< true, in the true base frame
  float depth_min = 0.15f, depth_max = 3.0f;               ///< the camera's range
  perception::BinRegion bin_prior;  ///< from odometry and the cell description
  Eigen::Isometry3d X_B_bin_true = Eigen::Isometry3d::Identity();
  double stop_error_m = 0.0;       ///< |odometry - true| base position, x-y
  std::vector<TruePart> parts;     ///< every part in the bin
  std::vector<int32_t> object_id;  ///< the capture's object ids (-1: none)
  int look = 0;                    ///< 0: the first look at the bin; n: after n shakes
};

perception::Intrinsics ToIntrinsics(const sim::CameraModel& camera);

class SceneSource {
 public:
  /// Creates the simulator from the assets under `root` (sim/assets, sim/config), `parts`
  /// brackets per bin. INVALID_ARGUMENT / NOT_FOUND from the simulator's loaders.
  static absl::StatusOr<std::unique_ptr<SceneSource>> Create(const std::string& root, int parts,
                                                             uint64_t seed);

  /// Scene `index`: Reset(seed + index), walk to the bin, bin_view, capture, truth.
  absl::StatusOr<BenchScene> Make(int index);
  /// Shakes the bin (RobotSim::ShakeBin, default parameters; the arm stays at bin_view) and
  /// looks again: the same scene index and seed, look + 1. FAILED_PRECONDITION from the shaker.
  absl::StatusOr<BenchScene> ShakeAndLook(const BenchScene& before,
                                          sim::RobotSim::ShakeResult* shake);

  const sim::RobotSim& sim() const { return *sim_; }
  sim::RobotSim& sim() { return *sim_; }  ///< for executing motions in the scene
  const model::TriangleMesh& mesh() const { return mesh_; }

 private:
  SceneSource() = default;
  /// Captures at the current state into `scene` (image, camera, bin prior, truth, visibility).
  absl::Status Capture(BenchScene* scene);
  std::unique_ptr<sim::RobotSim> sim_;
  model::TriangleMesh mesh_;  ///< the bracket's render mesh (mesh.ply), in P
  int parts_ = 0;
  uint64_t seed_ = 1;
  int first_part_object_ = 0;  ///< render object id of part record 0
};

/// Fills the truth's visible fractions from the capture's object ids (see above). INTERNAL when
/// the object ids do not match the part silhouettes.
absl::Status MeasureVisibility(const std::vector<int32_t>& object_id, int first_part_object,
                               const std::vector<int>& record_index,
                               const model::TriangleMesh& mesh, const perception::Intrinsics& K,
                               const Eigen::Isometry3d& X_CB, std::vector<TruePart>* parts);

}  // namespace cell::bench::perception_bench
