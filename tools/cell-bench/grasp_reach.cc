// Reachability for the grasp planner over the motion core's batched IK (grasp_reach.h).
#include "tools/cell-bench/grasp_reach.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <map>
#include <utility>

#include "absl/strings/str_cat.h"
#include "services/common/core/status_macros.h"

namespace cell::bench::grasp_bench {

using Clock = std::chrono::steady_clock;

uint32_t ColumnLabel(const std::vector<Eigen::Vector3f>& points_B,
                     const std::vector<uint32_t>& labels, const Eigen::Isometry3d& X_B_T,
                     double open_width) {
  const Eigen::Isometry3f X_T_B = X_B_T.inverse().cast<float>();
  const float half_x = 0.03f, half_y = static_cast<float>(open_width / 2 + 0.005);
  float nearest = std::numeric_limits<float>::infinity();
  uint32_t label = 0;
  for (size_t i = 0; i < points_B.size(); ++i) {
    const Eigen::Vector3f p = X_T_B * points_B[i];
    if (std::abs(p.x()) > half_x || std::abs(p.y()) > half_y || p.z() < -0.06f || p.z() > 0.3f) {
      continue;
    }
    if (p.z() < nearest) {
      nearest = p.z();
      label = labels[i];
    }
  }
  return label;
}

MotionReachability::MotionReachability(const motion::MotionPlanner& planner,
                                       motion::JointStateIn start, motion::SceneIn scene,
                                       const grasp::SceneCloud& cloud_B, ReachOptions options)
    : planner_(planner),
      start_(std::move(start)),
      scene_(std::move(scene)),
      options_(std::move(options)) {
  scene_.occupancy = motion::OccupancyIn();
  scene_.occupancy.frame = "base";
  scene_.occupancy.points.reserve(cloud_B.points.size());
  const bool labelled = cloud_B.labels.size() == cloud_B.points.size();
  for (size_t i = 0; i < cloud_B.points.size(); ++i) {
    scene_.occupancy.points.push_back(cloud_B.points[i].cast<double>());
    if (labelled && cloud_B.labels[i] != 0) {
      labelled_points_.push_back(cloud_B.points[i]);
      labelled_labels_.push_back(cloud_B.labels[i]);
    }
  }
  if (labelled) scene_.occupancy.labels = cloud_B.labels;
  scene_.gripper_width = options_.open_width;
}

absl::StatusOr<std::vector<MotionReachability::Solved>> MotionReachability::SolveGroup(
    const std::vector<int>& members, const std::vector<Query>& queries,
    const std::vector<std::vector<double>>& seeds, uint32_t ignore_label, uint32_t max_solutions) {
  motion::ComputeIkRequest request;
  request.group = options_.group;
  request.seed = start_;
  request.seed.velocity.clear();
  // From a seed the first attempt starts at it; ComputeIk's 0 means "configured", so a seeded
  // group asks for one restart and keeps only answers near the seed (below).
  const bool seeded = !seeds.empty() && !seeds.front().empty();
  request.restarts = seeded ? 1 : options_.restarts;
  request.max_solutions = max_solutions;
  request.scene = scene_;
  if (ignore_label != 0) request.scene->occupancy.ignore_labels = {ignore_label};
  for (size_t k = 0; k < members.size(); ++k) {
    motion::IkTargetIn target;
    target.X_base_tip = queries[static_cast<size_t>(members[k])].X_B_T;
    if (k < seeds.size()) target.seed_positions = seeds[k];
    request.targets.push_back(target);
  }
  absl::StatusOr<motion::ComputeIkResult> result = planner_.ComputeIk(request);
  ++stats_.ik_calls;
  if (!result.ok()) {
    return absl::UnavailableError(
        absl::StrCat("ComputeIk (group \"", options_.group, "\"): ", result.status().message()));
  }
  stats_.ik_seconds += result->compute_time_s;
  std::vector<Solved> out(members.size());
  for (size_t k = 0; k < members.size(); ++k) {
    const motion::IkResultOut& r = result->results[k];
    out[k].in_collision = r.outcome == motion::Outcome::kGoalInCollision;
    for (const motion::IkSolutionOut& sol : r.solutions) {
      if (seeded && sol.distance_from_seed > options_.max_branch_distance) {
        ++stats_.off_branch;  // only on another branch
        continue;
      }
      out[k].alternatives.push_back(sol);
    }
  }
  return out;
}

absl::StatusOr<std::vector<grasp::Reachability::Answer>> MotionReachability::Solve(
    const std::vector<Query>& queries) {
  const auto t0 = Clock::now();
  const size_t n = queries.size();
  // Wave of each query (0: from the start), its target label (inherited along seeds) and
  // whether others are seeded from it.
  std::vector<int> wave(n, 0), parent(n, -1);
  std::vector<uint32_t> label(n, 0);
  std::vector<bool> has_children(n, false);
  int waves = 1;
  for (size_t i = 0; i < n; ++i) {
    const int from = queries[i].seed_from;
    if (from >= 0 && static_cast<size_t>(from) < i) {
      parent[i] = from;
      wave[i] = wave[static_cast<size_t>(from)] + 1;
      label[i] = label[static_cast<size_t>(from)];
      has_children[static_cast<size_t>(from)] = true;
    } else {
      label[i] =
          ColumnLabel(labelled_points_, labelled_labels_, queries[i].X_B_T, options_.open_width);
    }
    waves = std::max(waves, wave[i] + 1);
  }
  std::vector<Solved> solved(n);
  for (int w = 0; w < waves; ++w) {
    // A query whose parent has no solution is not reachable on its branch: not solved. The
    // others are solved from their parent's nearest solution (round 0), those not reached from
    // the parent's next solutions in the next rounds; one ComputeIk call per label and round.
    std::vector<int> pending;
    for (size_t i = 0; i < n; ++i) {
      if (wave[i] != w) continue;
      if (parent[i] < 0 || !solved[static_cast<size_t>(parent[i])].alternatives.empty()) {
        pending.push_back(static_cast<int>(i));
      }
    }
    for (size_t round = 0; !pending.empty(); ++round) {
      std::map<std::pair<uint32_t, int>, std::vector<int>> groups;
      for (int i : pending) {
        const int key = options_.sequential ? i : -1;
        groups[{label[static_cast<size_t>(i)], key}].push_back(i);
      }
      std::vector<int> again;
      for (const auto& [key, members] : groups) {
        bool children = false;
        std::vector<std::vector<double>> seeds;
        for (int m : members) {
          children = children || has_children[static_cast<size_t>(m)];
          const int from = parent[static_cast<size_t>(m)];
          seeds.push_back(from < 0
                              ? std::vector<double>()
                              : solved[static_cast<size_t>(from)].alternatives[round].positions);
        }
        const uint32_t max_solutions = children ? options_.branch_alternatives : 1;
        CELL_ASSIGN_OR_RETURN(std::vector<Solved> got,
                              SolveGroup(members, queries, seeds, key.first, max_solutions));
        for (size_t k = 0; k < members.size(); ++k) {
          const size_t m = static_cast<size_t>(members[k]);
          const int from = parent[m];
          const bool more =
              from >= 0 && round + 1 < solved[static_cast<size_t>(from)].alternatives.size();
          if (got[k].alternatives.empty() && more) {
            solved[m].in_collision = solved[m].in_collision || got[k].in_collision;
            again.push_back(members[k]);
            continue;
          }
          const bool collided = solved[m].in_collision;
          solved[m] = std::move(got[k]);
          solved[m].in_collision = solved[m].in_collision || collided;
          // The parent answers with the solution its child was reached from.
          if (from >= 0 && round > 0 && !solved[m].alternatives.empty()) {
            std::vector<motion::IkSolutionOut>& alts =
                solved[static_cast<size_t>(from)].alternatives;
            std::swap(alts[0], alts[round]);
          }
        }
      }
      pending = std::move(again);
    }
  }
  std::vector<Answer> answers(n);
  for (size_t i = 0; i < n; ++i) {
    Answer& a = answers[i];
    a.reachable = !solved[i].alternatives.empty();
    a.in_collision = !a.reachable && solved[i].in_collision;
    if (a.reachable) {
      a.positions = solved[i].alternatives.front().positions;
      a.manipulability = solved[i].alternatives.front().manipulability;
    }
    stats_.reachable += a.reachable;
    stats_.in_collision += a.in_collision;
  }
  ++stats_.solves;
  stats_.queries += static_cast<int>(n);
  stats_.seconds += std::chrono::duration<double>(Clock::now() - t0).count();
  return answers;
}

}  // namespace cell::bench::grasp_bench
