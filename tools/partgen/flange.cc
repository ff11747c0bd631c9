// The flange: a round cast flange, a d184 x 7 mm disc with a d60 bore, four d13 bolt holes on
// a d150 bolt circle (two opposite holes fit the fixture's pins) and a hub d90 x 31 mm above
// the disc. About 1.9 kg of cast iron: a second, different part type for the library (mixed
// lines).
//
// Part frame P: origin at the centre of the flat bottom face, z up along the axis through the
// hub, x through a bolt hole.

#include <cmath>

#include "tools/partgen/part_design.h"
#include "tools/partgen/prism_mesh.h"

namespace cell::partgen {
namespace {

constexpr double kRadius = 0.092;
constexpr double kDisc = 0.007;
constexpr double kBore = 0.030;
constexpr double kHubRadius = 0.045;
constexpr double kHubTop = 0.038;

model::PlacedShape Placed(const model::Shape& s, const Eigen::Vector3d& p, double yaw) {
  model::PlacedShape ps;
  ps.shape = s;
  ps.X_parent_shape.translation() = p;
  ps.X_parent_shape.linear() = Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  return ps;
}

Eigen::Isometry3d Tcp(const Eigen::Vector3d& p, const Eigen::Vector3d& approach,
                      const Eigen::Vector3d& closing) {
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.linear().col(2) = approach.normalized();
  X.linear().col(1) = closing.normalized();
  X.linear().col(0) = X.linear().col(1).cross(X.linear().col(2));
  X.translation() = p;
  return X;
}

// Distance from point p to the box of half extents h centred at c, rotated by yaw.
double BoxDistance(const Eigen::Vector2d& p, const Eigen::Vector2d& c, double yaw,
                   const Eigen::Vector2d& h) {
  const Eigen::Vector2d d = Eigen::Rotation2Dd(-yaw) * (p - c);
  const Eigen::Vector2d q = d.cwiseAbs() - h;
  return q.cwiseMax(0.0).norm() + std::min(q.maxCoeff(), 0.0);
}

}  // namespace

absl::StatusOr<PartDesign> MakeFlange() {
  PartDesign d;
  d.name = "flange";
  d.description =
      "round cast flange: disc d184 x 7 mm, bore d60, four bolt holes d13 on a d150 bolt "
      "circle, hub d90 up to 38 mm; cast iron";
  d.frame =
      "origin at the centre of the flat bottom face; z up along the axis through the hub; x "
      "through a bolt hole";
  d.density = 7100.0;

  PrismMesh pm;
  const int outline = pm.AddLoop(Circle({0, 0}, kRadius, 288));
  const int bore = pm.AddLoop(Reversed(Circle({0, 0}, kBore, 128)));
  std::vector<int> holes = {bore};
  for (int k = 0; k < 4; ++k) {
    const double a = k * M_PI / 2;
    holes.push_back(pm.AddLoop(Reversed(
        Circle({kPinOffset * std::cos(a), kPinOffset * std::sin(a)}, kBoltHoleRadius, 64))));
  }
  const int hub = pm.AddLoop(Circle({0, 0}, kHubRadius, 192));
  const int base = pm.AddPrism(outline, holes, 0.0, kDisc, -1);
  pm.AddPrism(hub, {bore}, kDisc, kHubTop, base);
  absl::StatusOr<model::TriangleMesh> mesh = pm.Build();
  if (!mesh.ok()) return mesh.status();
  d.mesh = *std::move(mesh);

  // Collision (10 primitives): the hub as a cylinder, the disc inside the bolt circle as a
  // cylinder, the ring outside it as boxes that leave the bolt holes open for the pins.
  model::Shape cyl;
  cyl.type = model::ShapeType::kCylinder;
  cyl.radius = kHubRadius;
  cyl.length = kHubTop - kDisc;
  d.collision.push_back(Placed(cyl, {0, 0, (kHubTop + kDisc) / 2}, 0));
  const double clear = kBoltHoleRadius + 0.0002;
  cyl.radius = kPinOffset - clear;
  cyl.length = kDisc;
  d.collision.push_back(Placed(cyl, {0, 0, kDisc / 2}, 0));
  // The ring outside: eight tangential boxes at 22.5 + k 45 deg, each as long as its corners
  // stay inside the disc and clear of the bolt holes.
  const double r_a = kPinOffset - clear - 0.003, r_b = kRadius - 0.002;
  const double hr = (r_b - r_a) / 2, rc = (r_b + r_a) / 2;
  for (int k = 0; k < 8; ++k) {
    const double a = M_PI / 8 + k * M_PI / 4;
    const Eigen::Vector2d c = Eigen::Rotation2Dd(a) * Eigen::Vector2d(rc, 0);
    auto fits = [&](double ht) {
      if (std::hypot(r_b, ht) > kRadius - 0.001) return false;
      for (int h = 0; h < 4; ++h) {
        const Eigen::Vector2d hole =
            Eigen::Rotation2Dd(h * M_PI / 2) * Eigen::Vector2d(kPinOffset, 0);
        if (BoxDistance(hole, c, a, {hr, ht}) < clear) return false;
      }
      return true;
    };
    double ht = 0.001;
    for (int it = 0; it < 500 && fits(ht + 0.0002); ++it) ht += 0.0002;
    model::Shape box;
    box.type = model::ShapeType::kBox;
    box.size << 2 * hr, 2 * ht, kDisc;
    d.collision.push_back(Placed(box, {c.x(), c.y(), kDisc / 2}, a));
  }

  // Grasps: pinching the hub wall from above (one jaw in the bore), and pinching the disc rim
  // from the side between two bolt holes.
  const Eigen::Vector3d Z(0, 0, 1);
  const double wall_r = (kBore + kHubRadius) / 2;
  for (int k = 0; k < 4; ++k) {
    const double a = M_PI / 4 + k * M_PI / 2;
    const Eigen::Vector3d radial(std::cos(a), std::sin(a), 0);
    d.grasps.push_back({"hub_wall_" + std::to_string(k),
                        Tcp(wall_r * radial + Eigen::Vector3d(0, 0, kHubTop - 0.010), -Z, radial)});
  }
  for (int k = 0; k < 4; ++k) {
    const double a = M_PI / 4 + k * M_PI / 2;
    const Eigen::Vector3d radial(std::cos(a), std::sin(a), 0);
    d.grasps.push_back(
        {"rim_pinch_" + std::to_string(k),
         Tcp((kRadius - 0.018) * radial + Eigen::Vector3d(0, 0, kDisc / 2), -radial, Z)});
  }
  for (int k = 0; k < 4; ++k) {
    const double a = k * M_PI / 2;
    d.holes.push_back({"bolt_hole_" + std::to_string(k),
                       Eigen::Vector3d(kPinOffset * std::cos(a), kPinOffset * std::sin(a), 0),
                       kBoltHoleRadius, kDisc});
  }
  d.holes.push_back({"bore", Eigen::Vector3d::Zero(), kBore, kHubTop});
  d.X_fixture_P = Eigen::Isometry3d::Identity();  // two opposite bolt holes on the pins
  d.symmetry_orders = Eigen::Vector3i(1, 1, 4);   // 90 deg about z
  d.material.name = "cast_iron_machined";
  d.material.albedo = Eigen::Vector3d(0.16, 0.16, 0.17);
  d.material.specular = 0.35;
  d.material.shininess = 60.0;
  d.material.friction = 0.4;
  d.material.restitution = 0.05;
  return d;
}

std::vector<std::string> PartNames() { return {"bracket", "flange"}; }

absl::StatusOr<PartDesign> MakePart(const std::string& name) {
  if (name == "bracket") return MakeBracket();
  if (name == "flange") return MakeFlange();
  return absl::NotFoundError("unknown part type '" + name + "' (known: bracket, flange)");
}

}  // namespace cell::partgen
