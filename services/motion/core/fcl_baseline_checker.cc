#include "services/motion/core/fcl_baseline_checker.h"

#include <array>
#include <cmath>
#include <set>
#include <utility>

#include "absl/strings/str_cat.h"
#include "fcl/broadphase/broadphase_dynamic_AABB_tree.h"
#include "fcl/geometry/shape/box.h"
#include "fcl/narrowphase/collision.h"
#include "fcl/narrowphase/collision_object.h"
#include "services/common/core/status_macros.h"
#include "services/motion/core/collision_checker.h"

namespace cell::motion {
namespace internal {

struct BaselineTag {
  bool robot = false;
  std::string name;
};

struct BaselineBody {
  BaselineTag tag;
  int link = -1;
  bool offset = false;
  Eigen::Isometry3d X_link_body = Eigen::Isometry3d::Identity();
  std::vector<Eigen::Isometry3d> X_body_shape;
  std::vector<std::unique_ptr<fcl::CollisionObjectd>> objects;
};

struct BaselineWorld {
  fcl::DynamicAABBTreeCollisionManagerd manager;
  std::vector<std::unique_ptr<BaselineTag>> obstacle_tags;
  std::vector<std::unique_ptr<fcl::CollisionObjectd>> obstacles;
  std::vector<BaselineBody> bodies;
  std::vector<std::pair<int, int>> self_pairs;
  std::set<std::pair<std::string, std::string>> allowed;  // both orders stored

