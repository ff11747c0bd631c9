#pragma once
// Fixtures of the geometry module's tests: the robot's gripper, the bracket and box meshes,
// TCP poses.
#include <memory>
#include <string>

#include "Eigen/Geometry"
#include "services/common/model/part_library.h"
#include "services/common/model/robot_model.h"
#include "services/common/model/shapes.h"
#include "services/grasp/core/grasp_types.h"

namespace cell::grasp::testing {

std::string SourceDir();  ///< $CELL_SOURCE_DIR or "."

/// The humanoid (sim/assets/robot), or null with a test failure.
std::unique_ptr<model::RobotModel> LoadRobot();
/// GripperFromRobot of the humanoid; a failure is a test failure.
Gripper RobotGripper();

/// The part library of sim/assets/parts; the bracket and its mesh (mesh.ply).
const model::PartLibrary& Parts();
const model::PartType& Bracket();
const model::TriangleMesh& BracketMesh();

/// model::Tessellate of a box of full extents `size`, centred at the origin.
model::TriangleMesh BoxMesh(const Eigen::Vector3d& size);

/// A TCP pose: approach (T z) along `approach`, closing axis (T y) along `closing`
/// (orthogonalised against the approach), at `p`.
Eigen::Isometry3d TcpPose(const Eigen::Vector3d& p, const Eigen::Vector3d& approach,
                          const Eigen::Vector3d& closing);

/// Rotation about z by `angle`.
Eigen::Matrix3d Rz(double angle);

}  // namespace cell::grasp::testing
