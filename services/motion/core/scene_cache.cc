// SceneCache and SceneDigest (scene_cache.h).
#include "services/motion/core/scene_cache.h"

#include <cstring>
#include <string>

namespace cell::motion::internal {
namespace {

class Fnv {
 public:
  // FNV-1a over 64-bit words, then the tail bytes: a scene's cloud is ~100 KB and is hashed on
  // every call, so a byte at a time would cost a third of a small ComputeIk.
  void Bytes(const void* p, size_t n) {
    const auto* b = static_cast<const unsigned char*>(p);
    size_t i = 0;
    for (; i + 8 <= n; i += 8) {
      uint64_t w;
      std::memcpy(&w, b + i, 8);
      h_ = (h_ ^ w) * 0x100000001b3ull;
      h_ ^= h_ >> 32;
    }
    for (; i < n; ++i) h_ = (h_ ^ b[i]) * 0x100000001b3ull;
  }
  void U64(uint64_t v) { Bytes(&v, sizeof v); }
  void D(double v) { Bytes(&v, sizeof v); }
  void S(const std::string& s) {
    U64(s.size());
    Bytes(s.data(), s.size());
  }
  void Pose(const Eigen::Isometry3d& X) { Bytes(X.matrix().data(), 16 * sizeof(double)); }
  void Shapes(const std::vector<model::PlacedShape>& shapes) {
    U64(shapes.size());
    for (const model::PlacedShape& s : shapes) {
      U64(static_cast<uint64_t>(s.shape.type));
      Bytes(s.shape.size.data(), 3 * sizeof(double));
      D(s.shape.radius);
      D(s.shape.length);
      S(s.shape.mesh_path);
      Bytes(s.shape.mesh_scale.data(), 3 * sizeof(double));
      Pose(s.X_parent_shape);
    }
  }
  uint64_t value() const { return h_; }

 private:
  uint64_t h_ = 0xcbf29ce484222325ull;
};

}  // namespace

uint64_t SceneDigest(const SceneIn& in, double padding_floor) {
  Fnv h;
  h.U64(in.X_world_base.has_value());
  if (in.X_world_base) h.Pose(*in.X_world_base);
  h.U64(in.articulations.size());
  for (const auto& [name, value] : in.articulations) {
    h.S(name);
    h.D(value);
  }
  h.U64(in.objects.size());
  for (const ObjectIn& o : in.objects) {
    h.S(o.id);
    h.S(o.frame);
    h.Pose(o.X_frame_object);
    h.Shapes(o.shapes);
  }
  const OccupancyIn& c = in.occupancy;
  h.S(c.frame);
  h.U64(c.points.size());
  for (const Eigen::Vector3d& p : c.points) h.Bytes(p.data(), 3 * sizeof(double));
  h.U64(c.labels.size());
  if (!c.labels.empty()) h.Bytes(c.labels.data(), c.labels.size() * sizeof(uint32_t));
  h.D(c.resolution);
  h.U64(c.ignore_labels.size());
  for (uint32_t l : c.ignore_labels) h.U64(l);
  h.U64(in.attached.size());
  for (const AttachedIn& a : in.attached) {
    h.S(a.id);
    h.S(a.link);
    h.S(a.part_type);
    h.Shapes(a.shapes);
    h.Pose(a.X_link_object);
    h.U64(a.touch_links.size());
    for (const std::string& t : a.touch_links) h.S(t);
  }
  h.U64(in.allowed_collisions.size());
  for (const auto& [a, b] : in.allowed_collisions) {
    h.S(a);
    h.S(b);
  }
  h.D(in.padding);
  // gripper_width is left out: it sets the start state's fingers, not the scene's geometry.
  h.S(in.moveit_scene_yaml);
  h.D(padding_floor);
  return h.value();
}

std::shared_ptr<const BuiltScene> SceneCache::Find(uint64_t key) const {
  absl::MutexLock lock(&mu_);
  for (auto it = entries_.begin(); it != entries_.end(); ++it) {
    if (it->first != key) continue;
    std::shared_ptr<const BuiltScene> built = it->second;
    // The most recently used first: a scene in use outlives four others built meanwhile.
    if (it != entries_.begin()) {
      auto entry = std::move(*it);
      entries_.erase(it);
      entries_.push_front(std::move(entry));
    }
    return built;
  }
  return nullptr;
}

void SceneCache::Put(uint64_t key, std::shared_ptr<const BuiltScene> built) {
  absl::MutexLock lock(&mu_);
  for (const auto& e : entries_) {
    if (e.first == key) return;
  }
  entries_.emplace_front(key, std::move(built));
  while (entries_.size() > capacity_) entries_.pop_back();
}

}  // namespace cell::motion::internal
