#pragma once
// Watertight meshes of stacked prisms ("2.5D" cast parts): a base prism (outline with through
// holes) carries child prisms (bosses, hubs) on its top face; a child's holes continue the
// parent's (through bores). Every loop's vertices are shared between the walls and caps that
// meet there, so the result is a closed, consistently oriented manifold (no T-junctions).
//
// Thread safety: plain builder, one per thread.

#include <map>
#include <utility>
#include <vector>

#include "absl/status/statusor.h"
#include "services/common/model/shapes.h"
#include "tools/partgen/polygon.h"

namespace cell::partgen {

class PrismMesh {
 public:
  /// Adds a loop (counter-clockwise for outlines, clockwise for holes); returns its id.
  int AddLoop(Loop2 points);
  /// Adds a prism from z0 to z1 with outline `outer` and through holes `holes` (loop ids).
  /// `parent` is the prism it stands on (-1 for the base): z0 must equal the parent's z1, the
  /// outline must lie inside the parent's outline and the holes must be the parent's holes.
  int AddPrism(int outer, std::vector<int> holes, double z0, double z1, int parent);
  /// Builds the mesh (vertices in metres, triangles counter-clockwise seen from outside, no
  /// normals). INVALID_ARGUMENT when a cap cannot be triangulated.
  absl::StatusOr<model::TriangleMesh> Build() const;

 private:
  struct Prism {
    int outer;
    std::vector<int> holes;
    double z0, z1;
    int parent;
  };
  std::vector<Loop2> loops_;
  std::vector<Prism> prisms_;
};

/// Splits vertices along creases sharper than `crease_deg` and gives every vertex the
/// area-weighted normal of the faces around it on its side of the crease: flat faces get their
/// exact normal, round walls smooth ones. Positions are unchanged (weld them for topology).
model::TriangleMesh SplitAtCreases(const model::TriangleMesh& mesh, double crease_deg);

}  // namespace cell::partgen
