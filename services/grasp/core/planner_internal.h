#pragma once
// Private pieces of the GraspPlanner (planner.h): the loaded model and the per-request steps.
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "services/grasp/core/planner.h"
#include "services/grasp/core/slip.h"

namespace cell::grasp::internal {

/// One part type prepared for grasping: its mesh for contacts, and its model grasps per
/// gripper name (annotations and their finger-swapped twins first, then sampled ones).
struct PreparedPart {
  const model::PartType* type = nullptr;
  std::unique_ptr<MeshRaycaster> mesh;
  double friction = 0.45;
  std::map<std::string, std::vector<ModelGrasp>> grasps;  ///< by gripper name
  /// Per gripper name, parallel to `grasps`: each grasp's valid turns about its closing axis.
  std::map<std::string, std::vector<std::vector<RolledGrasp>>> rolls;
};

/// The request-independent state.
struct Model {
  GraspPlannerConfig config;
  model::PartLibrary library;
  std::map<std::string, PreparedPart> parts;  ///< by part type
  std::unique_ptr<PlacementPlanner> placement;
};

/// Loads part meshes and analyses/samples the model grasps for every configured gripper.
absl::Status PrepareParts(Model& model);

/// The pads' friction coefficient: the gripper's when it states one, else the part material's.
double FrictionFor(const PreparedPart& part, const Gripper& gripper);

/// The slip check's input (slip.h) for `part` at X_B_P held by jaws whose contacts' midpoint is
/// p_B_contact_mid, closing along closing_axis_B with grip_force per jaw, divided by the
/// configured slip_safety_factor (oily cast surfaces, draft angles and worn pads hold less than
/// the nominal patch).
SlipInput HoldSlipInput(const GraspPlannerConfig& config, const PreparedPart& part,
                        const Gripper& gripper, const Eigen::Isometry3d& X_B_P,
                        const Eigen::Vector3d& p_B_contact_mid,
                        const Eigen::Vector3d& closing_axis_B, double grip_force,
                        double patch_radius);

/// The pick's slip check (slip.h) for the part held as request.X_T_P at the place pose of
/// `out` (turned there from request.X_B_T_hold when given); nullopt when the jaws would not
/// touch the part model as the grasp holds it (nothing to check).
std::optional<SlipResult> SlipAtPlace(const Model& m, const PreparedPart& part,
                                      const Gripper& gripper, const PlacementRequestIn& request,
                                      const PlacementOut& out);

struct Work;

/// The model grasps of `part` for `gripper`: the configured gripper's list when the names and
/// geometry match, else its annotations analysed for this request's gripper, once per part
/// type and request (kept in `work`).
const std::vector<ModelGrasp>& GraspsFor(const Model& model, const PreparedPart& part,
                                         const Gripper& gripper, Work& work);
/// The turns of those grasps (parallel to GraspsFor's list), or null for a request's own
/// gripper (its grasps are not turned: that costs too much per request).
const std::vector<std::vector<RolledGrasp>>* RollsFor(const Model& model, const PreparedPart& part,
                                                      const Gripper& gripper);

/// INVALID_ARGUMENT naming the field for a malformed request.
absl::Status ValidateRequest(const Model& model, const PlanGraspsIn& in);

/// The per-request working set: one candidate list and the complete rejection tally.
struct Work {
  std::vector<Candidate> passed;    ///< passed every geometric check, scored without reach
  std::vector<Candidate> rejected;  ///< the first max_rejected_reported rejections
  std::map<Rejection, uint32_t> counts;
  uint32_t generated = 0;
  std::map<Source, uint32_t> by_source;
  uint32_t max_rejected = 20;
  /// Annotations analysed for a request's own gripper, by part type (GraspsFor).
  std::map<std::string, std::vector<ModelGrasp>> own_grasps;
  /// GraspWorld::CheckLiftedPart by instance id: the same for every candidate of a part (the
  /// lift is straight up by the request's lift height).
  std::map<std::string, CollisionResult> lifted;
  void Reject(Candidate c, Rejection why, std::string detail);
  /// Appends `other` (a later target's work) as if it had been done here after this.
  void Merge(Work&& other);
};

struct RequestParams {
  double approach_distance = 0.0;
  double lift_height = 0.0;
  double min_score = 0.0;
  uint32_t max_grasps = 0;
};

/// Generates and checks (everything but reachability) the candidates of one target part.
void CheckTarget(const Model& model, const PlanGraspsIn& in, const RequestParams& params,
                 const PartIn& target, const GraspWorld& world, Work& work);

/// Model-free candidates on the target's labelled scene points through the same geometric
/// checks (for a part whose pose is uncertain or whose model grasps all failed).
void CheckModelFree(const Model& model, const PlanGraspsIn& in, const RequestParams& params,
                    const PartIn& target, const GraspWorld& world, Work& work);

/// Reachability of the best candidates in batches, best first, until max_grasps are reachable;
/// fills terms.reachability, the total score and IK seeds; moves the returned grasps to `out`.
absl::Status RankWithReachability(const Model& model, const PlanGraspsIn& in,
                                  const RequestParams& params, Work& work,
                                  std::vector<Candidate>& out);

}  // namespace cell::grasp::internal
