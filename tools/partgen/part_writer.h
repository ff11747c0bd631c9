#pragma once
// Writes a part type to <out>/<name>/: mesh.stl (binary), mesh.ply (binary, vertex normals
// split at creases) and part.yaml (mass properties from the mesh, material, collision
// primitives, checked grasps, fixture seat, symmetry, hole features). Output is deterministic:
// the same generator writes the same bytes.
//
// Thread safety: free functions.

#include <string>
#include <vector>

#include "absl/status/statusor.h"
#include "tools/partgen/part_design.h"

namespace cell::partgen {

struct PartSummary {
  std::string name;
  double mass = 0.0;
  int triangles = 0;
  int grasps = 0;
  std::vector<std::string> files;
};

/// Generates `name` into `out_dir`/<name>/ (created). INVALID_ARGUMENT when the design fails
/// its own checks (mesh not watertight, a grasp not antipodal); the message says which.
absl::StatusOr<PartSummary> GeneratePart(const std::string& name, const std::string& out_dir);

/// part.yaml text of a design whose mesh has the given mass properties.
absl::StatusOr<std::string> PartYaml(const PartDesign& design);

}  // namespace cell::partgen
