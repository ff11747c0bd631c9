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
  double search_step = 0.02;  ///< m, metric step of edge checks during the search
  double validation_step = 0.005;
  int shortcut_iterations = 60;
  bool try_direct = true;
  std::function<bool()> stop;
};

struct FreeSpaceResult {
  enum class Status { kSolved, kNoPath, kTimeout, kStopped };
  Status status = Status::kNoPath;
  std::vector<Eigen::VectorXd> path;  ///< group positions, start .. goal
  double search_s = 0.0;
  double simplify_s = 0.0;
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

/// Shortcuts a path: drops vertices whose neighbours see each other, then tries random partial
/// shortcuts. Every accepted edge is free at `step`.
std::vector<Eigen::VectorXd> ShortcutPath(StateChecker& checker, std::vector<Eigen::VectorXd> path,
                                          double step, int iterations, uint64_t seed,
                                          const std::function<bool()>& stop);

}  // namespace cell::motion::internal
