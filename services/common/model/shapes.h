#pragma once
// Geometry shared by the simulator, motion and grasp planning: primitive and mesh shapes,
// triangle meshes, surface materials. Units: metres, kilograms; poses follow Drake's monogram
// notation (X_AB is the pose of frame B in frame A).
//
// Thread safety: plain values.

#include <string>
#include <vector>

#include "Eigen/Core"
#include "Eigen/Geometry"
#include "absl/status/statusor.h"

namespace cell::model {

enum class ShapeType { kBox, kCylinder, kSphere, kMesh };

/// A collision or visual shape in its own frame. Box: centred, full extents `size` (x, y, z).
/// Cylinder: centred, axis along local z, `radius`, `length`. Sphere: `radius`.
/// Mesh: triangle mesh file (STL, PLY or OBJ), `mesh_path` absolute, scaled by `mesh_scale`.
struct Shape {
  ShapeType type = ShapeType::kBox;
  Eigen::Vector3d size = Eigen::Vector3d::Zero();
  double radius = 0.0;
  double length = 0.0;
  std::string mesh_path;
  Eigen::Vector3d mesh_scale = Eigen::Vector3d::Ones();
};

/// A shape placed in a parent frame (a link, a solid, a part): X_parent_shape.
struct PlacedShape {
  Shape shape;
  Eigen::Isometry3d X_parent_shape = Eigen::Isometry3d::Identity();
};

/// How a surface looks to the camera and behaves in contact.
struct Material {
  std::string name = "default";
  Eigen::Vector3d albedo = Eigen::Vector3d::Constant(0.5);  ///< linear RGB in [0, 1]
  double specular = 0.05;   ///< [0, 1], fraction of light reflected specularly
  double shininess = 20.0;  ///< Phong exponent
  double friction = 0.6;    ///< Coulomb coefficient
  double restitution = 0.0;
};

/// Indexed triangle mesh, vertices in metres in the mesh's frame, counter-clockwise outward.
struct TriangleMesh {
  std::vector<Eigen::Vector3f> vertices;
  std::vector<Eigen::Vector3i> triangles;
  std::vector<Eigen::Vector3f> normals;  ///< per vertex; empty when not known
};

/// Triangulates a primitive (cylinder and sphere with `segments` around); loads a mesh file.
/// INVALID_ARGUMENT for non-positive sizes, NOT_FOUND / INVALID_ARGUMENT for mesh files that
/// are missing or unreadable (the message names the file).
absl::StatusOr<TriangleMesh> Tessellate(const Shape& shape, int segments = 24);

/// Reads an STL (binary or ASCII), PLY or OBJ file.
absl::StatusOr<TriangleMesh> LoadMesh(const std::string& path);

/// Writes binary STL / binary little-endian PLY with per-vertex normals.
absl::Status WriteStl(const TriangleMesh& mesh, const std::string& path);
absl::Status WritePly(const TriangleMesh& mesh, const std::string& path);

/// Area-weighted vertex normals from the triangles.
void ComputeVertexNormals(TriangleMesh& mesh);

/// Applies X_AB to every vertex and normal (mesh given in B, returned in A).
TriangleMesh Transformed(const TriangleMesh& mesh, const Eigen::Isometry3d& X_AB);

}  // namespace cell::model
