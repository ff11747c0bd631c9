// Reachability of the best candidates (batched IK of pre-grasp, grasp and lift, one IK branch
// per candidate) and the final ranking with the stated score (planner_internal.h).
#include <algorithm>
#include <cmath>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "services/common/core/status_macros.h"
#include "services/grasp/core/planner_internal.h"

namespace cell::grasp::internal {
namespace {

bool ByScore(const Candidate& a, const Candidate& b) { return a.score > b.score; }

/// Accepts a fully scored candidate or rejects it as LOW_SCORE.
void Accept(Candidate c, double min_score, Work& work, std::vector<Candidate>& accepted) {
  if (c.score < min_score) {
    work.Reject(std::move(c), Rejection::kLowScore,
                absl::StrFormat("score %.3f < %.3f", c.score, min_score));
    return;
  }
  accepted.push_back(std::move(c));
}

}  // namespace

absl::Status RankWithReachability(const Model& model, const PlanGraspsIn& in,
                                  const RequestParams& params, Work& work,
                                  std::vector<Candidate>& out) {
  const GraspPlannerConfig& cfg = model.config;
  std::stable_sort(work.passed.begin(), work.passed.end(), ByScore);
  std::vector<Candidate> accepted;
  if (in.reachability == nullptr) {
    for (Candidate& c : work.passed) Accept(std::move(c), params.min_score, work, accepted);
  } else {
    const size_t batch = static_cast<size_t>(std::max(1, cfg.reachability_batch));
    size_t next = 0;
    while (next < work.passed.size()) {
      if (in.stop && in.stop()) break;
      // Enough reachable grasps: the rest, in geometric-score order, come after them (only
      // their reachability term could lift one above, and the IK is the search's dearest
      // step).
      if (accepted.size() >= params.max_grasps) break;
      const size_t end = std::min(work.passed.size(), next + batch);
      std::vector<Reachability::Query> queries;
      for (size_t i = next; i < end; ++i) {
        const Candidate& c = work.passed[i];
        const int base = static_cast<int>(queries.size());
        queries.push_back({c.X_B_T_pregrasp, -1, c.cloud_label, c.open_width});
        queries.push_back({c.X_B_T_grasp, base, c.cloud_label, c.open_width});
        queries.push_back({c.X_B_T_lift, base + 1, c.cloud_label, c.grasp_width});
      }
      CELL_ASSIGN_OR_RETURN(const std::vector<Reachability::Answer> answers,
                            in.reachability->Solve(queries));
      if (answers.size() != queries.size()) {
        return absl::InternalError(absl::StrCat("reachability answered ", answers.size(), " of ",
                                                queries.size(), " queries"));
      }
      for (size_t i = next; i < end; ++i) {
        Candidate& c = work.passed[i];
        const size_t q = 3 * (i - next);
        static const char* kPose[] = {"pre-grasp", "grasp", "lift"};
        int failed = -1;
        for (int k = 0; k < 3 && failed < 0; ++k) {
          if (!answers[q + k].reachable) failed = k;
        }
        if (failed >= 0) {
          const Reachability::Answer& a = answers[q + failed];
          const std::string why =
              absl::StrCat(kPose[failed], a.in_collision ? ": every IK solution collides"
                                                         : ": no IK within the joint limits");
          work.Reject(std::move(c),
                      failed == 2 ? Rejection::kTransferBlocked : Rejection::kUnreachable, why);
          continue;
        }
        double manipulability = answers[q].manipulability;
        for (int k = 1; k < 3; ++k) {
          manipulability = std::min(manipulability, answers[q + k].manipulability);
        }
        c.terms.reachability = std::clamp(manipulability / cfg.manipulability_full, 0.0, 1.0);
        c.score = TotalScore(c.terms, cfg.weights);
        c.grasp_joint_positions = answers[q + 1].positions;
        Accept(std::move(c), params.min_score, work, accepted);
      }
      next = end;
    }
  }
  std::stable_sort(accepted.begin(), accepted.end(), ByScore);
  if (accepted.size() > params.max_grasps) accepted.resize(params.max_grasps);
  out = std::move(accepted);
  return absl::OkStatus();
}

}  // namespace cell::grasp::internal
