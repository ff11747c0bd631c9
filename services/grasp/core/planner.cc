// The GraspPlanner's model and request plumbing (planner.h); the candidate checks are in
// planner_checks.cc, reachability and ranking in planner_rank.cc.
#include "services/grasp/core/planner.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>
#include <thread>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_join.h"
#include "services/common/core/status_macros.h"
#include "services/grasp/core/planner_internal.h"

namespace cell::grasp {
namespace internal {
namespace {

/// The same grasp with the fingers swapped: 180° about the approach axis.
Eigen::Isometry3d Flipped(const Eigen::Isometry3d& X_P_T) {
  return X_P_T * Eigen::Isometry3d(Eigen::AngleAxisd(M_PI, Eigen::Vector3d::UnitZ()));
}

std::vector<ModelGrasp> Analyse(const GraspPlannerConfig& config, const PreparedPart& part,
                                const Gripper& gripper) {
  ContactOptions contact;
  contact.friction_coefficient = FrictionFor(part, gripper);
  std::vector<ModelGrasp> out;
  for (const model::GraspAnnotation& a : part.type->grasps) {
    // The annotation as written, then backed off along the approach: a gripper whose
    // fingertips reach further than the annotation assumed would otherwise touch the support.
    for (const double depth : config.annotation_backoffs) {
      for (int flip = 0; flip < 2; ++flip) {
        ModelGrasp g;
        g.name = absl::StrCat(a.name, flip == 0 ? "" : "/swapped");
        if (depth > 0) absl::StrAppend(&g.name, "@", std::lround(depth * 1e3), "mm");
        g.source = Source::kAnnotation;
        const Eigen::Isometry3d X_P_T = a.X_P_tcp * Eigen::Translation3d(0.0, 0.0, -depth);
        g.X_P_T = flip == 0 ? X_P_T : Flipped(X_P_T);
        g.contact = AnalyzeContacts(*part.mesh, gripper, g.X_P_T, contact);
        if (g.contact.rejection != Rejection::kNone || !g.contact.found) continue;
        out.push_back(std::move(g));
      }
    }
  }
  return out;
}

absl::StatusOr<std::vector<ModelGrasp>> Sampled(const GraspPlannerConfig& config,
                                                const PreparedPart& part, const Gripper& gripper) {
  ModelSamplingOptions options = config.model_sampling;
  options.contact.friction_coefficient = FrictionFor(part, gripper);
  options.p_P_com = part.type->p_P_com;
  std::string path;
  if (!config.model_cache_dir.empty()) {
    path = config.model_cache_dir + "/" + ModelGraspsKey(part.mesh->mesh(), gripper, options) +
           ".grasps";
    std::ifstream in(path);
    if (in) {
      std::stringstream text;
      text << in.rdbuf();
      absl::StatusOr<std::vector<ModelGrasp>> cached = ParseModelGrasps(text.str());
      if (cached.ok()) return cached;  // a corrupt file is resampled and rewritten below
    }
  }
  std::vector<ModelGrasp> grasps = SampleModelGrasps(*part.mesh, gripper, options);
  if (!path.empty()) {
    std::error_code ec;
    std::filesystem::create_directories(config.model_cache_dir, ec);
    const std::string tmp = path + ".tmp";
    std::ofstream out(tmp);
    out << SerializeModelGrasps(grasps);
    out.close();
    if (out) std::filesystem::rename(tmp, path, ec);
  }
  return grasps;
}

absl::Status CheckPose(const Eigen::Isometry3d& X, const std::string& field) {
  if (!X.matrix().allFinite()) return absl::InvalidArgumentError(field + ": not finite");
  const Eigen::Matrix3d R = X.linear();
  if ((R.transpose() * R - Eigen::Matrix3d::Identity()).norm() > 1e-6 || R.determinant() < 0) {
    return absl::InvalidArgumentError(field + ": rotation is not orthonormal");
  }
  return absl::OkStatus();
}

}  // namespace

void Work::Reject(Candidate c, Rejection why, std::string detail) {
  ++counts[why];
  if (rejected.size() < max_rejected) {
    c.rejection = why;
    c.detail = std::move(detail);
    rejected.push_back(std::move(c));
  }
}

void Work::Merge(Work&& other) {
  passed.insert(passed.end(), std::make_move_iterator(other.passed.begin()),
                std::make_move_iterator(other.passed.end()));
  for (Candidate& c : other.rejected) {
    if (rejected.size() >= max_rejected) break;
    rejected.push_back(std::move(c));
  }
  for (const auto& [why, n] : other.counts) counts[why] += n;
  generated += other.generated;
  for (const auto& [source, n] : other.by_source) by_source[source] += n;
  own_grasps.merge(other.own_grasps);
}

absl::Status PrepareParts(Model& model) {
  for (const model::PartType& type : model.library.parts()) {
    PreparedPart part;
    part.type = &type;
    part.friction = type.material.friction;
    CELL_ASSIGN_OR_RETURN(model::TriangleMesh mesh, model::LoadMesh(type.mesh_ply));
    part.mesh = std::make_unique<MeshRaycaster>(mesh);
    for (const auto& [name, gripper] : model.config.grippers) {
      std::vector<ModelGrasp> grasps = Analyse(model.config, part, gripper);
      CELL_ASSIGN_OR_RETURN(std::vector<ModelGrasp> sampled, Sampled(model.config, part, gripper));
      grasps.insert(grasps.end(), sampled.begin(), sampled.end());
      std::vector<std::vector<RolledGrasp>>& rolls = part.rolls[name];
      ContactOptions contact = model.config.model_sampling.contact;
      contact.friction_coefficient = FrictionFor(part, gripper);
      for (const ModelGrasp& g : grasps) {
        rolls.push_back(RollAboutClosingAxis(*part.mesh, gripper, g, model.config.roll_steps,
                                             contact,
                                             model.config.model_sampling.min_antipodality));
      }
      part.grasps[name] = std::move(grasps);
    }
    model.parts.emplace(type.name, std::move(part));
  }
  return absl::OkStatus();
}

namespace {

/// The configured gripper's grasp list when the request's gripper is that one (same name and
/// geometry), else null.
const std::vector<ModelGrasp>* ConfiguredGrasps(const Model& model, const PreparedPart& part,
                                                const Gripper& gripper) {
  const auto configured = model.config.grippers.find(gripper.name);
  if (configured == model.config.grippers.end()) return nullptr;
  const Gripper& c = configured->second;
  const bool same = c.width_min == gripper.width_min && c.width_max == gripper.width_max &&
                    c.pad_length == gripper.pad_length && c.pad_width == gripper.pad_width &&
                    c.pad_center_z == gripper.pad_center_z &&
                    c.friction_coefficient == gripper.friction_coefficient;
  const auto it = part.grasps.find(gripper.name);
  return same && it != part.grasps.end() ? &it->second : nullptr;
}

}  // namespace

const std::vector<ModelGrasp>& GraspsFor(const Model& model, const PreparedPart& part,
                                         const Gripper& gripper, Work& work) {
  if (const std::vector<ModelGrasp>* c = ConfiguredGrasps(model, part, gripper)) return *c;
  // A request's own gripper: the annotations analysed for it (sampling is left to the
  // configured grippers; it costs too much per request).
  auto [it, fresh] = work.own_grasps.try_emplace(part.type->name);
  if (fresh) it->second = Analyse(model.config, part, gripper);
  return it->second;
}

const std::vector<std::vector<RolledGrasp>>* RollsFor(const Model& model, const PreparedPart& part,
                                                      const Gripper& gripper) {
  if (ConfiguredGrasps(model, part, gripper) == nullptr) return nullptr;
  const auto it = part.rolls.find(gripper.name);
  return it == part.rolls.end() ? nullptr : &it->second;
}

absl::Status ValidateRequest(const Model& model, const PlanGraspsIn& in) {
  if (in.parts.empty()) return absl::InvalidArgumentError("parts: empty (no part to grasp)");
  std::set<std::string> ids;
  for (size_t i = 0; i < in.parts.size(); ++i) {
    const PartIn& p = in.parts[i];
    const std::string f = absl::StrCat("parts[", i, "]");
    if (model.parts.count(p.part_type) == 0) {
      return absl::InvalidArgumentError(
          absl::StrCat(f, ".part_type: '", p.part_type, "' is not in the part library"));
    }
    CELL_RETURN_IF_ERROR(CheckPose(p.X_B_P, f + ".x_base_part"));
    if (p.instance_id.empty()) {
      return absl::InvalidArgumentError(absl::StrCat(f, ".instance_id: empty"));
    }
    if (!ids.insert(p.instance_id).second) {
      return absl::InvalidArgumentError(
          absl::StrCat(f, ".instance_id: '", p.instance_id, "' appears twice"));
    }
  }
  for (size_t k = 0; k < in.target_instance_ids.size(); ++k) {
    if (ids.count(in.target_instance_ids[k]) == 0) {
      return absl::InvalidArgumentError(absl::StrCat("target_instance_ids[", k, "]: '",
                                                     in.target_instance_ids[k],
                                                     "' is not among the parts"));
    }
  }
  CELL_RETURN_IF_ERROR(ValidateGripper(in.gripper, "gripper"));
  CELL_RETURN_IF_ERROR(CheckPose(in.bin.X_B_bin, "bin.x_base_bin"));
  // The bin's size and walls and the cloud's labels are GraspWorld::Create's to check.
  if (in.cloud.points.empty()) {
    return absl::InvalidArgumentError(
        "scene_cloud: empty (the scene is needed for collision checks)");
  }
  for (size_t i = 0; i < in.cloud.points.size(); ++i) {
    if (!in.cloud.points[i].allFinite()) {
      return absl::InvalidArgumentError(absl::StrCat("scene_cloud.points[", i, "]: not finite"));
    }
  }
  if (!(in.approach_distance >= 0) || !(in.lift_height >= 0) || !(in.min_score >= 0) ||
      !(in.min_score <= 1)) {
    return absl::InvalidArgumentError(
        absl::StrCat("options: approach_distance ", in.approach_distance, ", lift_height ",
                     in.lift_height, " must be >= 0 and min_score ", in.min_score, " in [0, 1]"));
  }
  return absl::OkStatus();
}

}  // namespace internal

struct GraspPlanner::Impl {
  internal::Model model;
};

GraspPlanner::GraspPlanner() : impl_(std::make_unique<Impl>()) {}
GraspPlanner::~GraspPlanner() = default;

absl::StatusOr<std::unique_ptr<GraspPlanner>> GraspPlanner::Create(
    const GraspPlannerConfig& config, const model::CellDescription& cell) {
  for (const auto& [name, gripper] : config.grippers) {
    CELL_RETURN_IF_ERROR(ValidateGripper(gripper, absl::StrCat("grippers.", name)));
  }
  std::unique_ptr<GraspPlanner> planner(new GraspPlanner());
  internal::Model& m = planner->impl_->model;
  m.config = config;
  CELL_ASSIGN_OR_RETURN(m.library, model::PartLibrary::Load(config.parts_dir));
  CELL_RETURN_IF_ERROR(internal::PrepareParts(m));
  m.placement = std::make_unique<PlacementPlanner>(cell, config.placement);
  return planner;
}

const model::PartLibrary& GraspPlanner::parts() const { return impl_->model.library; }
const GraspPlannerConfig& GraspPlanner::config() const { return impl_->model.config; }

const std::vector<ModelGrasp>* GraspPlanner::ModelGrasps(const std::string& part_type,
                                                         const std::string& gripper) const {
  const auto part = impl_->model.parts.find(part_type);
  if (part == impl_->model.parts.end()) return nullptr;
  const auto it = part->second.grasps.find(gripper);
  return it == part->second.grasps.end() ? nullptr : &it->second;
}

absl::StatusOr<PlanGraspsOut> GraspPlanner::PlanGrasps(const PlanGraspsIn& in) const {
  using Clock = std::chrono::steady_clock;
  const auto t0 = Clock::now();
  auto seconds_since = [](Clock::time_point t) {
    return std::chrono::duration<double>(Clock::now() - t).count();
  };
  const internal::Model& m = impl_->model;
  CELL_RETURN_IF_ERROR(internal::ValidateRequest(m, in));
  internal::RequestParams params;
  params.approach_distance =
      in.approach_distance > 0 ? in.approach_distance : m.config.approach_distance;
  params.lift_height = in.lift_height > 0 ? in.lift_height : m.config.lift_height;
  params.min_score = in.min_score > 0 ? in.min_score : m.config.min_score;
  params.max_grasps = in.max_grasps > 0 ? in.max_grasps : m.config.max_grasps;

  PlanGraspsOut out;
  const auto t_world = Clock::now();
  CELL_ASSIGN_OR_RETURN(std::unique_ptr<GraspWorld> world,
                        GraspWorld::Create(in.bin, in.parts, m.library, in.cloud, m.config.world));
  out.stage_seconds["world"] = seconds_since(t_world);

  // Targets: the named ones, or every pickable part in pickability order.
  std::vector<const PartIn*> targets;
  if (!in.target_instance_ids.empty()) {
    for (const std::string& id : in.target_instance_ids) {
      for (const PartIn& p : in.parts) {
        if (p.instance_id == id) targets.push_back(&p);
      }
    }
  } else {
    for (const PartIn& p : in.parts) {
      if (p.pickable) targets.push_back(&p);
    }
    std::stable_sort(targets.begin(), targets.end(), [](const PartIn* a, const PartIn* b) {
      return a->pickability > b->pickability;
    });
  }

  internal::Work work;
  work.max_rejected = in.max_rejected_reported;
  const auto t_checks = Clock::now();
  size_t considered = 0;
  auto uncertain = [&](const PartIn& p) {
    return p.position_stddev > m.config.max_position_stddev ||
           p.rotation_stddev > m.config.max_rotation_stddev;
  };
  auto check = [&](const PartIn& target, internal::Work& w) {
    internal::CheckTarget(m, in, params, target, *world, w);
    // A part whose pose is uncertain has only model-free grasps.
    if (in.model_free_fallback && uncertain(target)) {
      internal::CheckModelFree(m, in, params, target, *world, w);
    }
  };
  // Enough checked candidates for the ranking: the rest of the bin is left for next time.
  auto enough = [&] {
    return considered >= m.config.min_targets &&
           work.passed.size() >= static_cast<size_t>(m.config.enough_candidates);
  };
  // Two targets at a time, the second on its own thread (the checks only read the model and
  // the world), merged in target order: the outcome is the one-at-a-time outcome, a second
  // target checked past the stopping point is dropped.
  for (size_t i = 0; i < targets.size() && !enough(); i += 2) {
    if (in.stop && in.stop()) break;
    internal::Work second;
    second.max_rejected = work.max_rejected;
    std::thread other;
    if (i + 1 < targets.size()) other = std::thread([&] { check(*targets[i + 1], second); });
    check(*targets[i], work);
    if (other.joinable()) other.join();
    ++considered;
    if (i + 1 >= targets.size() || enough() || (in.stop && in.stop())) break;
    work.Merge(std::move(second));
    ++considered;
  }
  // No model-based grasp on any part: the model-free ones of the parts tried (sampling the
  // scene cloud costs more than the model grasps' checks, so only when they are all needed).
  const bool model_based_passed =
      std::any_of(work.passed.begin(), work.passed.end(),
                  [](const Candidate& c) { return c.source != Source::kModelFree; });
  if (in.model_free_fallback && !model_based_passed) {
    for (size_t i = 0; i < considered; ++i) {
      if (in.stop && in.stop()) break;
      if (!uncertain(*targets[i])) {
        internal::CheckModelFree(m, in, params, *targets[i], *world, work);
      }
    }
  }
  out.stage_seconds["checks"] = seconds_since(t_checks);

  const auto t_reach = Clock::now();
  CELL_RETURN_IF_ERROR(internal::RankWithReachability(m, in, params, work, out.grasps));
  out.stage_seconds["reachability_and_ranking"] = seconds_since(t_reach);

  out.candidates_generated = work.generated;
  out.candidates_by_source = work.by_source;
  out.rejection_counts = work.counts;
  out.rejected = std::move(work.rejected);
  out.ok = !out.grasps.empty();
  if (out.ok) {
    out.message =
        absl::StrCat(out.grasps.size(), " grasps from ", work.generated, " candidates on ",
                     considered, " of ", targets.size(), " target parts");
  } else {
    std::vector<std::pair<uint32_t, Rejection>> by_count;
    for (const auto& [reason, count] : out.rejection_counts) by_count.push_back({count, reason});
    std::sort(by_count.rbegin(), by_count.rend());
    std::vector<std::string> parts;
    for (const auto& [count, reason] : by_count) {
      parts.push_back(absl::StrCat(count, " ", RejectionName(reason)));
    }
    out.message = targets.empty() && work.generated == 0
                      ? "no grasp: no pickable part"
                      : absl::StrCat("no grasp: ", work.generated, " candidates; ",
                                     parts.empty() ? "none generated" : absl::StrJoin(parts, ", "));
  }
  out.planning_time_s = seconds_since(t0);
  return out;
}

absl::StatusOr<PlacementOut> GraspPlanner::PlanPlacement(const PlacementIn& in) const {
  const internal::Model& m = impl_->model;
  const auto part = m.parts.find(in.part_type);
  if (part == m.parts.end()) {
    return absl::InvalidArgumentError(
        absl::StrCat("part_type: '", in.part_type, "' is not in the part library"));
  }
  CELL_RETURN_IF_ERROR(ValidateGripper(in.gripper, "gripper"));
  if (!in.request.X_T_P.matrix().allFinite()) {
    return absl::InvalidArgumentError("x_tcp_part: not finite");
  }
  PlacementRequestIn request = in.request;
  request.part = part->second.type;
  PlacementOut out = m.placement->Plan(request, in.gripper);
  if (!out.ok) return out;
  if (const std::optional<SlipResult> slip =
          internal::SlipAtPlace(m, part->second, in.gripper, request, out);
      slip.has_value() && slip->rejection != Rejection::kNone) {
    out.ok = false;
    out.reasons.push_back(slip->rejection);
    out.message = absl::StrCat("the part would turn in the jaws at the place pose: ", slip->detail);
    return out;
  }
  if (in.reachability == nullptr) return out;
  std::vector<Reachability::Query> queries(3);
  queries[0].X_B_T = out.X_B_T_preplace;
  queries[1].X_B_T = out.X_B_T_place;
  queries[1].seed_from = 0;
  queries[2].X_B_T = out.X_B_T_retreat;
  queries[2].seed_from = 1;
  CELL_ASSIGN_OR_RETURN(const std::vector<Reachability::Answer> answers,
                        in.reachability->Solve(queries));
  static const char* kNames[] = {"pre-place", "place", "retreat"};
  for (size_t i = 0; i < answers.size() && i < 3; ++i) {
    if (!answers[i].reachable) {
      out.ok = false;
      out.reasons.push_back(Rejection::kUnreachable);
      out.message =
          absl::StrCat(kNames[i], answers[i].in_collision ? ": every IK solution collides"
                                                          : ": no IK within the joint limits");
      break;
    }
  }
  return out;
}

}  // namespace cell::grasp
