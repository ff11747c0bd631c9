#pragma once
// The grasp planner's Reachability (services/grasp/core/planner.h) answered in process by the
// motion core: MotionPlanner::ComputeIk with the request's scene (X_world_base as the robot
// believes it, the scene cloud as occupancy) and the gripper open, as the motion service
// would answer it over gRPC.
//
// Seeds: the queries are solved in waves, first those from the start state, then those seeded
// from them (Query::seed_from), each from its seed query's solution (ComputeIk's per-target
// seed_positions), and so on. The queries of a wave share one ComputeIk call, which ignores the
// points of all their target labels, as the grasp service's reachability does
// (services/grasp/grpc/motion_reachability.h): one scene build per look instead of one per
// target part (each ~4 ms on a bin's cloud). ReachOptions::sequential solves one query per call
// instead, to measure what the grouping saves. A query others are seeded from keeps up to
// branch_alternatives solutions; its seeded queries (siblings together) are solved from the
// nearest one, and while some of them are not reached from the next ones in further calls;
// the siblings keep the solution that reached most of them and the query answers with it (so
// grasp, pre-grasp and lift are one IK branch when one exists). A query whose seed query has
// no solution is not solved (not reachable).
//
// Target label: the query does not say which part it grasps, yet the target's own points must
// not count as obstacles (the open fingers straddle it). A query seeded from another inherits
// that one's label; a query from the start takes the label of the nearest labelled point in the
// column the open jaws sweep along the approach (T's z, from the palm to 0.3 m ahead). Label 0
// (background) is never ignored.
//
// Thread safety: not thread-safe (statistics are accumulated per call).
#include <cstdint>
#include <string>
#include <vector>

#include "Eigen/Geometry"
#include "absl/status/statusor.h"
#include "services/grasp/core/grasp_types.h"
#include "services/grasp/core/planner.h"
#include "services/motion/core/motion_planner.h"

namespace cell::bench::grasp_bench {

struct ReachOptions {
  std::string group = "arm";  ///< the planning group PlanPick uses (limits.yaml groups)
  double open_width = 0.09;   ///< m, the jaw opening for queries without their own
  uint32_t restarts = 0;      ///< IK random restarts from the start; 0: the planner's configured
  /// A query seeded from another one is solved from that seed (one random restart besides) and
  /// counts as reachable only within this distance of the seed (Euclidean over the group's
  /// joints, rad): a pre-grasp or lift answer stays on the grasp's IK branch.
  double max_branch_distance = 1.5;
  /// Solutions kept for a query others are seeded from: when its nearest one does not lead to
  /// them, its next ones are tried as their seed (one ComputeIk call each).
  uint32_t branch_alternatives = 4;
  bool sequential = false;  ///< one ComputeIk call per query (for measuring the grouping)
};

/// Totals since construction or the last ResetStats().
struct ReachStats {
  int solves = 0;           ///< Solve calls
  int queries = 0;          ///< queries answered
  int ik_calls = 0;         ///< ComputeIk calls (one scene build each)
  int reachable = 0;        ///< answers with a collision-free solution
  int in_collision = 0;     ///< answers whose solutions all collide
  int off_branch = 0;       ///< seeded answers found only far from their seed
  double seconds = 0.0;     ///< wall time inside Solve
  double ik_seconds = 0.0;  ///< ComputeIk's own compute_time_s, summed
};

class MotionReachability : public grasp::Reachability {
 public:
  /// `start`: the full robot state (IK seed of queries from the start); `scene`: X_world_base
  /// and articulations (its occupancy is replaced by `cloud_B`); `cloud_B`: the labelled scene
  /// cloud in the base frame. `planner` must outlive this object.
  MotionReachability(const motion::MotionPlanner& planner, motion::JointStateIn start,
                     motion::SceneIn scene, const grasp::SceneCloud& cloud_B,
                     ReachOptions options = {});

  /// One answer per query; UNAVAILABLE naming the ComputeIk error when the motion core refuses
  /// the request.
  absl::StatusOr<std::vector<Answer>> Solve(const std::vector<Query>& queries) override;

  const ReachStats& stats() const { return stats_; }
  void ResetStats() { stats_ = ReachStats(); }

 private:
  /// The solutions of one query: nearest to its seed first (a seeded query's only those within
  /// max_branch_distance).
  struct Solved {
    std::vector<motion::IkSolutionOut> alternatives;
    bool in_collision = false;
  };
  /// One ComputeIk call for `members`, each from its own seed (`seeds`, parallel; an empty
  /// seed: the start state), the targets' points (`ignore_labels`) ignored.
  absl::StatusOr<std::vector<Solved>> SolveGroup(const std::vector<int>& members,
                                                 const std::vector<Query>& queries,
                                                 const std::vector<std::vector<double>>& seeds,
                                                 const std::vector<uint32_t>& ignore_labels,
                                                 uint32_t max_solutions);

  const motion::MotionPlanner& planner_;
  motion::JointStateIn start_;
  motion::SceneIn scene_;
  std::vector<Eigen::Vector3f> labelled_points_;  ///< cloud points with a label != 0
  std::vector<uint32_t> labelled_labels_;
  ReachOptions options_;
  ReachStats stats_;
};

/// The label of the nearest labelled point (label != 0) in the column the open jaws sweep from
/// X_B_T along T's z (|x| <= 3 cm, |y| <= half the opening + 5 mm, z in [-6 cm, 30 cm]);
/// 0 when the column holds none.
uint32_t ColumnLabel(const std::vector<Eigen::Vector3f>& points_B,
                     const std::vector<uint32_t>& labels, const Eigen::Isometry3d& X_B_T,
                     double open_width);

}  // namespace cell::bench::grasp_bench
