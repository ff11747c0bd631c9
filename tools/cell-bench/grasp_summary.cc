// The `grasp` suite's report: bench.md's keys, the suite's own figures and every scene's row
// (grasp_suite_internal.h).
#include <algorithm>
#include <cmath>
#include <map>
#include <string>
#include <vector>

#include "nlohmann/json.hpp"
#include "tools/cell-bench/grasp_suite_internal.h"

namespace cell::bench::grasp_bench {

void Summarize(const std::vector<Row>& rows, const GraspOptions& o, Report& report) {
  std::vector<double> plan_ms, reach_ms, excl_ms, pick_ms, detect_ms, generated, returned, calls;
  std::map<std::string, double> stages;
  std::map<grasp::Rejection, uint64_t> rejections;
  std::map<std::string, int> kinds;
  nlohmann::json failures = nlohmann::json::array(), per_scene = nlohmann::json::array();
  // The held part's true pose against the grasp's X_T_P, by stage (close, lift, ...).
  std::map<std::string, std::vector<double>> in_hand_shift, in_hand_rot;
  int ok = 0, planned = 0, first_look_no_grasp = 0, shakes = 0;
  for (const Row& r : rows) {
    ok += r.failure == Failure::kNone;
    detect_ms.push_back(r.detect_ms);
    first_look_no_grasp += r.shakes > 0 || r.failure == Failure::kNoGrasp;
    shakes += r.shakes;
    plan_ms.insert(plan_ms.end(), r.plan_ms_looks.begin(), r.plan_ms_looks.end());
    for (size_t k = 0; k < r.plan_ms_looks.size() && k < r.reach_ms_looks.size(); ++k) {
      reach_ms.push_back(r.reach_ms_looks[k]);
      excl_ms.push_back(r.plan_ms_looks[k] - r.reach_ms_looks[k]);
    }
    if (r.plan_ms >= 0) {
      ++planned;
      generated.push_back(r.generated);
      returned.push_back(r.returned);
      calls.push_back(r.reach_calls);
      for (const auto& [k, v] : r.stages) stages[k] += v;
      for (const auto& [k, v] : r.rejections) rejections[k] += v;
    }
    if (r.executed) pick_ms.push_back(r.exec.plan_ms);
    ++kinds[FailureName(r.failure)];
    if (r.failure != Failure::kNone) {
      failures.push_back({{"scene", r.index},
                          {"seed", r.seed},
                          {"kind", FailureName(r.failure)},
                          {"reason", r.reason}});
    }
    nlohmann::json s = {{"scene", r.index},
                        {"seed", r.seed},
                        {"instances", r.instances},
                        {"pickable", r.pickable},
                        {"cloud_points", r.cloud_points},
                        {"undetected", r.undetected},
                        {"detect_ms", r.detect_ms},
                        {"plan_grasps_ms", r.plan_ms},
                        {"reachability_ms", r.reach_ms},
                        {"reachability_calls", r.reach_calls},
                        {"candidates", r.generated},
                        {"grasps", r.returned},
                        {"grasp", r.grasp_name},
                        {"score", r.grasp_score},
                        {"shakes", r.shakes},
                        {"result", FailureName(r.failure)}};
    if (r.executed) {
      const grasp::Candidate& g = r.grasp;
      const Eigen::Vector3d mid_T =
          g.X_B_T_grasp.inverse() * (0.5 * (g.contact.left.p + g.contact.right.p));
      s["grasp_width_mm"] = g.grasp_width * 1e3;
      s["grip_force_n"] = g.grip_force;
      s["approach_tilt_deg"] =
          std::acos(std::clamp(-g.X_B_T_grasp.linear()(2, 2), -1.0, 1.0)) * 180 / M_PI;
      s["contact_z_mm"] = mid_T.z() * 1e3;
      s["plan_pick_ms"] = r.exec.plan_ms;
      s["target"] = r.exec.target.id;
      s["target_match_mm"] = r.exec.target.distance * 1e3;
      s["motion_s"] = r.exec.plan_duration_s;
      s["sim_s"] = r.exec.sim_s;
      s["claimed_points"] = r.claimed;
      if (!r.exec.new_collisions.empty()) s["collisions"] = r.exec.new_collisions;
      const motion::PlanTiming& t = r.exec.plan_timing;
      s["plan_pick_stage_ms"] = {{"setup", t.setup_s * 1e3},   {"ik", t.ik_s * 1e3},
                                 {"search", t.search_s * 1e3}, {"simplify", t.simplify_s * 1e3},
                                 {"timing", t.timing_s * 1e3}, {"validate", t.validate_s * 1e3}};
      for (const ExecResult::InHand& h : r.exec.in_hand) {
        s["in_hand"][h.after] = {{"shift_mm", h.shift_mm}, {"rot_deg", h.rot_deg}};
        in_hand_shift[h.after].push_back(h.shift_mm);
        in_hand_rot[h.after].push_back(h.rot_deg);
      }
      nlohmann::json segs = nlohmann::json::array();
      for (const SegmentRun& g : r.exec.segments) segs.push_back({g.name, g.outcome});
      s["segments"] = segs;
    }
    if (r.failure != Failure::kNone) s["reason"] = r.reason;
    if (!r.rejected.empty()) {
      nlohmann::json list = nlohmann::json::array();
      for (const grasp::Candidate& c : r.rejected) {
        list.push_back({{"instance", c.instance_id},
                        {"grasp", c.name},
                        {"reason", grasp::RejectionName(c.rejection)},
                        {"detail", c.detail}});
      }
      s["rejected"] = list;
    }
    per_scene.push_back(s);
  }
  const double n = static_cast<double>(rows.size());
  report.Set("scenes", rows.size());
  report.Set("parts", o.parts);
  report.Set("grasp_success_rate", ok / n);
  report.Set("no_grasp_first_look_rate", first_look_no_grasp / n);
  report.Set("shakes_total", shakes);
  report.Set("max_shakes", o.max_shakes);
  report.Set("time_ms_p50", Percentile(plan_ms, 0.5));
  report.Set("time_ms_p95", Percentile(plan_ms, 0.95));
  report.Set("reachability_ms_p50", Percentile(reach_ms, 0.5));
  report.Set("reachability_ms_p95", Percentile(reach_ms, 0.95));
  report.Set("time_excl_reachability_ms_p50", Percentile(excl_ms, 0.5));
  report.Set("reachability_calls_p50", Percentile(calls, 0.5));
  report.Set("plan_pick_ms_p50", Percentile(pick_ms, 0.5));
  report.Set("plan_pick_ms_p95", Percentile(pick_ms, 0.95));
  report.Set("detect_ms_p50", Percentile(detect_ms, 0.5));
  report.Set("candidates_generated_p50", Percentile(generated, 0.5));
  report.Set("grasps_returned_p50", Percentile(returned, 0.5));
  nlohmann::json stage_json = nlohmann::json::object();
  for (const auto& [k, v] : stages) stage_json[k] = planned > 0 ? v * 1e3 / planned : 0.0;
  report.Set("stage_ms_mean", stage_json);
  std::vector<std::pair<uint64_t, grasp::Rejection>> sorted;
  for (const auto& [k, v] : rejections) sorted.emplace_back(v, k);
  std::sort(sorted.begin(), sorted.end(), [](const auto& a, const auto& b) {
    return a.first != b.first ? a.first > b.first : a.second < b.second;
  });
  nlohmann::json rej = nlohmann::json::array();
  for (const auto& [count, why] : sorted)
    rej.push_back({{"reason", grasp::RejectionName(why)}, {"count", count}});
  report.Set("rejections", rej);
  nlohmann::json kind_json = nlohmann::json::object();
  for (const auto& [k, v] : kinds) kind_json[k] = v;
  report.Set("failure_kinds", kind_json);
  report.Set("failures", failures);
  report.Set("transfer_pose", o.transfer_pose);
  report.Set("base_pose",
             o.base == "localized"
                 ? std::string("localized (the true base, as LocateStation measures it)")
             : o.base == "bin" ? std::string("odometry corrected by the refined bin")
                               : std::string("odometry (what the robot believes)"));
  report.Set("target_margin_m", o.target_margin);
  nlohmann::json in_hand = nlohmann::json::object();
  for (const auto& [after, v] : in_hand_shift) {
    in_hand[after] = {{"shift_mm_p50", Percentile(v, 0.5)},
                      {"shift_mm_p95", Percentile(v, 0.95)},
                      {"rot_deg_p50", Percentile(in_hand_rot[after], 0.5)},
                      {"rot_deg_p95", Percentile(in_hand_rot[after], 0.95)}};
  }
  report.Set("in_hand_error", in_hand);
  report.Set("per_scene", per_scene);
}

}  // namespace cell::bench::grasp_bench
