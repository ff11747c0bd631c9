#pragma once
// Procedural part types of the cell's part library (tools/partgen): each design builds its CAD
// mesh from stacked prisms, its collision primitives, grasp candidates, fixture seat and
// symmetry. PartDesign is what the writer turns into sim/assets/parts/<name>/.
//
// Thread safety: plain values.

#include <string>
#include <vector>

#include "Eigen/Core"
#include "Eigen/Geometry"
#include "absl/status/statusor.h"
#include "services/common/model/shapes.h"

namespace cell::partgen {

/// A through hole of the part, for the fixture and for perception (part.yaml "features").
struct HoleFeature {
  std::string name;
  Eigen::Vector3d centre_P = Eigen::Vector3d::Zero();  ///< on the bottom face
  double radius = 0.0;
  double depth = 0.0;  ///< along +z of P
};

/// A grasp to be checked: TCP pose in P (z approach, y closing direction).
struct GraspCandidate {
  std::string name;
  Eigen::Isometry3d X_P_tcp = Eigen::Isometry3d::Identity();
};

struct PartDesign {
  std::string name;
  std::string description;
  std::string frame;  ///< how the part frame P is defined, for part.yaml
  double density = 0.0;
  model::TriangleMesh mesh;  ///< welded, watertight, outward, no normals
  std::vector<model::PlacedShape> collision;
  std::vector<GraspCandidate> grasps;
  std::vector<HoleFeature> holes;
  Eigen::Isometry3d X_fixture_P = Eigen::Isometry3d::Identity();
  Eigen::Vector3i symmetry_orders = Eigen::Vector3i::Ones();
  model::Material material;
};

/// The cast brake-caliper-bracket-like part (~2.3 kg of cast iron).
absl::StatusOr<PartDesign> MakeBracket();
/// A round cast flange with a hub and four bolt holes (~1.9 kg).
absl::StatusOr<PartDesign> MakeFlange();

/// Names of the part types this generator knows, and the factory.
std::vector<std::string> PartNames();
absl::StatusOr<PartDesign> MakePart(const std::string& name);

/// Pin line of the cell's fixture: both designs put two bolt holes at (±kPinOffset, 0) in P
/// and seat with P = fixture frame (plate top centre, x through the pins). Keep in sync with
/// sim/assets/cell/cell.yaml (fixture_pin_1/2).
inline constexpr double kPinOffset = 0.075;
/// Bolt hole radius for the fixture's 12.5 mm pins (0.25 mm clearance per side).
inline constexpr double kBoltHoleRadius = 0.0065;

}  // namespace cell::partgen
