#pragma once
// Helpers of the scene module's tests: an in-process simulator (no thread) with a settled bin of
// 20 brackets, the wrist camera at a named pose, conversion of its frames to the perception
// types, and the renderer's object ids mapped to parts and to the bin.

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "Eigen/Core"
#include "Eigen/Geometry"
#include "services/perception/core/scene.h"
#include "sim/core/robot_sim.h"

namespace cell::perception::testing {

std::string SourceDir();

/// A RobotSim stepped by the test, 20 brackets, randomization (oil stains, camera errors) on or
/// off. Null (with a gtest failure) when it cannot be created.
std::unique_ptr<sim::RobotSim> MakeSim(bool randomize = true, int parts = 20);

Intrinsics ToIntrinsics(const sim::CameraModel& camera);
RgbdImage ToImage(const sim::RgbdImage& image);

/// One wrist-camera frame with its ground truth.
struct SimFrame {
  sim::RgbdCapture capture;
  sim::GroundTruth truth;
  RgbdImage image;               ///< capture.image as a perception image
  Intrinsics true_intrinsics;    ///< truth.true_camera
  Eigen::Isometry3d X_B_C_true;  ///< truth.X_base_C_true
  BinRegion bin_true;            ///< X_W_base⁻¹ · X_W_bin
  BinRegion bin_prior;           ///< X_W_base_odometry⁻¹ · X_W_bin (what the robot believes)
  int first_part_object = 0;     ///< renderer object id of the first part (parts consecutive)
  int bin_object = -1;           ///< renderer object id of the bin solid
  float min_depth = 0.15f, max_depth = 3.0f;
};

/// Resets with `seed`, puts the arm at the named pose, optionally changes arm joint `joint`
/// by `delta` (rad), lets it settle, injects `fault` if given and captures.
absl::StatusOr<SimFrame> Capture(sim::RobotSim& sim, uint64_t seed,
                                 const std::string& pose = "bin_view",
                                 const std::string& joint = "", double delta = 0.0,
                                 const sim::FaultCommand* fault = nullptr);

/// The same frame without noise, holes or stains (RenderView with the true camera at its true
/// pose); ids as in the capture.
sim::RgbdImage RenderIdeal(sim::RobotSim& sim, const SimFrame& frame);

/// The bin pose moved in its own plane: x, y (m) and yaw (rad) about its z.
Eigen::Isometry3d Perturbed(const Eigen::Isometry3d& X_B_bin, double dx, double dy, double dyaw,
                            double dz = 0.0);

/// Fraction of each part's camera-facing surface (Truth().parts order) that the capture's
/// object ids show (area-weighted samples of its mesh, fixed seed), 0 for parts out of view.
std::vector<double> VisibleFractions(sim::RobotSim& sim, const SimFrame& frame);

/// Segmentation scored against the renderer's object ids.
struct SegmentationScore {
  int segments = 0;          ///< scored: majority part at least half visible
  int pure_segments = 0;     ///< of those, purity >= 0.8
  double mean_purity = 0.0;  ///< pixel-weighted over the scored segments
  int parts = 0;             ///< parts at least half visible with enough foreground pixels
  double mean_recall = 0.0;  ///< largest share of a part's foreground pixels in one segment
  double mean_pieces = 0.0;  ///< segments whose majority is the part, per part
  double foreground_part_fraction = 0.0;  ///< foreground pixels that belong to parts
  std::string Summary() const;
};
SegmentationScore Score(const SimFrame& frame, const std::vector<uint8_t>& foreground,
                        const std::vector<int32_t>& labels, const std::vector<double>& visible,
                        int min_part_pixels);

/// Planar error of `X` against `truth`: position (m) and rotation angle (rad).
std::pair<double, double> PoseError(const Eigen::Isometry3d& X, const Eigen::Isometry3d& truth);

}  // namespace cell::perception::testing
