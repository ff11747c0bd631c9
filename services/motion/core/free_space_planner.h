#pragma once
// Internal: collision-free joint-space paths for one planning group. OMPL's planners
// (RRTConnect by default; RRT*, PRM, BIT* selectable) search with our motion validator at a
// search step; the path is shortcut (vertex reduction, then random partial shortcuts, fixed
// seed) and every edge of the result is re-checked at the validation step. A direct
// start-to-goal edge is tried before the search.
//
// Thread safety: free functions; the StateChecker passed in is used by one thread.
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "Eigen/Core"
#include "services/motion/core/lower_bound.h"
#include "services/motion/core/motion_planner.h"
#include "services/motion/core/state_checker.h"

namespace cell::motion::internal {

struct FreeSpaceRequest {
  Eigen::VectorXd start;  ///< group positions
  Eigen::VectorXd goal;
  Eigen::VectorXd lower, upper;  ///< group bounds
  PlannerKind planner = PlannerKind::kRrtConnect;
  double timeout_s = 1.0;
  uint64_t seed = 1;
  double search_step = 0.12;  ///< m, metric step of edge checks during the search
  double validation_step = 0.005;
  /// RRTConnect / RRT* extension length as a fraction of the space's largest extent (OMPL's
  /// default is 0.2); 0 keeps OMPL's.
  double range_fraction = 0.05;
  int shortcut_iterations = 60;
  int shortcut_max_failures = 10;
  /// 1 / velocity limit per group joint: shortcuts minimize the velocity-limited time; empty
  /// means Euclidean length.
  Eigen::VectorXd inv_velocity;
  bool try_direct = true;
  std::function<bool()> stop;
};

struct FreeSpaceResult {
  enum class Status { kSolved, kNoPath, kTimeout, kStopped };
  Status status = Status::kNoPath;
  std::vector<Eigen::VectorXd> path;  ///< group positions, start .. goal
  double search_s = 0.0;
  double simplify_s = 0.0;
  double validate_s = 0.0;  ///< checking the final path's edges at the validation step
  std::string reason;
};

/// Plans with our state checker (padded search checker); `exact` re-checks the final edges at
/// the validation step (it may be the same object as `search`).
FreeSpaceResult PlanFreeSpace(StateChecker& search, StateChecker& exact,
                              const FreeSpaceRequest& request);

/// The benchmark baseline as MoveIt runs OMPL: RRTConnect, OMPL's DiscreteMotionValidator at
/// a longest valid segment fraction of 0.005 of the space extent, OMPL's default simplifier
/// (SimpleSetup::simplifySolution). `checker` wraps the FCL mesh checker.
FreeSpaceResult PlanBaselineOmpl(StateChecker& checker, const FreeSpaceRequest& request);

struct ShortcutOptions {
  int iterations = 60;    ///< random partial shortcuts tried at most
  int max_failures = 10;  ///< stop after this many tries in a row that bring nothing
  int pull_rounds = 3;    ///< rounds of pulling waypoints towards their neighbours' midpoint
  uint64_t seed = 1;
  Eigen::VectorXd inv_velocity;  ///< see FreeSpaceRequest
};

/// Shortcuts a path: drops vertices whose neighbours see each other, tries random partial
/// shortcuts, pulls corners in, drops redundant waypoints. Every accepted edge is free at
/// `step`.
std::vector<Eigen::VectorXd> ShortcutPath(StateChecker& checker, std::vector<Eigen::VectorXd> path,
                                          double step, const ShortcutOptions& options,
                                          const std::function<bool()>& stop);

}  // namespace cell::motion::internal
