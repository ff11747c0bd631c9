#pragma once
// The cell's own motions for `cell-bench motion`: the assets (humanoid, cell description, part
// library), the kinds of motion and their generation from a seed, each planned in-process with
// the motion core (see motion_problems.cc for how each kind is built).
#include <cstdint>
#include <string>
#include <vector>

#include "Eigen/Core"
#include "Eigen/Geometry"
#include "absl/status/statusor.h"
#include "services/common/model/cell_description.h"
#include "services/common/model/part_library.h"
#include "services/common/model/robot_model.h"
#include "services/motion/core/motion_planner.h"

namespace cell::bench::cell_motion {

enum class Kind { kBinView, kPick, kTransfer, kFixture, kConveyor };
inline constexpr Kind kKinds[] = {Kind::kBinView, Kind::kPick, Kind::kTransfer, Kind::kFixture,
                                  Kind::kConveyor};
// Share of the problems per kind (the cycle picks most often).
inline constexpr double kShare[] = {0.15, 0.35, 0.15, 0.20, 0.15};

const char* KindName(Kind k);

/// A top-down grasp of the part (an annotation, possibly turned by a symmetry of the part).
struct Grasp {
  std::string name;
  Eigen::Isometry3d X_P_tcp = Eigen::Isometry3d::Identity();
  double width = 0.0;  // m, jaw opening on the part
};

/// Loaded once; `part` points into `parts` (move, do not copy). Immutable after loading.
struct Assets {
  model::RobotModel robot;
  model::CellDescription cell;
  model::PartLibrary parts;
  const model::PartType* part = nullptr;
  std::vector<Eigen::Vector3d> part_points;  // P frame, one per 5 mm voxel of the mesh's vertices
  std::vector<Grasp> grasps;                 // top-down, jaws across, symmetric variants
};

/// Loads root/sim/assets: humanoid.urdf + limits.yaml, cell.yaml, the part library (bracket).
absl::StatusOr<Assets> LoadAssets(const std::string& root);

/// The repository root: `flag` if given, else $CELL_SOURCE_DIR, the working directory, or a
/// parent of the binary's folder, whichever holds sim/assets/cell/cell.yaml ("." if none).
std::string FindRoot(const std::string& flag);

struct ProblemResult {
  Kind kind = Kind::kBinView;
  bool success = false;  ///< outcome SUCCESS
  std::string reason;    ///< "OUTCOME: reason" when not
  double plan_ms = 0;    ///< Plan::planning_time_s, the whole request
  double ratio = 0;      ///< Plan::duration_s / Plan::lower_bound_s (successes)
};

/// Generates the problem of `kind` from `seed` (deterministically) and plans it.
ProblemResult RunProblem(const Assets& assets, const motion::MotionPlanner& planner, Kind kind,
                         uint64_t seed, double timeout_s);

}  // namespace cell::bench::cell_motion
