#pragma once
// The grasp planner core: candidates for the target parts (model-based from the part
// library's annotations and the grasps sampled offline on the CAD, model-free on the scene
// cloud as the fallback), the checks in cost order (stroke and friction cone, slip torque,
// gripper collision at the grasp, approach and closing, reachability of pre-grasp, grasp and
// lift in one batched IK call), and the ranking by a stated score. Placement is
// placement.h's; this class wires it with reachability.
//
// Thread safety: immutable after Create; PlanGrasps / PlanPlacement may run concurrently.
#include <functional>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "absl/status/statusor.h"
#include "services/common/model/cell_description.h"
#include "services/common/model/part_library.h"
#include "services/grasp/core/collision.h"
#include "services/grasp/core/contact.h"
#include "services/grasp/core/grasp_types.h"
#include "services/grasp/core/placement.h"
#include "services/grasp/core/sampling.h"

namespace cell::grasp {

/// Batched IK for TCP poses, with collision checking against the request's scene (the motion
/// service behind a gRPC client, or the motion core in process).
class Reachability {
 public:
  virtual ~Reachability() = default;
  struct Query {
    Eigen::Isometry3d X_B_T = Eigen::Isometry3d::Identity();
    /// Solve from the solution of this earlier query of the same batch (-1: the start seed);
    /// lets pre-grasp, grasp and lift of one candidate stay on one IK branch.
    int seed_from = -1;
    /// Cloud label of the part the query grasps (Candidate::cloud_label; 0: none): its scene
    /// points are not obstacles for the IK's collision check.
    uint32_t cloud_label = 0;
    /// Jaw opening for the collision check, m (0: the adapter's default, the start state's):
    /// the candidate's approach opening at pre-grasp and grasp, its grasp width at the lift.
    double open_width = 0.0;
  };
  struct Answer {
    bool reachable = false;
    bool in_collision = false;      ///< solutions exist, all collide
    std::vector<double> positions;  ///< group joints, the nearest solution
    double manipulability = 0.0;    ///< m^3
  };
  /// One answer per query, in order. UNAVAILABLE when the solver does not answer; the request's
  /// scene and start state are the caller's (bound at construction of the implementation or
  /// passed by the planner's request).
  virtual absl::StatusOr<std::vector<Answer>> Solve(const std::vector<Query>& queries) = 0;
};

struct GraspPlannerConfig {
  std::string parts_dir;
  std::string model_cache_dir;              ///< "" for no disk cache of the sampled grasps
  std::map<std::string, Gripper> grippers;  ///< by name
  ScoreWeights weights;
  ModelSamplingOptions model_sampling;
  SceneSamplingOptions scene_sampling;
  WorldOptions world;
  PlacementConfig placement;
  /// Each annotated grasp is also tried backed off along its approach by these distances, m
  /// (the first must be 0: the annotation as written).
  std::vector<double> annotation_backoffs = {0.0, 0.006, 0.012, 0.018};
  double approach_distance = 0.08;  ///< m
  double lift_height = 0.12;        ///< m
  double open_margin = 0.012;       ///< m added to the grasp width for the approach
  double grip_force = 120.0;        ///< N per jaw (capped by the gripper)
  double close_speed = 0.05;        ///< m/s
  /// The slip check's torque and load must stay below the pads' friction limits divided by
  /// this (>= 1): oily cast surfaces, draft angles and worn pads hold less than the model.
  double slip_safety_factor = 1.5;
  double min_score = 0.2;
  uint32_t max_grasps = 4;
  /// Largest approach tilt from straight down for bin picks, rad.
  double max_approach_tilt = 0.8;
  /// Each model grasp is also turned about its closing axis in steps of 2π / roll_steps (the
  /// turns that keep the contacts are found when the part library loads); a target's grasp is
  /// also tried turned to the step nearest straight down when that brings its approach at
  /// least roll_min_gain closer to vertical (a part on its side is then taken from above).
  /// roll_steps < 2: no turns.
  int roll_steps = 24;
  double roll_min_gain = 0.15;  ///< rad
  /// Model-based grasps need a pose better than this (perception's estimate), m and rad.
  double max_position_stddev = 0.004;
  double max_rotation_stddev = 0.05;
  /// Manipulability at which the reachability term reaches 1, m^3.
  double manipulability_full = 0.05;
  /// Candidates checked for reachability per batch, best first; the batches stop once
  /// max_grasps candidates are reachable.
  int reachability_batch = 6;
  /// The search stops taking further target parts (in pickability order) once this many
  /// candidates passed the geometric checks and at least `min_targets` parts were tried.
  int enough_candidates = 24;
  size_t min_targets = 3;
};

struct PlanGraspsIn {
  std::vector<PartIn> parts;
  std::vector<std::string> target_instance_ids;  ///< empty: every pickable one
  SceneCloud cloud;
  Gripper gripper;  ///< resolved by the caller (configured or from the request)
  Bin bin;
  uint32_t max_grasps = 0;  ///< 0: configured
  double min_score = 0.0;   ///< 0: configured
  /// Model-free candidates for targets whose pose is uncertain, and for every target tried when
  /// no model-based candidate of any target passes.
  bool model_free_fallback = true;
  double approach_distance = 0.0;  ///< 0: configured
  double lift_height = 0.0;        ///< 0: configured
  /// The tcp's orientation in B in the carry posture the part is taken to after the lift (the
  /// transfer's goal): the slip check follows the hand there (CheckSlipCarried). None: the
  /// grasp's orientation only.
  std::optional<Eigen::Matrix3d> R_B_T_carry;
  uint32_t max_rejected_reported = 20;
  Reachability* reachability = nullptr;  ///< null: skipped (reachability terms 0)
  /// Deadline: true stops the search. Called from two threads at once (the planner checks
  /// two target parts at a time), so it must be thread-safe.
  std::function<bool()> stop;
};

struct PlanGraspsOut {
  bool ok = false;  ///< at least one grasp (else NO_GRASP)
  std::string message;
  std::vector<Candidate> grasps;    ///< best first
  std::vector<Candidate> rejected;  ///< up to max_rejected_reported
  uint32_t candidates_generated = 0;
  std::map<Source, uint32_t> candidates_by_source;  ///< the same, by source (metrics)
  std::map<Rejection, uint32_t> rejection_counts;   ///< complete
  double planning_time_s = 0.0;
  std::map<std::string, double> stage_seconds;  ///< "candidates", "checks", "reachability", ...
};

class GraspPlanner {
 public:
  /// Loads the part library, analyses its annotated grasps and samples (or reads from the
  /// cache) the offline grasps for every configured gripper.
  static absl::StatusOr<std::unique_ptr<GraspPlanner>> Create(const GraspPlannerConfig& config,
                                                              const model::CellDescription& cell);
  ~GraspPlanner();

  /// INVALID_ARGUMENT naming the field: no parts, unknown part type ("parts[2].part_type"),
  /// NaN pose, unknown target id, empty cloud when the model-free fallback needs one, bad
  /// gripper, bad bin. UNAVAILABLE passed on from reachability.
  absl::StatusOr<PlanGraspsOut> PlanGrasps(const PlanGraspsIn& in) const;

  struct PlacementIn {
    PlacementRequestIn request;  ///< part resolved from part_type by the caller or here
    std::string part_type;
    Gripper gripper;
    Reachability* reachability = nullptr;
  };
  absl::StatusOr<PlacementOut> PlanPlacement(const PlacementIn& in) const;

  const model::PartLibrary& parts() const;
  const GraspPlannerConfig& config() const;
  /// The model grasps of a part type for a gripper (annotations, then sampled), analysed.
  const std::vector<ModelGrasp>* ModelGrasps(const std::string& part_type,
                                             const std::string& gripper) const;

 private:
  GraspPlanner();
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace cell::grasp
