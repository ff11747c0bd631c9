#pragma once
// Grasp candidates that do not come from the part library's annotations:
//  - offline, from the CAD mesh: antipodal point pairs sampled on the surface, each closing
//    axis turned into several approach directions (GRASP_SOURCE_MODEL_SAMPLED), analysed with
//    contact.h and kept when they pass; computed once per part type and gripper (cached);
//  - model-free, on the segmented scene cloud (GPD-style): antipodal pairs of scene points of
//    one region with estimated normals, approached from above (GRASP_SOURCE_MODEL_FREE), for a
//    part whose pose is uncertain. Fixed seeds: the same input gives the same candidates.
// Thread safety: pure functions (a MeshRaycaster is shared read-only).
#include <cstdint>
#include <string>
#include <vector>

#include "absl/status/statusor.h"
#include "services/grasp/core/contact.h"
#include "services/grasp/core/grasp_types.h"

namespace cell::grasp {

struct ModelSamplingOptions {
  int surface_samples = 1200;  ///< surface points tried as the first contact
  int approach_angles = 8;     ///< approach directions around each closing axis
  /// Pad depths along the approach: the contact midpoint from the pad centre (depth 0) to
  /// 0.3 pad_length towards the fingertip (depth n-1), evenly.
  int depths = 2;
  double min_antipodality = 0.9;  ///< cos of the largest normal-to-axis angle kept
  int max_grasps = 192;  ///< best kept (antipodality, lever of the weight, friction margin)
  /// The part's centre of mass in P: grasps whose closing axis passes nearer it are kept first.
  Eigen::Vector3d p_P_com = Eigen::Vector3d::Zero();
  uint64_t seed = 1;
  ContactOptions contact;
};

/// Samples antipodal grasps on the mesh the raycaster holds (in P; Nguyen 1988 antipodal
/// pairs, sampled as in ten Pas et al. 2017): area-weighted surface points p (normal n, fixed
/// seed), a ray along -n through the part to the opposite surface q; pairs whose normals are
/// antipodal (-n_q·n >= min_antipodality) and whose width is within the stroke give a closing
/// axis y_T = (n - n_q)/|n - n_q| through their midpoint, turned into approach_angles approach
/// directions z_T perpendicular to it and `depths` TCP positions along each. A pose is kept
/// when the palm and the open fingers are clear of the part and AnalyzeContacts passes with
/// antipodality >= min_antipodality; near-duplicates (TCP within 3 mm and orientation within
/// 0.2 rad, the 180° turn about the approach included) keep the better one; the best
/// max_grasps by antipodality (to 1e-3), then the distance of the centre of mass from the
/// closing axis (to 5 mm: the weight's lever in the worst orientation), then friction margin
/// (to 1e-3; ties round-robin over the
/// pairs, each pair's poses in a shuffled order, so the kept grasps spread over the part and
/// the approach directions) are returned, named "s0", "s1", ... in that order, source
/// kModelSampled, contacts in P. Deterministic.
std::vector<ModelGrasp> SampleModelGrasps(const MeshRaycaster& part, const Gripper& gripper,
                                          const ModelSamplingOptions& options);

/// A digest of the sampled grasps' inputs (mesh vertices and triangles, gripper geometry and
/// stroke, options) for the disk cache: 16 hex digits of FNV-1a 64 (not cryptographic; it
/// tells a stale cache file from a current one).
std::string ModelGraspsKey(const model::TriangleMesh& mesh, const Gripper& gripper,
                           const ModelSamplingOptions& options);
/// The cache file format: text, first line "CELLGRS1", then "count N" and per grasp the lines
/// grasp/source/X_P_T/contact/left/right/detail/end; numbers as %.17g, so a round trip is
/// exact. INVALID_ARGUMENT naming the line ("model grasp cache line 7: ...") for a corrupt or
/// truncated file.
std::string SerializeModelGrasps(const std::vector<ModelGrasp>& grasps);
absl::StatusOr<std::vector<ModelGrasp>> ParseModelGrasps(const std::string& text);

/// True when the palm and the fingers opened to `width` (<= 0: fully open) at X_P_T are clear
/// of the part (touching is not colliding: the shapes are shrunk by 0.2 mm).
bool GripperClearOfPart(const MeshRaycaster& part, const Gripper& gripper,
                        const Eigen::Isometry3d& X_P_T, double width = 0.0);

/// True when the palm at X_P_T, grown by `margin` on every side, is clear of the part. The
/// motion planner holds the part with only the fingers allowed to touch it, so a grasp whose
/// palm merely touches the part (which GripperClearOfPart lets pass) cannot be lifted.
bool PalmClearOfPart(const MeshRaycaster& part, const Gripper& gripper,
                     const Eigen::Isometry3d& X_P_T, double margin);

/// A model grasp turned about its closing axis: same contact points, another approach.
struct RolledGrasp {
  double angle = 0.0;  ///< rad, about T's y axis through the contact midpoint
  Eigen::Isometry3d X_P_T = Eigen::Isometry3d::Identity();
  ContactResult contact;  ///< in P
};

/// The model grasp `grasp` turned about its closing axis (T's y, through the midpoint of its
/// contacts) by k · 2π / `steps`, k = 1 .. steps - 1: a parallel gripper keeps the same
/// contacts when its approach rotates about the closing axis, so one antipodal pair can be
/// approached from any side its geometry leaves free. Kept are the turns whose palm and open
/// fingers clear the part and whose AnalyzeContacts passes with antipodality >=
/// `min_antipodality` (the pads cover another patch at another angle). Deterministic.
std::vector<RolledGrasp> RollAboutClosingAxis(const MeshRaycaster& part, const Gripper& gripper,
                                              const ModelGrasp& grasp, int steps,
                                              const ContactOptions& contact,
                                              double min_antipodality);

/// The turn about T's y axis through `pivot_T` (a point in T) by `angle`: X_P_T · that turn.
Eigen::Isometry3d RolledPose(const Eigen::Isometry3d& X_P_T, const Eigen::Vector3d& pivot_T,
                             double angle);

struct SceneSamplingOptions {
  int samples = 200;             ///< seed points tried
  double normal_radius = 0.008;  ///< m, for normals of the region
  double min_antipodality = 0.85;
  /// Largest angle between the approach and straight down (base -z), rad.
  double max_approach_tilt = 0.6;
  int approach_angles = 4;
  uint64_t seed = 1;
  int max_candidates = 32;             ///< best kept (antipodality, then friction margin)
  double friction_coefficient = 0.45;  ///< when the gripper's is 0
};

/// Model-free candidates on the points with label `label` (or all points when label == 0) of
/// the scene cloud, in B (GPD-style, ten Pas et al. 2017, on a single region):
///  - the region is thinned to a voxel grid of normal_radius / 3; normals by PCA over the
///    neighbours within normal_radius (a uniform grid), oriented to +z of B (the camera looks
///    down), steep ones (|n_z| < 0.5) away from the region's centroid instead;
///  - seeds whose normal can be a closing axis within max_approach_tilt of horizontal; for each
///    the farthest point q along -n within the stroke (within 3 mm of the line) whose normal
///    is antipodal; closing axis y_T = (n - n_q)/|n - n_q|;
///  - approach_angles approaches z_T perpendicular to it, straight down first, within
///    max_approach_tilt of -z; the TCP puts the pad centre at the pair's midpoint, raised
///    along the approach when a fingertip corner would pass below 2 mm above the region's
///    lowest point (B z: what the part lies on), as long as the pad still covers the midpoint;
///  - the contacts are the region's extreme points along y_T within the pads' sweep (as the
///    fingers close), normals the mean of their patch; kept when both pads touch, the width
///    is within the stroke and the contacts are antipodal and inside the friction cone;
///    near-duplicates removed; best max_candidates, named "f0", "f1", ...
/// Candidates: X_B_T_grasp (pregrasp and lift = grasp, left to the planner), open_width =
/// width_max, grasp_width and contact figures in B, cloud_label = label, no instance.
/// Empty when the labels do not match the points. Deterministic.
std::vector<Candidate> SampleSceneGrasps(const SceneCloud& cloud, uint32_t label,
                                         const Gripper& gripper,
                                         const SceneSamplingOptions& options);

}  // namespace cell::grasp
