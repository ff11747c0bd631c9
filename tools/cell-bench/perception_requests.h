#pragma once
// What the perception and grasp suites ask the detector for on a simulated bin, and how they
// load the bracket's model: one definition for both suites.
#include <optional>

#include "services/common/model/part_library.h"
#include "services/perception/core/detector.h"
#include "services/perception/core/part_model.h"
#include "tools/cell-bench/perception_scenes.h"

namespace cell::bench::perception_bench {

/// DetectParts on the bin's capture: the bracket only, the bin prior refined, rejected instances
/// included (scored separately by `perception`, the targets' neighbours for `grasp`).
inline perception::DetectRequest DetectRequestFor(
    const BenchScene& s, std::optional<perception::EstimatorKind> estimator = std::nullopt) {
  perception::DetectRequest r;
  r.image = s.image;
  r.intrinsics = s.intrinsics;
  r.X_BC = s.X_BC;
  r.depth_min = s.depth_min;
  r.depth_max = s.depth_max;
  r.part_types = {"bracket"};
  r.bin = s.bin_prior;
  r.refine_bin = true;
  r.estimator = estimator;
  r.include_rejected = true;
  return r;
}

/// The bracket's model spec: its mesh, the estimator, and its grasps' approaches (the z axis of
/// each TCP frame, in P) for pickability.
inline perception::PartModelSpec BracketSpec(const model::PartType& bracket,
                                             perception::EstimatorKind estimator) {
  perception::PartModelSpec spec;
  spec.part_type = bracket.name;
  spec.mesh_path = bracket.mesh_ply;
  spec.estimator = estimator;
  for (const model::GraspAnnotation& g : bracket.grasps) {
    spec.grasp_approaches_P.push_back(g.X_P_tcp.linear().col(2).normalized());
  }
  return spec;
}

}  // namespace cell::bench::perception_bench
