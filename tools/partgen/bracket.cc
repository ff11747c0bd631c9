// The bracket: a cast brake-caliper-bracket-like part. A 22 mm plate whose outline is the convex
// hull of a 100 x 75 mm body and two lug ears (radius 22 mm) at +-75 mm, a bolt hole through
// each lug (d13, for the fixture's locating pins), a raised ring boss (d36, 34 mm high) around
// each bolt hole and a central boss (d44, 58 mm high) with a d16 bore. 0.194 m long and about
// 2.3 kg of grey cast iron.
//
// Part frame P: origin at the centre of the flat bottom face, x along the length through both
// bolt holes, z up (out of the bottom face, through the boss), y completing the frame.

#include <cmath>

#include "tools/partgen/part_design.h"
#include "tools/partgen/prism_mesh.h"

namespace cell::partgen {
namespace {

constexpr double kPlate = 0.022;       // plate thickness
constexpr double kBodyHalfX = 0.050;   // body rectangle half length
constexpr double kBodyHalfY = 0.0375;  // body half width
constexpr double kLugRadius = 0.022;
constexpr double kLugBossRadius = 0.018;
constexpr double kLugBossTop = 0.034;
constexpr double kBossRadius = 0.022;
constexpr double kBossTop = 0.058;
constexpr double kBoreRadius = 0.008;

model::Shape Box(double x, double y, double z) {
  model::Shape s;
  s.type = model::ShapeType::kBox;
  s.size << x, y, z;
  return s;
}

model::PlacedShape At(model::Shape s, double x, double y, double z) {
  model::PlacedShape p;
  p.shape = s;
  p.X_parent_shape.translation() << x, y, z;
  return p;
}

// TCP frame from approach z and closing y (both in P).
Eigen::Isometry3d Tcp(const Eigen::Vector3d& p, const Eigen::Vector3d& approach,
                      const Eigen::Vector3d& closing) {
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.linear().col(2) = approach.normalized();
  X.linear().col(1) = closing.normalized();
  X.linear().col(0) = X.linear().col(1).cross(X.linear().col(2));
  X.translation() = p;
  return X;
}

}  // namespace

absl::StatusOr<PartDesign> MakeBracket() {
  PartDesign d;
  d.name = "bracket";
  d.description =
      "cast brake-caliper-bracket-like part: 22 mm plate with two lugs, bolt holes d13 through "
      "the lugs (75 mm either side of the centre), ring bosses around them and a central boss "
      "d44 x 58 mm with a d16 bore; grey cast iron";
  d.frame =
      "origin at the centre of the flat bottom face; x along the length through both bolt "
      "holes; z up out of the bottom face through the boss";
  d.density = 7100.0;

  // Outline: convex hull of the body rectangle and the two lug circles.
  std::vector<Eigen::Vector2d> hull_pts = {{-kBodyHalfX, -kBodyHalfY},
                                           {kBodyHalfX, -kBodyHalfY},
                                           {kBodyHalfX, kBodyHalfY},
                                           {-kBodyHalfX, kBodyHalfY}};
  for (double sx : {-1.0, 1.0}) {
    for (const Eigen::Vector2d& p : Circle({sx * kPinOffset, 0}, kLugRadius, 192)) {
      hull_pts.push_back(p);
    }
  }
  PrismMesh pm;
  const int outline = pm.AddLoop(ConvexHull(hull_pts));
  const int hole_l = pm.AddLoop(Reversed(Circle({-kPinOffset, 0}, kBoltHoleRadius, 64)));
  const int hole_r = pm.AddLoop(Reversed(Circle({kPinOffset, 0}, kBoltHoleRadius, 64)));
  const int bore = pm.AddLoop(Reversed(Circle({0, 0}, kBoreRadius, 64)));
  const int ring_l = pm.AddLoop(Circle({-kPinOffset, 0}, kLugBossRadius, 128));
  const int ring_r = pm.AddLoop(Circle({kPinOffset, 0}, kLugBossRadius, 128));
  const int boss = pm.AddLoop(Circle({0, 0}, kBossRadius, 160));
  const int base = pm.AddPrism(outline, {hole_l, hole_r, bore}, 0.0, kPlate, -1);
  pm.AddPrism(ring_l, {hole_l}, kPlate, kLugBossTop, base);
  pm.AddPrism(ring_r, {hole_r}, kPlate, kLugBossTop, base);
  pm.AddPrism(boss, {bore}, kPlate, kBossTop, base);
  absl::StatusOr<model::TriangleMesh> mesh = pm.Build();
  if (!mesh.ok()) return mesh.status();
  d.mesh = *std::move(mesh);

  // Collision: body box, a square frame of 4 boxes around each bolt hole (so the fixture pins
  // pass through in physics too), the boss cylinder. 10 primitives.
  d.collision.push_back(At(Box(0.11, 2 * kBodyHalfY, kPlate), 0, 0, kPlate / 2));
  const double in = kBoltHoleRadius + 0.0002;  // window half size: pin 6.25 mm fits
  const double out = kLugRadius;
  for (double sx : {-1.0, 1.0}) {
    const double cx = sx * kPinOffset;
    const double h = kLugBossTop;
    d.collision.push_back(At(Box(2 * out, out - in, h), cx, (in + out) / 2, h / 2));
    d.collision.push_back(At(Box(2 * out, out - in, h), cx, -(in + out) / 2, h / 2));
    d.collision.push_back(At(Box(out - in, 2 * in, h), cx + (in + out) / 2, 0, h / 2));
    d.collision.push_back(At(Box(out - in, 2 * in, h), cx - (in + out) / 2, 0, h / 2));
  }
  model::Shape boss_cyl;
  boss_cyl.type = model::ShapeType::kCylinder;
  boss_cyl.radius = kBossRadius;
  boss_cyl.length = kBossTop;
  d.collision.push_back(At(boss_cyl, 0, 0, kBossTop / 2));

  // Grasp candidates (checked on the mesh by the generator).
  const Eigen::Vector3d X(1, 0, 0), Y(0, 1, 0), Z(0, 0, 1);
  const double boss_z = kPlate + 0.024;  // jaw tips 4 mm above the plate
  d.grasps = {
      {"boss_top_across", Tcp({0, 0, boss_z}, -Z, Y)},
      {"boss_top_along", Tcp({0, 0, boss_z}, -Z, X)},
      {"body_top_across_left", Tcp({-0.040, 0, kPlate / 2}, -Z, Y)},
      {"body_top_across_right", Tcp({0.040, 0, kPlate / 2}, -Z, Y)},
      {"edge_pinch_left", Tcp({-0.040, kBodyHalfY - 0.017, kPlate / 2}, -Y, Z)},
      {"edge_pinch_right", Tcp({0.040, kBodyHalfY - 0.017, kPlate / 2}, -Y, Z)},
      {"edge_pinch_back_left", Tcp({-0.040, -kBodyHalfY + 0.017, kPlate / 2}, Y, Z)},
      {"edge_pinch_back_right", Tcp({0.040, -kBodyHalfY + 0.017, kPlate / 2}, Y, Z)},
  };
  for (double sx : {-1.0, 1.0}) {
    d.holes.push_back({sx < 0 ? "bolt_hole_left" : "bolt_hole_right",
                       Eigen::Vector3d(sx * kPinOffset, 0, 0), kBoltHoleRadius, kLugBossTop});
  }
  d.holes.push_back({"boss_bore", Eigen::Vector3d::Zero(), kBoreRadius, kBossTop});
  d.X_fixture_P = Eigen::Isometry3d::Identity();  // bottom face on the plate, holes on the pins
  d.symmetry_orders = Eigen::Vector3i(1, 1, 2);   // 180 deg about z
  d.material.name = "cast_iron_dark";
  d.material.albedo = Eigen::Vector3d(0.10, 0.10, 0.105);
  d.material.specular = 0.25;
  d.material.shininess = 40.0;
  d.material.friction = 0.45;
  d.material.restitution = 0.05;
  return d;
}

}  // namespace cell::partgen
