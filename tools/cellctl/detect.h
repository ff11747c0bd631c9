#pragma once
// `cellctl detect`: one frame from the robot's wrist camera through DetectParts, as a table,
// as JSON, or drawn on the camera image (PNG).
//
//   1. GetJointState at the robot: the base's odometry pose X_world_base and its station;
//   2. CaptureRgbd (camera "wrist", float depth);
//   3. DetectParts at perception with the part types, the bin of the cell description as ROI
//      (X_base_bin = X_world_base_odometry^-1 · X_world_bin, refined by the service) and
//      X_base_camera = the frame's nominal x_base_camera (the hand-eye calibration that makes it
//      exact comes with issue 8);
//   4. prints rank, type, position (mm), roll-pitch-yaw (deg, R = Rz(yaw) Ry(pitch) Rx(roll)),
//      score, visibility, pickability and rejection of every instance, all in the base frame.

#include <string>
#include <vector>

namespace cell::cellctl {

struct DetectOptions {
  std::string robot = "127.0.0.1:50060";
  std::string perception = "127.0.0.1:50052";
  std::vector<std::string> part_types = {"bracket"};
  std::string cell;       ///< cell.yaml; empty = sim/assets/cell/cell.yaml of the repo
  std::string parts_dir;  ///< part library (meshes for --png); empty = sim/assets/parts
  bool json = false;
  bool pickable_only = false;
  std::string png;  ///< write the image with the detections here; empty = none
  int timeout_ms = 30000;
};

/// Exit code: 0 when the detection ran (any outcome), 1 when a call or file failed, 2 for bad
/// options.
int RunDetect(const DetectOptions& options, const std::string& argv0);

}  // namespace cell::cellctl
