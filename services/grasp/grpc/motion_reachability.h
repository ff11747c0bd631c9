#pragma once
// grasp::Reachability over the motion service's ComputeIk (cell.motion.v1.MotionPlanner), bound
// to one request: its start state (the IK seed), its planning scene, and its scene cloud added
// as the scene's occupancy.
//
// Batching: one Solve is one ComputeIk call for all its queries, seeded by the start state,
// with up to max_solutions solutions per target. ComputeIk has a single seed per call, so a
// query with seed_from >= 0 takes, among its solutions, the one nearest (joint space) to the
// solution chosen for its seed query: pre-grasp, grasp and lift of a candidate stay on one IK
// branch. Only when that is farther than max_branch_distance, or the query has no solution while
// its seed query has one, is it solved again in a call seeded by the seed query's solution (at
// most max_reseed_calls such calls per Solve).
//
// Occupancy: the points of the parts the batch's queries grasp (Query::cloud_label; when no
// query names one, `fallback_ignore_labels`, the request's targets) are ignored, the rest of the
// scene cloud is an obstacle for the arm. The gripper itself is checked against every neighbour
// by the grasp core; a batch spanning several target parts therefore lets the arm touch another
// target of the same batch (documented limitation of one call per batch).
//
// Errors: UNAVAILABLE naming the motion address when the service does not answer;
// DEADLINE_EXCEEDED when the call's deadline passes; the motion service's own errors (e.g.
// INVALID_ARGUMENT for an unknown joint in `start`) prefixed with "motion service: ".
//
// Thread safety: one request's object, used by one thread.

#include <chrono>
#include <cstdint>
#include <string>
#include <vector>

#include "absl/status/statusor.h"
#include "cell/common/v1/joints.pb.h"
#include "cell/common/v1/sensors.pb.h"
#include "cell/motion/v1/motion.grpc.pb.h"
#include "services/grasp/core/planner.h"

namespace cell::grasp {

struct MotionReachabilityOptions {
  std::string motion_address;  ///< for messages
  std::string group = "arm";   ///< planning group of the IK
  std::string tip_link = "tcp";
  uint32_t max_solutions = 4;         ///< IK solutions asked per target (branch choice)
  uint32_t restarts = 0;              ///< random restarts per target; 0: the motion service's
  double occupancy_resolution = 0.0;  ///< octree leaf of the scene cloud, m; 0: motion's
  double max_branch_distance = 0.5;   ///< rad, joint-space distance to the seed query's solution
  int max_reseed_calls = 4;           ///< extra calls per Solve for branch jumps
};

class MotionReachability final : public Reachability {
 public:
  /// `stub` must outlive this object; `cloud` may be null (no occupancy). The call deadline is
  /// `deadline` for every ComputeIk.
  MotionReachability(motion::v1::MotionPlanner::StubInterface& stub,
                     const MotionReachabilityOptions& options, const common::v1::JointState& start,
                     const motion::v1::PlanningScene& scene, const common::v1::PointCloud* cloud,
                     std::vector<uint32_t> fallback_ignore_labels,
                     std::chrono::system_clock::time_point deadline);

  absl::StatusOr<std::vector<Answer>> Solve(const std::vector<Query>& queries) override;

  /// ComputeIk calls made so far (tests and logs).
  int calls() const { return calls_; }

 private:
  /// One ComputeIk for `targets`, seeded by the start state with the group joints at `seed`
  /// (empty: the start state as is).
  absl::StatusOr<motion::v1::ComputeIkResponse> Call(const std::vector<const Query*>& targets,
                                                     const std::vector<uint32_t>& ignore_labels,
                                                     const std::vector<std::string>& group_names,
                                                     const std::vector<double>& seed);

  motion::v1::MotionPlanner::StubInterface& stub_;
  MotionReachabilityOptions options_;
  const common::v1::JointState& start_;
  /// The request's fixed part (group, scene with the cloud as occupancy), built once; each
  /// call sets its own targets, seed and ignored labels on it.
  motion::v1::ComputeIkRequest request_;
  std::vector<uint32_t> fallback_ignore_labels_;
  std::chrono::system_clock::time_point deadline_;
  int calls_ = 0;
};

}  // namespace cell::grasp
