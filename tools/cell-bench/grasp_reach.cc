// Reachability for the grasp planner over the motion core's batched IK (grasp_reach.h).
#include "tools/cell-bench/grasp_reach.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <map>
#include <set>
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
    const std::vector<std::vector<double>>& seeds, const std::vector<uint32_t>& ignore_labels,
    uint32_t max_solutions) {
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
  request.scene->occupancy.ignore_labels = ignore_labels;
  for (size_t k = 0; k < members.size(); ++k) {
    motion::IkTargetIn target;
    target.X_base_tip = queries[static_cast<size_t>(members[k])].X_B_T;
    if (k < seeds.size()) target.seed_positions = seeds[k];
    target.gripper_width = queries[static_cast<size_t>(members[k])].open_width;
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
  // One ComputeIk call for `members` (one per member when sequential), each from its seed
  // (empty: the start), the target points of all of them ignored.
  auto solve = [&](const std::vector<int>& members, const std::vector<std::vector<double>>& seeds,
                   std::vector<Solved>* got) -> absl::Status {
    std::map<int, std::vector<size_t>> groups;  // key -> indices
    for (size_t k = 0; k < members.size(); ++k) {
      groups[options_.sequential ? members[k] : -1].push_back(k);
    }
    got->assign(members.size(), Solved());
    for (const auto& [key, idx] : groups) {
      std::vector<int> m;
      std::vector<std::vector<double>> sd;
      std::set<uint32_t> ignore;
      bool children = false;
      for (size_t k : idx) {
        m.push_back(members[k]);
        sd.push_back(seeds[k]);
        children = children || has_children[static_cast<size_t>(members[k])];
        const uint32_t l = label[static_cast<size_t>(members[k])];
        if (l != 0) ignore.insert(l);
      }
      const uint32_t max_solutions = children ? options_.branch_alternatives : 1;
      CELL_ASSIGN_OR_RETURN(
          std::vector<Solved> r,
          SolveGroup(m, queries, sd, {ignore.begin(), ignore.end()}, max_solutions));
      for (size_t j = 0; j < idx.size(); ++j) (*got)[idx[j]] = std::move(r[j]);
    }
    return absl::OkStatus();
  };
  for (int w = 0; w < waves; ++w) {
    // The children of each parent (wave 0: the start's). A query whose parent has no solution
    // is not reachable on its branch: not solved.
    std::map<int, std::vector<int>> family;
    for (size_t i = 0; i < n; ++i) {
      if (wave[i] != w) continue;
      if (parent[i] < 0 || !solved[static_cast<size_t>(parent[i])].alternatives.empty()) {
        family[parent[i]].push_back(static_cast<int>(i));
      }
    }
    // Round k solves every unresolved family from its parent's k-th solution (nearest first),
    // all families in one call per label; a family keeps the round that reached most of its
    // children (all of them resolves it), and its parent answers with that round's solution,
    // so siblings and parent stay on one branch.
    struct Best {
      int reached = -1;
      size_t round = 0;
      std::vector<Solved> children;
    };
    std::map<int, Best> best;
    for (size_t round = 0;; ++round) {
      std::vector<int> members;
      std::vector<std::vector<double>> seeds;
      std::vector<int> families;
      for (const auto& [from, children] : family) {
        const size_t alternatives =
            from < 0 ? 1 : solved[static_cast<size_t>(from)].alternatives.size();
        const auto it = best.find(from);
        const bool resolved =
            it != best.end() && it->second.reached == static_cast<int>(children.size());
        if (resolved || round >= alternatives) continue;
        families.push_back(from);
        for (int c : children) {
          members.push_back(c);
          seeds.push_back(from < 0
                              ? std::vector<double>()
                              : solved[static_cast<size_t>(from)].alternatives[round].positions);
        }
      }
      if (members.empty()) break;
      std::vector<Solved> got;
      CELL_RETURN_IF_ERROR(solve(members, seeds, &got));
      size_t k = 0;
      for (int from : families) {
        const std::vector<int>& children = family[from];
        std::vector<Solved> mine(got.begin() + static_cast<long>(k),
                                 got.begin() + static_cast<long>(k + children.size()));
        k += children.size();
        int reached = 0;
        for (const Solved& r : mine) reached += !r.alternatives.empty();
        Best& b = best[from];
        if (b.children.empty()) b.children.resize(children.size());
        for (size_t c = 0; c < children.size(); ++c) {
          b.children[c].in_collision = b.children[c].in_collision || mine[c].in_collision;
        }
        if (reached > b.reached) {
          for (size_t c = 0; c < children.size(); ++c) {
            const bool collided = b.children[c].in_collision;
            b.children[c] = std::move(mine[c]);
            b.children[c].in_collision = b.children[c].in_collision || collided;
          }
          b.reached = reached;
          b.round = round;
        }
      }
    }
    for (auto& [from, b] : best) {
      const std::vector<int>& children = family[from];
      for (size_t c = 0; c < children.size(); ++c) {
        solved[static_cast<size_t>(children[c])] = std::move(b.children[c]);
      }
      if (from >= 0 && b.round > 0) {
        std::vector<motion::IkSolutionOut>& alts = solved[static_cast<size_t>(from)].alternatives;
        std::swap(alts[0], alts[b.round]);
      }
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
