#pragma once
// Scoring of one detection frame against the simulator's truth (bench.md, suite perception):
//  - top pick correct: the instance ranked 1 lies within `tolerance` (translation AND rotation,
//    modulo the part's symmetries through `error`) of some true part in the bin; a frame with
//    no pickable instance is a failure ("none pickable" / "no part found");
//  - recall: the true parts at least `min_visible` visible that some instance matches.
//
// Units: m and rad. Thread safety: pure functions.

#include <functional>
#include <string>
#include <vector>

#include "Eigen/Geometry"
#include "services/perception/core/part_model.h"
#include "tools/cell-bench/perception_scenes.h"

namespace cell::bench::perception_bench {

/// Pose error of an estimate against a truth, both X_BP (SymmetricPoseError in the suite).
using PoseErrorFn = std::function<perception::PoseError(const Eigen::Isometry3d& estimate,
                                                        const Eigen::Isometry3d& truth)>;

struct Tolerance {
  double translation = 0.002;      ///< m
  double rotation = M_PI / 180.0;  ///< rad
  double min_visible = 0.5;        ///< recall counts parts at least this visible
};

struct DetectedPose {
  Eigen::Isometry3d X_BP = Eigen::Isometry3d::Identity();
  int rank = 0;  ///< 1 = top pick, 0 = rejected
  bool rejected = false;
};

struct SceneScore {
  bool has_top = false;  ///< an instance ranked 1 was returned
  bool top_ok = false;
  std::string failure;           ///< why the top pick failed ("" when it did not)
  double top_translation = 0.0;  ///< m, to the nearest true part (has_top)
  double top_rotation = 0.0;     ///< rad
  std::string top_part;          ///< id of that part
  int pickable = 0, rejected = 0;
  int visible_parts = 0;        ///< true parts >= min_visible
  int found = 0;                ///< of those, matched by a pickable instance
  int found_with_rejected = 0;  ///< matched by any instance
};

/// `empty_reason`: the failure text when nothing is pickable (e.g. the detector's outcome).
SceneScore ScoreScene(const std::vector<DetectedPose>& detected, const std::vector<TruePart>& truth,
                      const PoseErrorFn& error, const Tolerance& tolerance,
                      const std::string& empty_reason);

/// "3.1 mm / 0.4°".
std::string FormatError(double translation_m, double rotation_rad);

}  // namespace cell::bench::perception_bench
