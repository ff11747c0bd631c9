#pragma once
// Reading helpers for the cell's YAML files (cell.yaml, limits.yaml, part.yaml, randomization):
// typed values, Eigen vectors, poses, and error messages that name the key path of the offending
// value ("solids[3].shapes[0].size: expected 3 numbers, got 2 (line 41)").
//
// Poses are written as {xyz: [x, y, z], rpy: [roll, pitch, yaw]} in metres and radians, the
// rotation being fixed-axis roll-pitch-yaw as in URDF: R = Rz(yaw) · Ry(pitch) · Rx(roll). Both
// keys are optional (a missing one is zero), any other key is an error.
//
// Every function returns INVALID_ARGUMENT for a missing, mistyped or out-of-range value; the
// message starts with the key path. Thread safety: free functions, no shared state.

#include <initializer_list>
#include <string>

#include "Eigen/Core"
#include "Eigen/Geometry"
#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "absl/strings/string_view.h"
#include "services/common/model/shapes.h"
#include "yaml-cpp/yaml.h"

namespace cell::model {

/// Key path of a child: Child("solids[3]", "shapes") == "solids[3].shapes"; Child("", "a") == "a".
std::string Child(absl::string_view path, absl::string_view key);
/// Key path of a sequence element: Index("solids", 3) == "solids[3]".
std::string Index(absl::string_view path, size_t i);

/// INVALID_ARGUMENT "<path>: <message> (line N)" (the line when the node has one).
absl::Status YamlError(const YAML::Node& node, absl::string_view path, absl::string_view message);

/// Parses a file. NOT_FOUND when it does not exist; INVALID_ARGUMENT with the parser's message
/// and line for bad YAML.
absl::StatusOr<YAML::Node> LoadYamlFile(const std::string& path);

/// The child `key` of map `node`; INVALID_ARGUMENT naming `path.key` when it is missing (or when
/// `node` is not a map).
absl::StatusOr<YAML::Node> Required(const YAML::Node& node, absl::string_view path,
                                    absl::string_view key);
/// INVALID_ARGUMENT when `node` is not a map or has a key outside `allowed` (typos are errors,
/// never silently ignored).
absl::Status CheckKeys(const YAML::Node& node, absl::string_view path,
                       std::initializer_list<absl::string_view> allowed);

absl::StatusOr<double> ReadDouble(const YAML::Node& node, absl::string_view path);
absl::StatusOr<int> ReadInt(const YAML::Node& node, absl::string_view path);
absl::StatusOr<bool> ReadBool(const YAML::Node& node, absl::string_view path);
absl::StatusOr<std::string> ReadString(const YAML::Node& node, absl::string_view path);
/// A finite number > 0.
absl::StatusOr<double> ReadPositive(const YAML::Node& node, absl::string_view path);
/// A sequence of 3 finite numbers.
absl::StatusOr<Eigen::Vector3d> ReadVector3(const YAML::Node& node, absl::string_view path);
/// {xyz: [...], rpy: [...]}.
absl::StatusOr<Eigen::Isometry3d> ReadPose(const YAML::Node& node, absl::string_view path);
/// A 3×3 matrix as a sequence of 3 rows of 3 numbers.
absl::StatusOr<Eigen::Matrix3d> ReadMatrix3(const YAML::Node& node, absl::string_view path);

/// A material {albedo: [r, g, b], specular, shininess, friction, restitution}; only albedo is
/// required, every value is range-checked.
absl::StatusOr<Material> ReadMaterial(const YAML::Node& node, absl::string_view path,
                                      const std::string& name);
/// A shape {type: box|cylinder|sphere|mesh, size | radius, length | file, scale, pose}; a mesh
/// file is resolved against `base_dir` and must exist.
absl::StatusOr<PlacedShape> ReadPlacedShape(const YAML::Node& node, absl::string_view path,
                                            const std::string& base_dir);

/// R = Rz(rpy.z) · Ry(rpy.y) · Rx(rpy.x) (URDF convention).
Eigen::Matrix3d RpyToRotation(const Eigen::Vector3d& rpy);
/// Inverse of RpyToRotation, pitch in [-π/2, π/2] (roll = 0 at the singularity).
Eigen::Vector3d RotationToRpy(const Eigen::Matrix3d& R);

}  // namespace cell::model
