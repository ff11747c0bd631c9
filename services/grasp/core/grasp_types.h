#pragma once
// Types shared by the grasp planner's core modules (gripper, contact analysis, sampling, slip,
// collision, placement, ranking). They mirror protos/cell/grasp/v1 (the gRPC adapter converts);
// field paths in INVALID_ARGUMENT messages are the proto's ("gripper.model.width_max").
//
// Frames (Drake-style names, X_AB = pose of B in A): B robot base, P part model frame, T the
// TCP (z along the approach, out of the palm towards the part; y the closing axis; the left
// finger at +y), L the left finger frame (on its contact face, at +width/2 along T's y), bin
// the bin frame (centre of the inner floor, z up). Units SI, rad.
#include <cstdint>
#include <limits>
#include <string>
#include <vector>

#include "Eigen/Core"
#include "Eigen/Geometry"
#include "services/common/model/shapes.h"

namespace cell::grasp {

/// A parallel-jaw gripper (GripperModel in gripper.proto).
struct Gripper {
  std::string name;
  double width_min = 0.0;  ///< m, smallest opening between the pads
  double width_max = 0.0;  ///< m, stroke
  double force_max = 0.0;  ///< N
  double speed_max = 0.0;  ///< m/s
  Eigen::Isometry3d X_flange_tcp = Eigen::Isometry3d::Identity();
  /// Palm and housing (camera included) in T: X_T_shape.
  std::vector<model::PlacedShape> palm;
  /// Left finger in L: X_L_shape. The right finger is the left one mirrored about T's x-z
  /// plane (y → -y).
  std::vector<model::PlacedShape> finger;
  double pad_length = 0.0;            ///< m, along T's z
  double pad_width = 0.0;             ///< m, along T's x
  double friction_coefficient = 0.0;  ///< 0: the part material's
  /// Where the pads are along T's z: pad centre z in T (the pad spans ±pad_length/2), m.
  double pad_center_z = 0.0;
};

/// Why a candidate is rejected (RejectionReason in gripper.proto, same order).
enum class Rejection {
  kNone = 0,
  kCollisionBinWall,
  kCollisionBinRim,
  kCollisionNeighbour,
  kCollisionScene,
  kCollisionApproach,
  kCollisionClosing,
  kWidthOutOfStroke,
  kFrictionCone,
  kSlipTorque,
  kUnreachable,
  kTransferBlocked,
  kPoseUncertain,
  kLowScore,
  kCollisionTarget,
};
const char* RejectionName(Rejection r);  ///< "COLLISION_BIN_WALL", ...
constexpr int kRejectionCount = 15;

/// The bin (BinModel in gripper.proto).
struct Bin {
  Eigen::Isometry3d X_B_bin = Eigen::Isometry3d::Identity();
  Eigen::Vector3d inner_size = Eigen::Vector3d::Zero();  ///< x, y, wall height z
  double wall_thickness = 0.0;
  double wall_clearance = 0.0;
};

/// A detected part (perception's PartInstance, the fields grasp planning uses).
struct PartIn {
  std::string instance_id;
  uint32_t cloud_label = 0;
  std::string part_type;
  Eigen::Isometry3d X_B_P = Eigen::Isometry3d::Identity();
  double pickability = 0.0;
  bool pickable = false;         ///< perception's rejection == NONE
  double position_stddev = 0.0;  ///< m
  double rotation_stddev = 0.0;  ///< rad
};

/// The labelled scene cloud in B (perception's scene_cloud).
struct SceneCloud {
  std::vector<Eigen::Vector3f> points;
  std::vector<uint32_t> labels;  ///< parallel to points, or empty (all unlabelled)
};

/// One contact of a finger pad with the part.
struct Contact {
  Eigen::Vector3d p = Eigen::Vector3d::Zero();  ///< point, in the frame of the analysis
  Eigen::Vector3d n = Eigen::Vector3d::Zero();  ///< outward surface normal, unit
};

/// What the fingers touch when they close at a TCP pose (contact.h).
struct ContactResult {
  bool found = false;            ///< both fingers touch the part within the pads
  double width = 0.0;            ///< opening at contact, m
  Contact left, right;           ///< in the analysis frame
  double antipodality = 0.0;     ///< [0, 1]: 1 when both normals are along the closing axis
  double friction_margin = 0.0;  ///< [0, 1]: 1 - (worst normal angle / friction cone angle)
  /// Radius of the disc with the same torsional friction as the touched patch (contact.h), m.
  double patch_radius = 0.0;
  Rejection rejection = Rejection::kNone;
  std::string detail;
};

/// Where a candidate came from (GraspSource).
enum class Source { kAnnotation = 1, kModelSampled = 2, kModelFree = 3 };

/// A grasp of a part type in its model frame: from the part library's annotations or sampled
/// offline on the CAD mesh (sampling.h). Pose-independent contact figures are precomputed.
struct ModelGrasp {
  std::string name;
  Source source = Source::kAnnotation;
  Eigen::Isometry3d X_P_T = Eigen::Isometry3d::Identity();
  ContactResult contact;  ///< in P
};

/// The terms of a score, each in [0, 1], 1 best (ScoreTerms).
struct ScoreTerms {
  double antipodality = 0.0;
  double friction_margin = 0.0;
  double slip_margin = 0.0;
  double clearance = 0.0;
  double reachability = 0.0;
  double pickability = 0.0;
};

struct ScoreWeights {
  double antipodality = 0.15;
  double friction_margin = 0.10;
  double slip_margin = 0.25;
  double clearance = 0.15;
  double reachability = 0.15;
  double pickability = 0.20;
};
double TotalScore(const ScoreTerms& t, const ScoreWeights& w);

/// A candidate in the base frame, as the checks see it.
struct Candidate {
  std::string instance_id;  ///< empty for model-free grasps not tied to an instance
  std::string part_type;
  uint32_t cloud_label = 0;
  Source source = Source::kAnnotation;
  std::string name;  ///< annotation or sample name
  Eigen::Isometry3d X_B_T_pregrasp = Eigen::Isometry3d::Identity();
  Eigen::Isometry3d X_B_T_grasp = Eigen::Isometry3d::Identity();
  Eigen::Isometry3d X_B_T_lift = Eigen::Isometry3d::Identity();
  Eigen::Isometry3d X_T_P = Eigen::Isometry3d::Identity();  ///< part in the hand
  double open_width = 0.0;
  double grasp_width = 0.0;
  double grip_force = 0.0;
  ContactResult contact;  ///< in B
  ScoreTerms terms;
  double score = 0.0;
  Rejection rejection = Rejection::kNone;
  std::string detail;
  std::vector<double> grasp_joint_positions;  ///< IK at the grasp, when reachability ran
};

}  // namespace cell::grasp
