// Building the GraspWorld (collision.h): the bin's boxes, the detected parts' primitives, and
// octrees of the scene points neither explains. The checks are in collision_checks.cc.
#include <cmath>
#include <map>
#include <set>
#include <tuple>
#include <utility>

#include "absl/strings/str_cat.h"
#include "fcl/geometry/octree/octree.h"
#include "fcl/geometry/shape/box.h"
#include "octomap/OcTree.h"
#include "services/grasp/core/collision.h"
#include "services/grasp/core/collision_internal.h"

namespace cell::grasp {
namespace {

using World = internal::World;

constexpr double kChunk = 0.05;  // m, edge of the scene's octree chunks

bool Finite(const Eigen::Isometry3d& X) { return X.matrix().allFinite(); }

absl::Status Validate(const Bin& bin, const WorldOptions& o) {
  if (!Finite(bin.X_B_bin)) return absl::InvalidArgumentError("bin.x_base_bin: not finite");
  if (!(bin.inner_size.minCoeff() > 0) || !bin.inner_size.allFinite()) {
    return absl::InvalidArgumentError(absl::StrCat("bin.inner_size: (", bin.inner_size.x(), ", ",
                                                   bin.inner_size.y(), ", ", bin.inner_size.z(),
                                                   ") must be positive"));
  }
  if (!(bin.wall_thickness > 0) || !std::isfinite(bin.wall_thickness)) {
    return absl::InvalidArgumentError(
        absl::StrCat("bin.wall_thickness: ", bin.wall_thickness, " must be > 0"));
  }
  if (!(bin.wall_clearance >= 0) || !std::isfinite(bin.wall_clearance)) {
    return absl::InvalidArgumentError(
        absl::StrCat("bin.wall_clearance: ", bin.wall_clearance, " must be >= 0"));
  }
  auto positive = [](const char* name, double v, bool zero_ok) -> absl::Status {
    if ((zero_ok ? v >= 0 : v > 0) && std::isfinite(v)) return absl::OkStatus();
    return absl::InvalidArgumentError(
        absl::StrCat("options.", name, ": ", v, zero_ok ? " must be >= 0" : " must be > 0"));
  };
  for (const absl::Status& s : {positive("octree_resolution", o.octree_resolution, false),
                                positive("bin_point_margin", o.bin_point_margin, true),
                                positive("part_point_margin", o.part_point_margin, true),
                                positive("rim_band", o.rim_band, true),
                                positive("clearance_full", o.clearance_full, false)}) {
    if (!s.ok()) return s;
  }
  return absl::OkStatus();
}

// An axis-aligned box of the bin, given by its corners in the bin frame.
World::Obstacle BinBox(const World& w, World::Kind kind, const std::string& what,
                       const std::string& obstacle, const Eigen::Vector3d& lo,
                       const Eigen::Vector3d& hi) {
  World::Obstacle o;
  o.kind = kind;
  o.what = what;
  o.obstacle = obstacle;
  const Eigen::Vector3d size = hi - lo;
  o.geometry = std::make_shared<fcl::Boxd>(size.x(), size.y(), size.z());
  o.X_B = internal::ToFcl(w.bin.X_B_bin * Eigen::Translation3d(0.5 * (lo + hi)));
  o.box_bin = Eigen::AlignedBox3d(lo, hi);
  return o;
}

// Floor slab under the inner floor and four walls (lower part and rim band), grown by the
// wall clearance; `solid` lists the un-grown boxes (for explaining scene points).
void AddBin(World& w, std::vector<Eigen::AlignedBox3d>& solid) {
  const Eigen::Vector3d half = 0.5 * w.bin.inner_size;
  const double t = w.bin.wall_thickness, c = w.bin.wall_clearance, h = w.bin.inner_size.z();
  const double rim = std::min(w.options.rim_band, h);
  const Eigen::Vector3d outer(half.x() + t, half.y() + t, 0.0);
  const Eigen::Vector3d grow = Eigen::Vector3d::Constant(c);
  solid.emplace_back(Eigen::Vector3d(-outer.x(), -outer.y(), -t),
                     Eigen::Vector3d(outer.x(), outer.y(), 0.0));
  w.bin_obstacles.push_back(BinBox(w, World::Kind::kBinFloor, "the bin floor", "bin_floor",
                                   solid.back().min() - grow, solid.back().max() + grow));
  struct Wall {
    const char* name;
    int axis;
    double sign;
  };
  for (const Wall& wall :
       {Wall{"+x", 0, 1.0}, Wall{"-x", 0, -1.0}, Wall{"+y", 1, 1.0}, Wall{"-y", 1, -1.0}}) {
    const int a = wall.axis, b = 1 - wall.axis;
    Eigen::Vector3d lo, hi;
    lo[a] = wall.sign > 0 ? half[a] : -outer[a];
    hi[a] = wall.sign > 0 ? outer[a] : -half[a];
    lo[b] = -outer[b];
    hi[b] = outer[b];
    lo.z() = -t;
    hi.z() = h;
    solid.emplace_back(lo, hi);
    lo -= grow;
    hi += grow;
    // The lower wall ends where the rim band starts; the band takes the clearance above.
    Eigen::Vector3d lower_hi = hi, rim_lo = lo;
    lower_hi.z() = h - rim;
    rim_lo.z() = h - rim;
    w.bin_obstacles.push_back(BinBox(w, World::Kind::kBinWall,
                                     absl::StrCat("the bin wall ", wall.name),
                                     absl::StrCat("bin_wall_", wall.name), lo, lower_hi));
    if (rim > 0 || c > 0) {
      w.rim_obstacles.push_back(BinBox(w, World::Kind::kBinRim,
                                       absl::StrCat("the bin rim ", wall.name),
                                       absl::StrCat("bin_rim_", wall.name), rim_lo, hi));
    }
  }
}

// The part's primitives in P; a mesh primitive stands as the part's bounding box.
std::vector<model::PlacedShape> Primitives(const model::PartType& type) {
  std::vector<model::PlacedShape> out;
  for (const model::PlacedShape& s : type.collision) {
    if (s.shape.type != model::ShapeType::kMesh) {
      out.push_back(s);
      continue;
    }
    model::PlacedShape box;
    box.shape.type = model::ShapeType::kBox;
    box.shape.size = (type.bbox_max - type.bbox_min).cwiseMax(1e-4);
    box.X_parent_shape = Eigen::Translation3d(0.5 * (type.bbox_min + type.bbox_max));
    out.push_back(box);
  }
  return out;
}

// A scene point the bin's walls and floor or a detected part's primitives account for.
bool Explained(const World& w, const std::vector<Eigen::AlignedBox3d>& bin_solid,
               const std::vector<std::vector<model::PlacedShape>>& part_shapes_B,
               const Eigen::Vector3d& p_B, const Eigen::Vector3d& p_bin,
               const WorldOptions& options) {
  for (const Eigen::AlignedBox3d& b : bin_solid) {
    if (b.exteriorDistance(p_bin) <= options.bin_point_margin) return true;
  }
  for (size_t k = 0; k < w.parts.size(); ++k) {
    if (w.parts[k].box_bin.exteriorDistance(p_bin) > options.part_point_margin) continue;
    for (const model::PlacedShape& s : part_shapes_B[k]) {
      if (internal::PointDistance(s, p_B) <= options.part_point_margin) return true;
    }
  }
  return false;
}

}  // namespace

GraspWorld::GraspWorld() : impl_(std::make_unique<Impl>()) {}
GraspWorld::~GraspWorld() = default;

absl::StatusOr<std::unique_ptr<GraspWorld>> GraspWorld::Create(const Bin& bin,
                                                               const std::vector<PartIn>& parts,
                                                               const model::PartLibrary& library,
                                                               const SceneCloud& cloud,
                                                               const WorldOptions& options) {
  if (absl::Status s = Validate(bin, options); !s.ok()) return s;
  if (!cloud.labels.empty() && cloud.labels.size() != cloud.points.size()) {
    return absl::InvalidArgumentError(absl::StrCat("scene_cloud.labels: ", cloud.labels.size(),
                                                   " labels for ", cloud.points.size(), " points"));
  }
  std::unique_ptr<GraspWorld> world(new GraspWorld());
  World& w = *world->impl_;
  w.bin = bin;
  w.options = options;
  w.X_bin_B = bin.X_B_bin.inverse();
  std::vector<Eigen::AlignedBox3d> bin_solid;
  AddBin(w, bin_solid);

  // Parts: primitives in B (kept for explaining scene points) and their culling boxes.
  std::vector<std::vector<model::PlacedShape>> part_shapes_B;
  std::set<uint32_t> known_labels;
  for (size_t i = 0; i < parts.size(); ++i) {
    const PartIn& part = parts[i];
    const model::PartType* type = library.Find(part.part_type);
    if (type == nullptr) {
      return absl::InvalidArgumentError(
          absl::StrCat("parts[", i, "].part_type: unknown type '", part.part_type, "'"));
    }
    if (!Finite(part.X_B_P)) {
      return absl::InvalidArgumentError(absl::StrCat("parts[", i, "].x_base_part: not finite"));
    }
    // A pickable instance's points are its primitives; a rejected one's pose may be poor, so
    // its points stay obstacles unless its primitives (or another part's) explain them.
    if (part.cloud_label != 0 && part.pickable) known_labels.insert(part.cloud_label);
    World::PartGroup group;
    group.instance_id = part.instance_id;
    group.first = w.part_obstacles.size();
    std::vector<model::PlacedShape>& shapes_B = part_shapes_B.emplace_back();
    for (const model::PlacedShape& s_P : Primitives(*type)) {
      const model::PlacedShape s_B{s_P.shape, part.X_B_P * s_P.X_parent_shape};
      World::Obstacle o;
      o.kind = World::Kind::kPart;
      o.what = absl::StrCat("part ", part.instance_id);
      o.obstacle = absl::StrCat("part:", part.instance_id);
      o.geometry = internal::MakeGeometry(s_B.shape);
      o.X_B = internal::ToFcl(s_B.X_parent_shape);
      o.box_bin = internal::ShapeAabb(s_B, w.X_bin_B);
      group.box_bin.extend(o.box_bin);
      w.part_obstacles.push_back(std::move(o));
      shapes_B.push_back(s_B);
    }
    group.count = w.part_obstacles.size() - group.first;
    w.parts.push_back(std::move(group));
  }

  // Scene points nothing explains: one octree per label (0: unlabelled) and chunk of the bin
  // (kChunk cubes), so that the culling boxes are tight and a query reaches FCL's octree
  // traversal only near the points.
  const double res = options.octree_resolution;
  octomap::OcTree keyer(res);
  struct Chunk {
    std::vector<octomap::OcTreeKey> keys;  // repeats are harmless to the octree
    Eigen::AlignedBox3d box_bin;
  };
  std::map<std::tuple<uint32_t, int, int, int>, Chunk> chunks;
  for (size_t i = 0; i < cloud.points.size(); ++i) {
    const uint32_t label = cloud.labels.empty() ? 0 : cloud.labels[i];
    const bool all = options.points_as_motion_sees_them;
    if (!all && known_labels.count(label)) continue;
    const Eigen::Vector3d p_B = cloud.points[i].cast<double>();
    if (!p_B.allFinite()) continue;
    const Eigen::Vector3d p_bin = w.X_bin_B * p_B;
    if (!all && Explained(w, bin_solid, part_shapes_B, p_B, p_bin, options)) continue;
    octomap::OcTreeKey key;
    if (!keyer.coordToKeyChecked(octomap::point3d(p_B.x(), p_B.y(), p_B.z()), key)) continue;
    const Eigen::Vector3i cell = (p_bin / kChunk).array().floor().cast<int>();
    Chunk& chunk = chunks[{label, cell.x(), cell.y(), cell.z()}];
    chunk.keys.push_back(key);
    chunk.box_bin.extend(p_bin);
    ++w.scene_points;
  }
  for (auto& [id, chunk] : chunks) {
    const uint32_t label = std::get<0>(id);
    World::Obstacle o;
    o.lazy = std::make_shared<World::LazyGeometry>();
    o.lazy->build =
        [res, keys = std::move(chunk.keys)]() -> std::shared_ptr<const fcl::CollisionGeometryd> {
      auto tree = std::make_shared<octomap::OcTree>(res);
      for (const octomap::OcTreeKey& key : keys) tree->updateNode(key, true, true);
      tree->updateInnerOccupancy();
      return std::make_shared<fcl::OcTreed>(std::shared_ptr<const octomap::OcTree>(tree));
    };
    o.kind = World::Kind::kScene;
    o.label = label;
    o.what = label == 0 ? std::string("unexplained scene points")
                        : absl::StrCat("unexplained scene points (label ", label, ")");
    o.obstacle = label == 0 ? std::string("scene") : absl::StrCat("scene:", label);
    o.X_B = fcl::Transform3d::Identity();
    // Voxel centres are within a cell of the points: grow the box by one cell.
    const Eigen::AlignedBox3d& b = chunk.box_bin;
    o.box_bin = Eigen::AlignedBox3d(b.min() - Eigen::Vector3d::Constant(res),
                                    b.max() + Eigen::Vector3d::Constant(res));
    w.scene.push_back(std::move(o));
  }
  return world;
}

size_t GraspWorld::scene_obstacle_points() const { return impl_->scene_points; }
const Bin& GraspWorld::bin() const { return impl_->bin; }

}  // namespace cell::grasp
