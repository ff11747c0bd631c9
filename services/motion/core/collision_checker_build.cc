// CollisionChecker::Create: validates the scene, builds the bodies, the culling primitives
// with their FCL geometry, the occupancy voxels, the allowed-pair tables and the AABB tree.
#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <map>
#include <set>
#include <utility>

#include "absl/status/status.h"
#include "absl/strings/str_cat.h"
#include "absl/synchronization/mutex.h"
#include "fcl/geometry/shape/box.h"
#include "services/common/core/status_macros.h"
#include "services/motion/core/collision_checker.h"

namespace cell::motion {
namespace {

// Attached bodies (a part type's mesh, mostly) recur request after request: their geometry and
// sphere cover are built once per process and shared read-only (BodyGeometry is immutable).
absl::StatusOr<std::shared_ptr<const internal::BodyGeometry>> CachedBodyGeometry(
    const std::vector<model::PlacedShape>& shapes, const std::string& what) {
  std::string key;
  for (const model::PlacedShape& p : shapes) {
    const model::Shape& sh = p.shape;
    key += absl::StrCat(static_cast<int>(sh.type), ":", sh.size.x(), ",", sh.size.y(), ",",
                        sh.size.z(), ",", sh.radius, ",", sh.length, ",", sh.mesh_path, ",",
                        sh.mesh_scale.x(), ",", sh.mesh_scale.y(), ",", sh.mesh_scale.z());
    for (int r = 0; r < 3; ++r) {
      for (int col = 0; col < 4; ++col) absl::StrAppend(&key, ",", p.X_parent_shape(r, col));
    }
    key += ";";
  }
  static absl::Mutex mutex(absl::kConstInit);
  static auto* cache = new std::map<std::string, std::shared_ptr<const internal::BodyGeometry>>();
  {
    absl::MutexLock lock(&mutex);
    if (auto it = cache->find(key); it != cache->end()) return it->second;
  }
  CELL_ASSIGN_OR_RETURN(internal::BodyGeometry g,
                        internal::MakeBodyGeometry(shapes, SphereCoverOptions(), what));
  auto shared = std::make_shared<const internal::BodyGeometry>(std::move(g));
  absl::MutexLock lock(&mutex);
  if (cache->size() > 64) cache->clear();  // bounded: a few part types in practice
  return cache->emplace(key, std::move(shared)).first->second;
}

constexpr char kOccupancy[] = "occupancy";
constexpr char kAny[] = "*";

Eigen::AlignedBox3d BoxOf(const Eigen::Matrix3d& R, const Eigen::Vector3d& p,
                          const Eigen::Vector3d& half) {
  const Eigen::Vector3d e = R.cwiseAbs() * half;
  return Eigen::AlignedBox3d(p - e, p + e);
}

// What a name in an allowed pair stands for.
struct Named {
  std::vector<int> bodies;
  std::vector<int> obstacles;  // index into obstacle names (occupancy last)
};

}  // namespace

void internal::AabbTree::Build(const std::vector<Eigen::AlignedBox3d>& boxes) {
  nodes_.clear();
  items_.resize(boxes.size());
  for (size_t i = 0; i < boxes.size(); ++i) items_[i] = static_cast<int>(i);
  if (boxes.empty()) return;
  nodes_.reserve(2 * boxes.size() / kLeafSize + 2);
  BuildRange(boxes, 0, static_cast<int>(boxes.size()), 0);
}

int internal::AabbTree::BuildRange(const std::vector<Eigen::AlignedBox3d>& boxes, int begin,
                                   int end, int depth) {
  const int self = static_cast<int>(nodes_.size());
  nodes_.emplace_back();
  Eigen::AlignedBox3d box = boxes[items_[begin]];
  Eigen::AlignedBox3d centres(box.center());
  for (int k = begin; k < end; ++k) {
    box.extend(boxes[items_[k]]);
    centres.extend(boxes[items_[k]].center());
  }
  nodes_[self].box = box;
  if (end - begin <= kLeafSize || depth >= kMaxDepth) {
    nodes_[self].first = begin;
    nodes_[self].count = end - begin;
    return self;
  }
  int axis;
  centres.sizes().maxCoeff(&axis);
  const int mid = (begin + end) / 2;
  std::nth_element(items_.begin() + begin, items_.begin() + mid, items_.begin() + end,
                   [&](int a, int b) { return boxes[a].center()[axis] < boxes[b].center()[axis]; });
  const int left = BuildRange(boxes, begin, mid, depth + 1);
  const int right = BuildRange(boxes, mid, end, depth + 1);
  nodes_[self].left = left;
  nodes_[self].right = right;
  return self;
}

absl::StatusOr<std::unique_ptr<CollisionChecker>> CollisionChecker::Create(
    const RobotCollisionModel& model, const SceneGeometry& scene) {
  auto c = std::unique_ptr<CollisionChecker>(new CollisionChecker());
  c->model_ = &model;
  if (!(scene.padding >= 0) || !std::isfinite(scene.padding)) {
    return absl::InvalidArgumentError(
        absl::StrCat("scene padding must be >= 0 and finite, got ", scene.padding));
  }
  c->padding_ = scene.padding;
  const model::RobotModel& robot = model.robot();
  std::map<std::string, Named> named;
  std::vector<int> body_of_link(model.num_links(), -1);

  // Robot links with geometry.
  for (int l = 0; l < model.num_links(); ++l) {
    named[robot.links()[l].name];
    if (model.link(l).empty()) continue;
    internal::CheckBody b;
    b.name = robot.links()[l].name;
    b.link = l;
    b.geometry = &model.link(l);
    body_of_link[l] = static_cast<int>(c->bodies_.size());
    named[b.name].bodies.push_back(body_of_link[l]);
    c->bodies_.push_back(std::move(b));
  }
  // Obstacle names.
  for (size_t o = 0; o < scene.obstacles.size(); ++o) {
    const std::string& name = scene.obstacles[o].name;
    if (name.empty() || name == kOccupancy || name == kAny || named.contains(name)) {
      return absl::InvalidArgumentError(absl::StrCat(
          "obstacle ", o, " name '", name,
          "' is empty, reserved (\"occupancy\", \"*\") or already used by a link or obstacle"));
    }
    named[name].obstacles.push_back(static_cast<int>(o));
    c->obstacle_names_.push_back(name);
  }
  c->obstacle_names_.push_back(kOccupancy);
  c->num_obstacles_with_occupancy_ = static_cast<int>(c->obstacle_names_.size());
  named[kOccupancy].obstacles.push_back(c->num_obstacles_with_occupancy_ - 1);

  // Attached bodies.
  std::vector<std::pair<int, int>> touching;  // (attached body, link body) never checked
  for (size_t a = 0; a < scene.attached.size(); ++a) {
    const AttachedBody& att = scene.attached[a];
    const std::string what = absl::StrCat("attached body ", a, " '", att.id, "'");
    if (att.id.empty() || att.id == kOccupancy || att.id == kAny || named.contains(att.id)) {
      return absl::InvalidArgumentError(absl::StrCat(
          what, ": id is empty, reserved or already used by a link, obstacle or attached body"));
    }
    if (att.link < 0 || att.link >= model.num_links()) {
      return absl::InvalidArgumentError(
          absl::StrCat(what, ": link index ", att.link, " outside [0, ", model.num_links(), ")"));
    }
    if (!att.X_link_body.matrix().allFinite()) {
      return absl::InvalidArgumentError(absl::StrCat(what, ": X_link_body is not finite"));
    }
    CELL_ASSIGN_OR_RETURN(std::shared_ptr<const internal::BodyGeometry> g,
                          CachedBodyGeometry(att.shapes, what));
    c->attached_geometry_.push_back(std::move(g));
    internal::CheckBody b;
    b.name = att.id;
    b.link = att.link;
    b.is_link = false;
    b.offset = true;
    b.X_link_body = att.X_link_body;
    b.geometry = c->attached_geometry_.back().get();
    const int body = static_cast<int>(c->bodies_.size());
    named[att.id].bodies.push_back(body);
    std::vector<std::string> touch = att.touch_links;
    touch.push_back(robot.links()[att.link].name);
    for (const std::string& t : touch) {
      const int l = model.LinkIndex(t);
      if (l < 0) {
        return absl::InvalidArgumentError(
            absl::StrCat(what, ": touch link '", t, "' is not a link of '", robot.name(), "'"));
      }
      if (body_of_link[l] >= 0) touching.emplace_back(body, body_of_link[l]);
    }
    if (!b.geometry->empty()) c->bodies_.push_back(std::move(b));
  }

  // Spheres and containment reference points.
  for (internal::CheckBody& b : c->bodies_) {
    b.sphere_begin = static_cast<int>(c->sr_.size());
    const SphereCover& cover = b.geometry->cover;
    const int patch_offset = static_cast<int>(c->pr_.size());
    for (const CoverSphere& s : cover.spheres) {
      c->sx_.push_back(s.centre.x());
      c->sy_.push_back(s.centre.y());
      c->sz_.push_back(s.centre.z());
      c->sr_.push_back(s.radius);
      c->first_patch_.push_back(patch_offset + s.first_patch);
      c->end_patch_.push_back(patch_offset + s.end_patch);
    }
    for (const CoverSphere& p : cover.patches) {
      c->px_.push_back(p.centre.x());
      c->py_.push_back(p.centre.y());
      c->pz_.push_back(p.centre.z());
      c->pr_.push_back(p.radius);
      c->pmask_.push_back(p.shape_mask);
      c->box_axes_.push_back(p.box_axes);
      c->box_centre_.push_back(p.box_centre);
      c->box_half_.push_back(p.box_half);
    }
    b.sphere_end = static_cast<int>(c->sr_.size());
    b.primitive_only = true;
    for (const internal::ShapeGeometry& g : b.geometry->shapes) {
      const bool mesh = g.shape.type == model::ShapeType::kMesh;
      b.ref_points.push_back(mesh ? g.X_body_shape * g.mesh.vertices[0].cast<double>()
                                  : g.X_body_shape.translation());
      b.has_solid = b.has_solid || !mesh;
      b.primitive_only = b.primitive_only && !mesh;
      b.shape_centre.push_back(g.X_body_shape * g.box_centre);
      b.shape_radius.push_back(g.shape.type == model::ShapeType::kSphere
                                   ? g.shape.radius + 1e-9
                                   : g.box_half.norm() + 1e-9);
    }
  }

  // Obstacle primitives.
  std::vector<Eigen::AlignedBox3d> boxes;
  for (size_t o = 0; o < scene.obstacles.size(); ++o) {
    const Obstacle& ob = scene.obstacles[o];
    if (!ob.X_base_obstacle.matrix().allFinite()) {
      return absl::InvalidArgumentError(
          absl::StrCat("obstacle '", ob.name, "': X_base_obstacle is not finite"));
    }
    for (size_t s = 0; s < ob.shapes.size(); ++s) {
      const std::string what = absl::StrCat("obstacle '", ob.name, "' shape ", s);
      CELL_ASSIGN_OR_RETURN(internal::ShapeGeometry g,
                            internal::MakeShapeGeometry(ob.shapes[s], what));
      internal::CheckPrim p;
      p.obstacle = static_cast<int>(o);
      p.mesh = g.shape.type == model::ShapeType::kMesh;
      p.kind = g.shape.type == model::ShapeType::kCylinder ? internal::PrimKind::kCylinder
               : g.shape.type == model::ShapeType::kSphere ? internal::PrimKind::kSphere
                                                           : internal::PrimKind::kBox;
      p.X_base_shape = ob.X_base_obstacle * g.X_body_shape;
      p.R_base_cull = p.X_base_shape.linear();
      p.p_base_cull = p.X_base_shape * g.box_centre;
      p.half = g.box_half;
      p.ref_point = p.mesh ? p.X_base_shape * g.mesh.vertices[0].cast<double>()
                           : p.X_base_shape.translation();
      c->geometry_.push_back(g.fcl);
      p.fcl = g.fcl.get();
      p.fcl_padded = p.fcl;
      if (c->padding_ > 0 && !p.mesh) {
        CELL_ASSIGN_OR_RETURN(auto padded,
                              internal::MakeFclGeometry(g.shape, {}, c->padding_, what));
        c->geometry_.push_back(padded);
        p.fcl_padded = padded.get();
      } else if (p.mesh) {
        p.fcl_padded = nullptr;
      }
      p.box = BoxOf(p.R_base_cull, p.p_base_cull, p.half);
      boxes.push_back(p.box);
      c->prims_.push_back(std::move(p));
    }
  }

  // Occupancy voxels.
  if (!scene.occupancy_points.empty()) {
    const double res = scene.occupancy_resolution;
    if (!(res > 0) || !std::isfinite(res)) {
      return absl::InvalidArgumentError(
          absl::StrCat("occupancy_resolution must be > 0 and finite, got ", res));
    }
    // Voxel keys sorted and made unique (a vector sorts a 20k-point cloud several times faster
    // than a std::set inserts it; reachability builds one per IK call).
    std::vector<std::array<int64_t, 3>> keys;
    keys.reserve(scene.occupancy_points.size());
    std::array<int64_t, 3> lo{std::numeric_limits<int64_t>::max(),
                              std::numeric_limits<int64_t>::max(),
                              std::numeric_limits<int64_t>::max()},
        hi{std::numeric_limits<int64_t>::min(), std::numeric_limits<int64_t>::min(),
           std::numeric_limits<int64_t>::min()};
    for (size_t i = 0; i < scene.occupancy_points.size(); ++i) {
      const Eigen::Vector3d& p = scene.occupancy_points[i];
      if (!p.allFinite() || p.cwiseAbs().maxCoeff() > 1e6) {
        return absl::InvalidArgumentError(absl::StrCat("occupancy point ", i, " (", p.x(), ", ",
                                                       p.y(), ", ", p.z(),
                                                       ") is not finite or farther than 1e6 m"));
      }
      const std::array<int64_t, 3> k{static_cast<int64_t>(std::floor(p.x() / res)),
                                     static_cast<int64_t>(std::floor(p.y() / res)),
                                     static_cast<int64_t>(std::floor(p.z() / res))};
      for (int a = 0; a < 3; ++a) {
        lo[a] = std::min(lo[a], k[a]);
        hi[a] = std::max(hi[a], k[a]);
      }
      keys.push_back(k);
    }
    // A cloud spanning fewer than 2^21 voxels per axis (10 km at 5 mm) sorts as one 64-bit
    // word per voxel, in the same (x, y, z) order, three times faster.
    constexpr int64_t kSpan = int64_t{1} << 21;
    if (hi[0] - lo[0] < kSpan && hi[1] - lo[1] < kSpan && hi[2] - lo[2] < kSpan) {
      std::vector<uint64_t> packed(keys.size());
      for (size_t i = 0; i < keys.size(); ++i) {
        packed[i] = static_cast<uint64_t>(keys[i][0] - lo[0]) << 42 |
                    static_cast<uint64_t>(keys[i][1] - lo[1]) << 21 |
                    static_cast<uint64_t>(keys[i][2] - lo[2]);
      }
      std::sort(packed.begin(), packed.end());
      packed.erase(std::unique(packed.begin(), packed.end()), packed.end());
      keys.resize(packed.size());
      constexpr uint64_t kMask = static_cast<uint64_t>(kSpan - 1);
      for (size_t i = 0; i < packed.size(); ++i) {
        keys[i] = {lo[0] + static_cast<int64_t>(packed[i] >> 42),
                   lo[1] + static_cast<int64_t>((packed[i] >> 21) & kMask),
                   lo[2] + static_cast<int64_t>(packed[i] & kMask)};
      }
    } else {
      std::sort(keys.begin(), keys.end());
      keys.erase(std::unique(keys.begin(), keys.end()), keys.end());
    }
    c->prims_.reserve(c->prims_.size() + keys.size());
    boxes.reserve(boxes.size() + keys.size());
    auto voxel = std::make_shared<const fcl::Boxd>(res, res, res);
    auto voxel_padded = std::make_shared<const fcl::Boxd>(
        res + 2 * c->padding_, res + 2 * c->padding_, res + 2 * c->padding_);
    c->geometry_.push_back(voxel);
    c->geometry_.push_back(voxel_padded);
    for (const auto& k : keys) {
      internal::CheckPrim p;
      p.obstacle = c->num_obstacles_with_occupancy_ - 1;
      p.kind = internal::PrimKind::kBox;
      p.R_base_cull = Eigen::Matrix3d::Identity();
      p.p_base_cull = (Eigen::Vector3d(k[0], k[1], k[2]) + Eigen::Vector3d::Constant(0.5)) * res;
      p.half = Eigen::Vector3d::Constant(res / 2);
      p.X_base_shape = Eigen::Translation3d(p.p_base_cull) * Eigen::Isometry3d::Identity();
      p.ref_point = p.p_base_cull;
      p.fcl = voxel.get();
      p.fcl_padded = voxel_padded.get();
      p.box = BoxOf(p.R_base_cull, p.p_base_cull, p.half);
      boxes.push_back(p.box);
      c->prims_.push_back(std::move(p));
    }
    c->num_voxels_ = static_cast<int>(keys.size());
  }
  c->tree_.Build(boxes);

  // Allowed pairs.
  for (const auto& o : c->obstacle_names_) named[o];
  const int nb = static_cast<int>(c->bodies_.size());
  const int no = c->num_obstacles_with_occupancy_;
  c->allowed_obstacle_.assign(nb * no, 0);
  std::vector<char> allowed_body(nb * nb, 0);
  auto resolve = [&](const std::string& name, Named* out) -> bool {
    if (name == kAny) {
      for (int b = 0; b < nb; ++b) out->bodies.push_back(b);
      for (int o = 0; o < no; ++o) out->obstacles.push_back(o);
      return true;
    }
    auto it = named.find(name);
    if (it == named.end()) return false;
    *out = it->second;
    return true;
  };
  for (size_t k = 0; k < scene.allowed.size(); ++k) {
    Named x, y;
    const auto& [a, b] = scene.allowed[k];
    for (const auto& [name, out] : {std::pair{&a, &x}, std::pair{&b, &y}}) {
      if (!resolve(*name, out)) {
        return absl::InvalidArgumentError(
            absl::StrCat("allowed pair ", k, " ('", a, "', '", b, "'): '", *name,
                         "' is not a robot link, obstacle, attached body, \"occupancy\" or \"*\""));
      }
    }
    for (int i = 0; i < 2; ++i) {
      const Named& p = i == 0 ? x : y;
      const Named& q = i == 0 ? y : x;
      for (int body : p.bodies) {
        for (int o : q.obstacles) c->allowed_obstacle_[body * no + o] = 1;
        for (int other : q.bodies)
          allowed_body[body * nb + other] = allowed_body[other * nb + body] = 1;
      }
    }
  }
  for (const auto& [att, link] : touching)
    allowed_body[att * nb + link] = allowed_body[link * nb + att] = 1;

  // Self pairs: robot pairs the model checks, and every attached body against every other body.
  for (const auto& [la, lb] : model.self_pairs()) {
    const int a = body_of_link[la], b = body_of_link[lb];
    if (!allowed_body[a * nb + b]) c->self_pairs_.emplace_back(a, b);
  }
  for (int a = 0; a < nb; ++a) {
    if (c->bodies_[a].is_link) continue;
    for (int b = 0; b < nb; ++b) {
      if (b == a || (!c->bodies_[b].is_link && b < a)) continue;
      if (!allowed_body[a * nb + b]) c->self_pairs_.emplace_back(a, b);
    }
  }

  // Displacement lever arms with the attached bodies' reach.
  std::vector<double> reach(model.num_links(), 0.0);
  for (const internal::CheckBody& b : c->bodies_) {
    if (b.is_link) continue;
    for (const CoverSphere& s : b.geometry->cover.spheres) {
      reach[b.link] = std::max(reach[b.link], (b.X_link_body * s.centre).norm() + s.radius);
    }
  }
  c->lever_ = model.LeverArms(reach);
  return c;
}

}  // namespace cell::motion
