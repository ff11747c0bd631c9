#include "tools/partgen/prism_mesh.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <tuple>

#include "absl/strings/str_cat.h"

namespace cell::partgen {

int PrismMesh::AddLoop(Loop2 points) {
  loops_.push_back(std::move(points));
  return static_cast<int>(loops_.size()) - 1;
}

int PrismMesh::AddPrism(int outer, std::vector<int> holes, double z0, double z1, int parent) {
  prisms_.push_back({outer, std::move(holes), z0, z1, parent});
  return static_cast<int>(prisms_.size()) - 1;
}

absl::StatusOr<model::TriangleMesh> PrismMesh::Build() const {
  model::TriangleMesh mesh;
  // Ring of vertices of (loop, z), created on first use.
  std::map<std::pair<int, double>, int> rings;
  auto ring = [&](int loop, double z) {
    auto it = rings.find({loop, z});
    if (it != rings.end()) return it->second;
    const int first = static_cast<int>(mesh.vertices.size());
    for (const Eigen::Vector2d& p : loops_[loop]) {
      mesh.vertices.emplace_back(static_cast<float>(p.x()), static_cast<float>(p.y()),
                                 static_cast<float>(z));
    }
    rings[{loop, z}] = first;
    return first;
  };
  auto wall = [&](int loop, double z0, double z1) {
    const int a = ring(loop, z0), b = ring(loop, z1);
    const int n = static_cast<int>(loops_[loop].size());
    for (int i = 0; i < n; ++i) {
      const int j = (i + 1) % n;
      // Outward for counter-clockwise outlines and for clockwise holes alike.
      mesh.triangles.emplace_back(a + i, a + j, b + j);
      mesh.triangles.emplace_back(a + i, b + j, b + i);
    }
  };
  // A horizontal cap at z: region inside `outer`, outside `holes`; up = normal +z.
  auto cap = [&](int outer, const std::vector<int>& holes, double z, bool up) -> absl::Status {
    // The triangulator wants clockwise holes; a child's outline (counter-clockwise) is passed
    // reversed and its vertex numbering mapped back.
    std::vector<Loop2> hole_pts;
    std::vector<bool> reversed;
    for (int h : holes) {
      reversed.push_back(SignedArea2(loops_[h]) > 0);
      hole_pts.push_back(reversed.back() ? Reversed(loops_[h]) : loops_[h]);
    }
    absl::StatusOr<std::vector<std::array<int, 3>>> tris =
        TriangulateWithHoles(loops_[outer], hole_pts);
    if (!tris.ok()) {
      return absl::InvalidArgumentError(
          absl::StrCat("cap at z = ", z, " (loop ", outer, "): ", tris.status().message()));
    }
    // Local numbering: outer, then holes in order.
    std::vector<int> global;
    const int o = ring(outer, z);
    for (size_t i = 0; i < loops_[outer].size(); ++i) global.push_back(o + static_cast<int>(i));
    for (size_t k = 0; k < holes.size(); ++k) {
      const int r = ring(holes[k], z);
      const int n = static_cast<int>(loops_[holes[k]].size());
      for (int i = 0; i < n; ++i) global.push_back(r + (reversed[k] ? n - 1 - i : i));
    }
    for (const auto& t : *tris) {
      if (up) {
        mesh.triangles.emplace_back(global[t[0]], global[t[1]], global[t[2]]);
      } else {
        mesh.triangles.emplace_back(global[t[0]], global[t[2]], global[t[1]]);
      }
    }
    return absl::OkStatus();
  };

  for (size_t p = 0; p < prisms_.size(); ++p) {
    const Prism& pr = prisms_[p];
    wall(pr.outer, pr.z0, pr.z1);
    for (int h : pr.holes) wall(h, pr.z0, pr.z1);
    if (pr.parent < 0) {
      if (absl::Status s = cap(pr.outer, pr.holes, pr.z0, false); !s.ok()) return s;
    }
    // Top cap: minus the children's outlines; holes that continue into a child have no cap.
    std::vector<int> cap_holes;
    for (size_t c = 0; c < prisms_.size(); ++c) {
      if (prisms_[c].parent == static_cast<int>(p)) cap_holes.push_back(prisms_[c].outer);
    }
    for (int h : pr.holes) {
      bool continues = false;
      for (const Prism& c : prisms_) {
        if (c.parent == static_cast<int>(p) &&
            std::find(c.holes.begin(), c.holes.end(), h) != c.holes.end()) {
          continues = true;
        }
      }
      if (!continues) cap_holes.push_back(h);
    }
    if (absl::Status s = cap(pr.outer, cap_holes, pr.z1, true); !s.ok()) return s;
  }
  return mesh;
}

model::TriangleMesh SplitAtCreases(const model::TriangleMesh& mesh, double crease_deg) {
  const double cos_crease = std::cos(crease_deg * M_PI / 180.0);
  std::vector<Eigen::Vector3d> face_n;  // area-weighted (unnormalized)
  std::vector<std::vector<int>> faces_of(mesh.vertices.size());
  for (size_t f = 0; f < mesh.triangles.size(); ++f) {
    const Eigen::Vector3i& t = mesh.triangles[f];
    const Eigen::Vector3d a = mesh.vertices[t[0]].cast<double>();
    face_n.push_back(
        (mesh.vertices[t[1]].cast<double>() - a).cross(mesh.vertices[t[2]].cast<double>() - a));
    for (int k = 0; k < 3; ++k) faces_of[t[k]].push_back(static_cast<int>(f));
  }
  model::TriangleMesh out;
  // (original vertex, normal bits) -> new vertex.
  std::map<std::tuple<int, float, float, float>, int> made;
  for (size_t f = 0; f < mesh.triangles.size(); ++f) {
    const Eigen::Vector3d nf = face_n[f].normalized();
    Eigen::Vector3i nt;
    for (int k = 0; k < 3; ++k) {
      const int v = mesh.triangles[f][k];
      Eigen::Vector3d sum = Eigen::Vector3d::Zero();
      for (int g : faces_of[v]) {
        if (face_n[g].normalized().dot(nf) >= cos_crease) sum += face_n[g];
      }
      const Eigen::Vector3f n = sum.normalized().cast<float>();
      const auto key = std::make_tuple(v, n.x(), n.y(), n.z());
      auto it = made.find(key);
      if (it == made.end()) {
        it = made.emplace(key, static_cast<int>(out.vertices.size())).first;
        out.vertices.push_back(mesh.vertices[v]);
        out.normals.push_back(n);
      }
      nt[k] = it->second;
    }
    out.triangles.push_back(nt);
  }
  return out;
}

}  // namespace cell::partgen
