// Candidate generation and the geometric checks of the GraspPlanner, cheapest first: pose
// certainty, approach direction, slip torque, the open gripper at the grasp, the approach, the
// closing sweep; then the clearance and the score without reachability (planner_internal.h).
#include <algorithm>
#include <array>
#include <cmath>
#include <set>
#include <string>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "services/grasp/core/planner_internal.h"
#include "services/grasp/core/slip.h"

namespace cell::grasp::internal {
namespace {

Contact ToBase(const Contact& c, const Eigen::Isometry3d& X_B_P) {
  return {X_B_P * c.p, X_B_P.linear() * c.n};
}

/// Angle of the approach (T z) from straight down (base -z), rad.
double Tilt(const Eigen::Isometry3d& X_B_T) {
  return std::acos(std::clamp(-X_B_T.linear()(2, 2), -1.0, 1.0));
}

/// Fills the poses and hand-held figures of a candidate whose grasp pose is known.
void Complete(const GraspPlannerConfig& cfg, const RequestParams& params, const Gripper& g,
              Candidate& c) {
  c.X_B_T_pregrasp = c.X_B_T_grasp * Eigen::Translation3d(0.0, 0.0, -params.approach_distance);
  c.X_B_T_lift = Eigen::Translation3d(0.0, 0.0, params.lift_height) * c.X_B_T_grasp;
  c.open_width = std::min(g.width_max, c.grasp_width + cfg.open_margin);
  c.grip_force = std::min(g.force_max, cfg.grip_force);
}

/// The checks every candidate goes through; false (and rejected) at the first failure.
bool Geometric(const Model& model, const PlanGraspsIn& in, const PartIn& target,
               const GraspWorld& world, Candidate& c, Work& work) {
  const GraspPlannerConfig& cfg = model.config;
  const double tilt = Tilt(c.X_B_T_grasp);
  if (tilt > cfg.max_approach_tilt) {
    work.Reject(std::move(c), Rejection::kCollisionApproach,
                absl::StrFormat("approach %.2f rad from straight down (limit %.2f): it would come "
                                "through the part's support",
                                tilt, cfg.max_approach_tilt));
    return false;
  }
  const auto part = model.parts.find(target.part_type);
  if (part != model.parts.end()) {
    const SlipInput s = HoldSlipInput(
        cfg, part->second, in.gripper, target.X_B_P, 0.5 * (c.contact.left.p + c.contact.right.p),
        c.X_B_T_grasp.linear().col(1), c.grip_force, c.contact.patch_radius);
    const SlipResult slip = CheckSlipCarried(s, c.X_B_T_grasp.linear(), in.R_B_T_carry);
    if (slip.rejection != Rejection::kNone) {
      work.Reject(std::move(c), slip.rejection, slip.detail);
      return false;
    }
    c.terms.slip_margin = slip.margin;
  }
  // The target itself, as the jaws open for the approach (the other checks leave the target
  // out, and the offline grasps were checked fully open): fingers opened only to the grasp
  // width plus the margin can come down on the part's body below the contacts.
  if (part != model.parts.end() && part->second.mesh != nullptr &&
      !GripperClearOfPart(*part->second.mesh, in.gripper, target.X_B_P.inverse() * c.X_B_T_grasp,
                          c.open_width)) {
    work.Reject(std::move(c), Rejection::kCollisionTarget,
                absl::StrFormat("the fingers opened to %.1f mm come down on the part itself",
                                1e3 * c.open_width));
    return false;
  }
  // The palm, which the held part may not touch on the lift (only the fingers may).
  constexpr double kPalmMargin = 5e-4;  // m
  if (part != model.parts.end() && part->second.mesh != nullptr &&
      !PalmClearOfPart(*part->second.mesh, in.gripper, target.X_B_P.inverse() * c.X_B_T_grasp,
                       kPalmMargin)) {
    work.Reject(std::move(c), Rejection::kCollisionTarget,
                absl::StrFormat("the palm comes within %.1f mm of the part", 1e3 * kPalmMargin));
    return false;
  }
  const CollisionResult at_grasp =
      world.CheckGripper(in.gripper, c.X_B_T_grasp, c.open_width, c.instance_id, c.cloud_label);
  if (at_grasp.rejection != Rejection::kNone) {
    work.Reject(std::move(c), at_grasp.rejection, at_grasp.detail);
    return false;
  }
  const CollisionResult approach_path = world.CheckApproach(
      in.gripper, c.X_B_T_pregrasp, c.X_B_T_grasp, c.open_width, c.instance_id, c.cloud_label);
  if (approach_path.rejection != Rejection::kNone) {
    work.Reject(std::move(c), approach_path.rejection, approach_path.detail);
    return false;
  }
  const CollisionResult closing = world.CheckClosing(in.gripper, c.X_B_T_grasp, c.open_width,
                                                     c.grasp_width, c.instance_id, c.cloud_label);
  if (closing.rejection != Rejection::kNone) {
    work.Reject(std::move(c), closing.rejection, closing.detail);
    return false;
  }
  const CollisionResult lift = world.CheckLift(in.gripper, c.X_B_T_grasp, c.X_B_T_lift,
                                               c.grasp_width, c.instance_id, c.cloud_label);
  if (lift.rejection != Rejection::kNone) {
    work.Reject(std::move(c), lift.rejection, lift.detail);
    return false;
  }
  auto [at, fresh] = work.lifted.try_emplace(c.instance_id);
  if (fresh) {
    at->second = world.CheckLiftedPart(
        c.instance_id, c.X_B_T_lift.translation() - c.X_B_T_grasp.translation(), c.cloud_label);
  }
  const CollisionResult& lifted = at->second;
  if (lifted.rejection != Rejection::kNone) {
    work.Reject(std::move(c), lifted.rejection, lifted.detail);
    return false;
  }
  const double clearance =
      world.Clearance(in.gripper, c.X_B_T_grasp, c.open_width, c.instance_id, c.cloud_label);
  c.terms.clearance = std::clamp(clearance / cfg.world.clearance_full, 0.0, 1.0);
  c.terms.antipodality = c.contact.antipodality;
  c.terms.friction_margin = c.contact.friction_margin;
  c.terms.pickability = std::clamp(target.pickability, 0.0, 1.0);
  c.score = TotalScore(c.terms, cfg.weights);
  return true;
}

/// The turn of a grasp whose approach is nearest straight down at the part's pose, or null.
const RolledGrasp* MostVertical(const std::vector<RolledGrasp>& rolls,
                                const Eigen::Isometry3d& X_B_P, double* tilt) {
  const RolledGrasp* best = nullptr;
  double best_down = -2.0;
  for (const RolledGrasp& r : rolls) {
    const double down = -(X_B_P.linear().row(2).dot(r.X_P_T.linear().col(2)));
    if (down > best_down) {
      best_down = down;
      best = &r;
    }
  }
  *tilt = std::acos(std::clamp(best_down, -1.0, 1.0));
  return best;
}

/// A key that is equal for grasp poses within ~1 mm and ~0.05 in their axes (the turns of the
/// sampled approaches of one antipodal pair land on the same poses).
std::array<int64_t, 9> PoseKey(const Eigen::Isometry3d& X_P_T) {
  std::array<int64_t, 9> k{};
  for (int i = 0; i < 3; ++i) {
    k[i] = std::llround(X_P_T.translation()[i] * 1e3);
    k[3 + i] = std::llround(X_P_T.linear()(i, 1) * 20.0);
    k[6 + i] = std::llround(X_P_T.linear()(i, 2) * 20.0);
  }
  return k;
}

}  // namespace

void CheckTarget(const Model& model, const PlanGraspsIn& in, const RequestParams& params,
                 const PartIn& target, const GraspWorld& world, Work& work) {
  const GraspPlannerConfig& cfg = model.config;
  const PreparedPart& part = model.parts.at(target.part_type);
  const bool uncertain = target.position_stddev > cfg.max_position_stddev ||
                         target.rotation_stddev > cfg.max_rotation_stddev;
  const std::vector<ModelGrasp>& grasps = GraspsFor(model, part, in.gripper, work);
  const std::vector<std::vector<RolledGrasp>>* rolls = RollsFor(model, part, in.gripper);
  // Backed-off variants ("name@6mm") are tried only while the annotation has no passing
  // variant yet: they are the same grasp, and one of them is enough. Turned variants
  // ("name~r45") likewise within their family, and a turn that lands on a pose already tried
  // is not tried again.
  std::set<std::string> passed;
  std::set<std::array<int64_t, 9>> turned;
  auto try_grasp = [&](const std::string& name, const std::string& base, Source source,
                       const Eigen::Isometry3d& X_P_T, const ContactResult& contact) {
    if (passed.count(base) > 0) return;
    Candidate c;
    c.instance_id = target.instance_id;
    c.part_type = target.part_type;
    c.cloud_label = target.cloud_label;
    c.source = source;
    c.name = name;
    c.X_B_T_grasp = target.X_B_P * X_P_T;
    c.X_T_P = X_P_T.inverse();
    c.grasp_width = contact.width;
    c.contact = contact;
    c.contact.left = ToBase(contact.left, target.X_B_P);
    c.contact.right = ToBase(contact.right, target.X_B_P);
    Complete(cfg, params, in.gripper, c);
    ++work.generated;
    ++work.by_source[c.source];
    if (uncertain) {
      work.Reject(std::move(c), Rejection::kPoseUncertain,
                  absl::StrFormat("pose uncertain: position sd %.1f mm (limit %.1f), rotation sd "
                                  "%.3f rad (limit %.3f)",
                                  target.position_stddev * 1e3, cfg.max_position_stddev * 1e3,
                                  target.rotation_stddev, cfg.max_rotation_stddev));
      return;
    }
    if (Geometric(model, in, target, world, c, work)) {
      passed.insert(base);
      work.passed.push_back(std::move(c));
    }
  };
  for (size_t i = 0; i < grasps.size(); ++i) {
    if (in.stop && in.stop()) return;
    const ModelGrasp& g = grasps[i];
    const std::string base = g.name.substr(0, g.name.find('@'));
    // (A pose a turn of an earlier grasp already tried is not tried again either.)
    if (turned.insert(PoseKey(g.X_P_T)).second) {
      try_grasp(g.name, base, g.source, g.X_P_T, g.contact);
    }
    if (rolls == nullptr || i >= rolls->size()) continue;
    double tilt = 0.0;
    const RolledGrasp* r = MostVertical((*rolls)[i], target.X_B_P, &tilt);
    if (r == nullptr || tilt > cfg.max_approach_tilt ||
        tilt > Tilt(target.X_B_P * g.X_P_T) - cfg.roll_min_gain) {
      continue;
    }
    if (!turned.insert(PoseKey(r->X_P_T)).second) continue;
    const std::string suffix = absl::StrCat("~r", std::lround(r->angle * 180.0 / M_PI));
    try_grasp(g.name + suffix, base + "~r", g.source, r->X_P_T, r->contact);
  }
}

void CheckModelFree(const Model& model, const PlanGraspsIn& in, const RequestParams& params,
                    const PartIn& target, const GraspWorld& world, Work& work) {
  if (target.cloud_label == 0) return;
  std::vector<Candidate> sampled =
      SampleSceneGrasps(in.cloud, target.cloud_label, in.gripper, model.config.scene_sampling);
  for (Candidate& c : sampled) {
    if (in.stop && in.stop()) return;
    c.instance_id = target.instance_id;
    c.part_type = target.part_type;
    c.cloud_label = target.cloud_label;
    c.source = Source::kModelFree;
    c.X_T_P = c.X_B_T_grasp.inverse() * target.X_B_P;
    Complete(model.config, params, in.gripper, c);
    ++work.generated;
    ++work.by_source[c.source];
    if (Geometric(model, in, target, world, c, work)) work.passed.push_back(std::move(c));
  }
}

}  // namespace cell::grasp::internal
