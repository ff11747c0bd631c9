#pragma once
// Antipodal check of parallel-jaw grasps on a part mesh (the cell's gripper: jaws 20 mm wide,
// pads 35 mm long ending 20 mm beyond the TCP, opening up to 90 mm). Rays from both open jaws
// along the closing direction find where the jaws touch the mesh; a sample is antipodal when
// both contact normals lie inside the friction cone about the closing direction.
//
//   quality = (antipodal fraction of the pad samples) · (mean cos of the contact angles)
//             · max(0, 1 - d_com / 0.1 m)
// with d_com the distance from the part's centre of mass to the grasp axis. Grasps whose jaws
// start inside the part, or whose width exceeds the gripper's, are rejected.
//
// Thread safety: free functions.

#include <optional>

#include "services/common/model/shapes.h"
#include "tools/partgen/part_design.h"

namespace cell::partgen {

struct GripperSpec {
  double max_width = 0.085;  ///< m, widest graspable part (the stroke is 0.090)
  double open_half = 0.045;  ///< m, jaw face from the TCP when open
  double pad_half_width = 0.010;
  double pad_tip = 0.020;     ///< m beyond the TCP along the approach
  double pad_length = 0.035;  ///< m back from the tip
  double friction = 0.3;      ///< cone half-angle atan(0.3) = 16.7 deg
};

struct GraspEvaluation {
  bool valid = false;
  double width = 0.0;      ///< m, mean jaw separation at contact
  double quality = 0.0;    ///< [0, 1]
  double antipodal = 0.0;  ///< fraction of pad samples
  std::string reason;      ///< when not valid
};

GraspEvaluation EvaluateGrasp(const model::TriangleMesh& mesh, const Eigen::Vector3d& com_P,
                              const Eigen::Isometry3d& X_P_tcp, const GripperSpec& gripper = {});

/// True when p lies inside the closed mesh (ray parity along a fixed skew direction).
bool InsideMesh(const model::TriangleMesh& mesh, const Eigen::Vector3d& p);

}  // namespace cell::partgen