  bool Allowed(const std::string& a, const std::string& b) const {
    return allowed.contains({a, b}) || allowed.contains({a, "*"}) || allowed.contains({"*", b}) ||
           allowed.contains({"*", "*"});
  }
};

}  // namespace internal
namespace {

using internal::BaselineBody;
using internal::BaselineTag;
using internal::BaselineWorld;

std::unique_ptr<fcl::CollisionObjectd> MakeObject(
    const std::shared_ptr<const fcl::CollisionGeometryd>& g, const Eigen::Isometry3d& X) {
  // FCL's objects take non-const geometry; collision queries only read it.
  auto object = std::make_unique<fcl::CollisionObjectd>(
      std::const_pointer_cast<fcl::CollisionGeometryd>(g), X);
  object->computeAABB();
  return object;
}

struct Query {
  const BaselineWorld* world;
  Contact* contact;
  bool hit = false;
};

bool OnPair(fcl::CollisionObjectd* o1, fcl::CollisionObjectd* o2, void* data) {
  auto* q = static_cast<Query*>(data);
  const auto* t1 = static_cast<const BaselineTag*>(o1->getUserData());
  const auto* t2 = static_cast<const BaselineTag*>(o2->getUserData());
  const BaselineTag* robot = t1->robot ? t1 : t2;
  const BaselineTag* other = t1->robot ? t2 : t1;
  if (q->world->Allowed(robot->name, other->name)) return false;
  const fcl::CollisionRequestd request;
  fcl::CollisionResultd result;
  if (fcl::collide(o1, o2, request, result) == 0) return false;
  q->hit = true;
  if (q->contact != nullptr) {
    q->contact->link = robot->name;
    q->contact->obstacle = other->name;
    q->contact->penetration = 0.0;
  }
  return true;  // stop
}

}  // namespace

FclBaselineChecker::~FclBaselineChecker() = default;

absl::StatusOr<std::unique_ptr<FclBaselineChecker>> FclBaselineChecker::Create(
    const RobotCollisionModel& model, const SceneGeometry& scene) {
  // Same validation (and messages) as the culling checker.
  CELL_RETURN_IF_ERROR(CollisionChecker::Create(model, scene).status());
  auto c = std::unique_ptr<FclBaselineChecker>(new FclBaselineChecker());
  c->model_ = &model;
  c->world_ = std::make_unique<BaselineWorld>();
  BaselineWorld& w = *c->world_;
  const model::RobotModel& robot = model.robot();
  for (const auto& [a, b] : scene.allowed) {
    w.allowed.insert({a, b});
    w.allowed.insert({b, a});
  }

  std::vector<int> body_of_link(model.num_links(), -1);
  for (int l = 0; l < model.num_links(); ++l) {
    if (model.link(l).empty()) continue;
    BaselineBody b;
    b.tag = {true, robot.links()[l].name};
    b.link = l;
    for (const internal::ShapeGeometry& g : model.link(l).shapes) {
      b.X_body_shape.push_back(g.X_body_shape);
      b.objects.push_back(MakeObject(g.fcl, Eigen::Isometry3d::Identity()));
    }
    body_of_link[l] = static_cast<int>(w.bodies.size());
    w.bodies.push_back(std::move(b));
  }
  for (const AttachedBody& att : scene.attached) {
    BaselineBody b;
    b.tag = {true, att.id};
    b.link = att.link;
    b.offset = true;
    b.X_link_body = att.X_link_body;
    for (size_t s = 0; s < att.shapes.size(); ++s) {
      CELL_ASSIGN_OR_RETURN(internal::ShapeGeometry g,
                            internal::MakeShapeGeometry(att.shapes[s], att.id));
      b.X_body_shape.push_back(g.X_body_shape);
      b.objects.push_back(MakeObject(g.fcl, Eigen::Isometry3d::Identity()));
    }
    w.allowed.insert({att.id, robot.links()[att.link].name});
    w.allowed.insert({robot.links()[att.link].name, att.id});
    for (const std::string& t : att.touch_links) {
      w.allowed.insert({att.id, t});
      w.allowed.insert({t, att.id});
    }
    if (!b.objects.empty()) w.bodies.push_back(std::move(b));
  }
  for (BaselineBody& b : w.bodies) {
    for (auto& o : b.objects) o->setUserData(&b.tag);
  }

  // World: every obstacle shape and occupancy voxel in one dynamic AABB tree.
  auto add = [&](const std::shared_ptr<const fcl::CollisionGeometryd>& g,
                 const Eigen::Isometry3d& X, BaselineTag* tag) {
    w.obstacles.push_back(MakeObject(g, X));
    w.obstacles.back()->setUserData(tag);
  };
  for (const Obstacle& ob : scene.obstacles) {
    w.obstacle_tags.push_back(std::make_unique<BaselineTag>(BaselineTag{false, ob.name}));
    for (size_t s = 0; s < ob.shapes.size(); ++s) {
      CELL_ASSIGN_OR_RETURN(internal::ShapeGeometry g,
                            internal::MakeShapeGeometry(ob.shapes[s], ob.name));
      add(g.fcl, ob.X_base_obstacle * g.X_body_shape, w.obstacle_tags.back().get());
    }
  }
  if (!scene.occupancy_points.empty()) {
    const double res = scene.occupancy_resolution;
    w.obstacle_tags.push_back(std::make_unique<BaselineTag>(BaselineTag{false, "occupancy"}));
    auto voxel = std::make_shared<const fcl::Boxd>(res, res, res);
    std::set<std::array<int64_t, 3>> keys;
    for (const Eigen::Vector3d& p : scene.occupancy_points) {
      keys.insert({static_cast<int64_t>(std::floor(p.x() / res)),
                   static_cast<int64_t>(std::floor(p.y() / res)),
                   static_cast<int64_t>(std::floor(p.z() / res))});
    }
    for (const auto& k : keys) {
      const Eigen::Vector3d centre =
          (Eigen::Vector3d(k[0], k[1], k[2]) + Eigen::Vector3d::Constant(0.5)) * res;
      add(voxel, Eigen::Isometry3d(Eigen::Translation3d(centre)), w.obstacle_tags.back().get());
    }
  }
  std::vector<fcl::CollisionObjectd*> objects;
  for (auto& o : w.obstacles) objects.push_back(o.get());
  w.manager.registerObjects(objects);
  w.manager.setup();

  // Self pairs: non-disabled link pairs, attached bodies against every other body.
  for (const auto& [la, lb] : model.self_pairs()) {
    w.self_pairs.emplace_back(body_of_link[la], body_of_link[lb]);
  }
  for (int a = 0; a < static_cast<int>(w.bodies.size()); ++a) {
    if (w.bodies[a].offset == false) continue;
    for (int b = 0; b < static_cast<int>(w.bodies.size()); ++b) {
      if (b != a && (!w.bodies[b].offset || b > a)) w.self_pairs.emplace_back(a, b);
    }
  }
  return c;
}

bool FclBaselineChecker::IsFree(const std::vector<Eigen::Isometry3d>& X, Contact* contact) const {
  CELL_DEMAND(static_cast<int>(X.size()) == model_->num_links());
  BaselineWorld& w = *world_;
  for (BaselineBody& b : w.bodies) {
    const Eigen::Isometry3d X_body = b.offset ? X[b.link] * b.X_link_body : X[b.link];
    for (size_t s = 0; s < b.objects.size(); ++s) {
      b.objects[s]->setTransform(X_body * b.X_body_shape[s]);
      b.objects[s]->computeAABB();
    }
  }
  Query q{&w, contact};
  for (BaselineBody& b : w.bodies) {
    for (auto& o : b.objects) {
      w.manager.collide(o.get(), &q, &OnPair);
      if (q.hit) return false;
    }
  }
  for (const auto& [a, b] : w.self_pairs) {
    const BaselineBody& A = w.bodies[a];
    const BaselineBody& B = w.bodies[b];
    if (w.Allowed(A.tag.name, B.tag.name)) continue;
    for (const auto& oa : A.objects) {
      for (const auto& ob : B.objects) {
        if (!oa->getAABB().overlap(ob->getAABB())) continue;
        const fcl::CollisionRequestd request;
        fcl::CollisionResultd result;
        if (fcl::collide(oa.get(), ob.get(), request, result) == 0) continue;
        if (contact != nullptr) *contact = {A.tag.name, B.tag.name, 0.0};
        return false;
      }
    }
  }
  return true;
}

}  // namespace cell::motion
