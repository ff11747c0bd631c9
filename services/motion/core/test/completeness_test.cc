// Completeness: every static solid of the simulator's Bullet world is in the planner's
// collision world. The simulator's world is built exactly as robot-sim builds it
// (sim::PhysicsWorld::Create from the same URDF, cell.yaml and part library); for every Bullet
// collision object that is a workstation solid, points inside each of its child shapes are
// probed with a 1 mm sphere attached to the planner's robot, which must collide with the
// planner obstacle of the same name. The planner may have no obstacle the simulator lacks.
// This is the check that makes "the missing fence post" impossible: dropping any solid from
// CellObstacles fails it.
#include <map>
#include <set>
#include <string>

#include "BulletCollision/CollisionShapes/btTriangleMeshShape.h"
#include "btBulletCollisionCommon.h"
#include "gtest/gtest.h"
#include "services/common/model/part_library.h"
#include "services/motion/core/collision_checker.h"
#include "services/motion/core/scene_sources.h"
#include "services/motion/core/test/collision_test_util.h"
#include "sim/core/physics/world.h"
#include "sim/core/physics/world_impl.h"

namespace cell::motion {
namespace {

const btCollisionWorld& BulletWorld(const sim::PhysicsWorld& world) {
  return dynamic_cast<const sim::internal::PhysicsWorldImpl&>(world).collision_world();
}

Eigen::Vector3d ToEigen(const btVector3& v) { return Eigen::Vector3d(v.x(), v.y(), v.z()); }
Eigen::Isometry3d ToEigen(const btTransform& X) { return sim::internal::ToEigen(X); }

// Points inside (or, for triangle meshes, on) a Bullet child shape, in its frame; its volume.
std::vector<Eigen::Vector3d> Inside(const btCollisionShape* shape, double* volume) {
  std::vector<Eigen::Vector3d> out = {Eigen::Vector3d::Zero()};
  *volume = 0;
  if (const auto* box = dynamic_cast<const btBoxShape*>(shape)) {
    const Eigen::Vector3d h = ToEigen(box->getHalfExtentsWithMargin());
    *volume = 8 * h.prod();
    for (int c = 0; c < 27; ++c) {
      const Eigen::Vector3d s(c % 3 - 1, c / 3 % 3 - 1, c / 9 - 1);
      out.push_back(0.95 * s.cwiseProduct(h));
    }
  } else if (const auto* cyl = dynamic_cast<const btCylinderShapeZ*>(shape)) {
    const Eigen::Vector3d h = ToEigen(cyl->getHalfExtentsWithMargin());
    *volume = M_PI * h.x() * h.x() * 2 * h.z();
    for (int k = 0; k < 8; ++k) {
      const double t = 2 * M_PI * k / 8;
      for (double z : {-0.95, 0.0, 0.95}) {
        out.emplace_back(0.95 * h.x() * std::cos(t), 0.95 * h.x() * std::sin(t), z * h.z());
      }
    }
  } else if (const auto* sphere = dynamic_cast<const btSphereShape*>(shape)) {
    const double r = sphere->getRadius();
    *volume = 4.0 / 3.0 * M_PI * r * r * r;
    for (int k = 0; k < 3; ++k) {
      out.push_back(0.95 * r * Eigen::Vector3d::Unit(k));
      out.push_back(-0.95 * r * Eigen::Vector3d::Unit(k));
    }
  } else if (const auto* hull = dynamic_cast<const btConvexHullShape*>(shape)) {
    Eigen::Vector3d c = Eigen::Vector3d::Zero();
    for (int i = 0; i < hull->getNumPoints(); ++i) c += ToEigen(hull->getScaledPoint(i));
    c /= hull->getNumPoints();
    out = {c};
    for (int i = 0; i < hull->getNumPoints(); ++i) {
      out.push_back(c + 0.9 * (ToEigen(hull->getScaledPoint(i)) - c));
    }
  } else if (const auto* mesh = dynamic_cast<const btBvhTriangleMeshShape*>(shape)) {
    out.clear();
    struct Collect : btTriangleCallback {
      std::vector<Eigen::Vector3d>* out;
      void processTriangle(btVector3* t, int, int) override {
        out->push_back((ToEigen(t[0]) + ToEigen(t[1]) + ToEigen(t[2])) / 3);
      }
    } collect;
    collect.out = &out;
    const btVector3 big(1e6, 1e6, 1e6);
    mesh->processAllTriangles(&collect, -big, big);
  } else {
    ADD_FAILURE() << "unexpected Bullet shape type " << shape->getShapeType();
  }
  return out;
}

double PlannerVolume(const Obstacle& o) {
  double v = 0;
  for (const model::PlacedShape& s : o.shapes) {
    switch (s.shape.type) {
      case model::ShapeType::kBox:
        v += s.shape.size.prod();
        break;
      case model::ShapeType::kCylinder:
        v += M_PI * s.shape.radius * s.shape.radius * s.shape.length;
        break;
      case model::ShapeType::kSphere:
        v += 4.0 / 3.0 * M_PI * std::pow(s.shape.radius, 3);
        break;
      case model::ShapeType::kMesh:
        break;
    }
  }
  return v;
}

void CheckWorld(double door_opening) {
  const testing::LoadedRobot& humanoid = testing::Humanoid();
  const model::CellDescription& cell = testing::Cell();
  absl::StatusOr<model::PartLibrary> parts =
      model::PartLibrary::Load(testing::SourceDir() + "/sim/assets/parts");
  ASSERT_TRUE(parts.ok()) << parts.status();
  absl::StatusOr<std::unique_ptr<sim::PhysicsWorld>> world =
      sim::PhysicsWorld::Create(*humanoid.robot, cell, *parts, sim::PhysicsOptions());
  ASSERT_TRUE(world.ok()) << world.status();
  const Eigen::Isometry3d X_W_base = cell.FindStation("bin")->X_W_base;
  (*world)->SetBasePose(X_W_base);
  (*world)->SetDoorOpening(door_opening);
  (*world)->Step();

  const std::vector<Obstacle> planner = CellObstacles(cell, X_W_base, door_opening);
  std::map<std::string, const Obstacle*> by_name;
  for (const Obstacle& o : planner) by_name[o.name] = &o;
  const Eigen::Isometry3d X_base_W = X_W_base.inverse();
  const std::vector<Eigen::Isometry3d> X = testing::LinkPoses(
      *humanoid.robot, Eigen::VectorXd::Zero(humanoid.robot->actuated_joints().size()));

  std::set<std::string> simulated;
  int probes = 0;
  const btCollisionObjectArray& objects = BulletWorld(**world).getCollisionObjectArray();
  for (int i = 0; i < objects.size(); ++i) {
    const auto* tag = static_cast<const sim::internal::BodyTag*>(objects[i]->getUserPointer());
    ASSERT_NE(tag, nullptr) << "Bullet object " << i << " without a tag";
    if (tag->name.rfind("link:", 0) == 0 || tag->name.rfind("part:", 0) == 0) continue;
    ASSERT_EQ(tag->name.rfind("solid:", 0), 0u) << tag->name;
    const std::string name = tag->name.substr(6);
    simulated.insert(name);
    const auto it = by_name.find(name);
    ASSERT_TRUE(it != by_name.end())
        << "the simulator's solid '" << name << "' is missing from the planner's collision world";
    const auto* compound = dynamic_cast<const btCompoundShape*>(objects[i]->getCollisionShape());
    ASSERT_NE(compound, nullptr) << name;
    ASSERT_EQ(compound->getNumChildShapes(), static_cast<int>(it->second->shapes.size())) << name;
    double volume = 0;
    for (int c = 0; c < compound->getNumChildShapes(); ++c) {
      const Eigen::Isometry3d X_W_child =
          ToEigen(objects[i]->getWorldTransform()) * ToEigen(compound->getChildTransform(c));
      double v = 0;
      for (const Eigen::Vector3d& p : Inside(compound->getChildShape(c), &v)) {
        // A 1 mm probe at the point, carried by the robot's base, may touch only this solid.
        SceneGeometry scene;
        scene.obstacles = {*it->second};
        AttachedBody probe;
        probe.id = "probe";
        probe.link = 0;
        probe.X_link_body.translation() = X_base_W * X_W_child * p;
        model::PlacedShape ball;
        ball.shape.type = model::ShapeType::kSphere;
        ball.shape.radius = 0.001;
        probe.shapes = {ball};
        scene.attached = {probe};
        for (const model::Link& l : humanoid.robot->links())
          scene.allowed.emplace_back(l.name, "*");
        auto checker = CollisionChecker::Create(*humanoid.model, scene);
        ASSERT_TRUE(checker.ok()) << checker.status();
        Contact contact;
        EXPECT_FALSE((*checker)->IsFree(X, &contact))
            << "solid '" << name << "' child " << c << ": the point " << (X_W_child * p).transpose()
            << " (world) of the simulator's solid is not in the planner's obstacle";
        EXPECT_EQ(contact.obstacle, name);
        ++probes;
      }
      volume += v;
    }
    if (volume > 0) {
      EXPECT_NEAR(volume, PlannerVolume(*it->second), 1e-9 * volume) << name;
    }
  }
  for (const Obstacle& o : planner) {
    EXPECT_TRUE(simulated.contains(o.name))
        << "planner obstacle '" << o.name << "' is not in the simulator's world";
  }
  EXPECT_EQ(simulated.size(), planner.size());
  EXPECT_GT(probes, 1000);
}

TEST(CompletenessTest, EverySimulatorSolidIsInThePlannersWorldDoorClosed) { CheckWorld(0.0); }

TEST(CompletenessTest, EverySimulatorSolidIsInThePlannersWorldDoorOpen) { CheckWorld(0.3); }

}  // namespace
}  // namespace cell::motion
