#pragma once
// Test helper: a coarse collision check of the robot against itself and the cell, used to show
// that named poses and hand-tuned reach configurations are free (real collision checking is
// motion planning's job). Each robot primitive is filled with inscribed spheres; cell primitives
// are exact (point-to-box / point-to-cylinder distances). Links joined by fixed joints form one
// body; bodies joined by a moving joint are not checked against each other.

#include <algorithm>
#include <cmath>
#include <map>
#include <set>
#include <string>
#include <vector>

#include "Eigen/Core"
#include "Eigen/Geometry"
#include "services/common/model/cell_description.h"
#include "services/common/model/robot_model.h"

namespace cell::model::testing {

struct Ball {
  Eigen::Vector3d p;  ///< in the link frame
  double r;
};

inline std::vector<Ball> InscribedBalls(const PlacedShape& ps) {
  std::vector<Ball> out;
  const Shape& s = ps.shape;
  auto add = [&](const Eigen::Vector3d& p, double r) { out.push_back({ps.X_parent_shape * p, r}); };
  auto steps = [](double half, double r) {
    std::vector<double> v;
    const double span = std::max(0.0, half - r);
    const int n = std::max(1, static_cast<int>(std::ceil(2 * span / r)));
    for (int i = 0; i <= n; ++i) v.push_back(span == 0 ? 0.0 : -span + 2 * span * i / n);
    return v;
  };
  if (s.type == ShapeType::kSphere) {
    add(Eigen::Vector3d::Zero(), s.radius);
  } else if (s.type == ShapeType::kBox) {
    const Eigen::Vector3d h = 0.5 * s.size;
    int k;
    const double r = h.minCoeff(&k);
    const int a = (k + 1) % 3, b = (k + 2) % 3;
    for (double u : steps(h[a], r)) {
      for (double v : steps(h[b], r)) {
        Eigen::Vector3d p = Eigen::Vector3d::Zero();
        p[a] = u;
        p[b] = v;
        add(p, r);
      }
    }
  } else if (s.type == ShapeType::kCylinder) {
    if (s.length / 2 >= s.radius) {
      for (double z : steps(s.length / 2, s.radius)) add(Eigen::Vector3d(0, 0, z), s.radius);
    } else {
      const double r = s.length / 2;
      for (double u : steps(s.radius, r)) {
        for (double v : steps(s.radius, r)) {
          if (std::hypot(u, v) <= s.radius - r + 1e-12) add(Eigen::Vector3d(u, v, 0), r);
        }
      }
    }
  }
  return out;
}

/// Signed distance from point p (in the shape's parent frame) to a box/cylinder/sphere.
inline double PointDistance(const PlacedShape& ps, const Eigen::Vector3d& p_parent) {
  const Eigen::Vector3d p = ps.X_parent_shape.inverse() * p_parent;
  const Shape& s = ps.shape;
  if (s.type == ShapeType::kSphere) return p.norm() - s.radius;
  if (s.type == ShapeType::kBox) {
    const Eigen::Vector3d q = p.cwiseAbs() - 0.5 * s.size;
    return q.cwiseMax(0.0).norm() + std::min(q.maxCoeff(), 0.0);
  }
  if (s.type == ShapeType::kCylinder) {
    const Eigen::Vector2d d(std::hypot(p.x(), p.y()) - s.radius, std::abs(p.z()) - s.length / 2);
    return d.cwiseMax(0.0).norm() + std::min(d.maxCoeff(), 0.0);
  }
  return 1e9;
}

struct Collision {
  std::string a, b;
  double depth = 0.0;
};

class CollisionChecker {
 public:
  explicit CollisionChecker(const RobotModel& robot) : robot_(robot) {
    // Body of each link: the root of its fixed-joint cluster.
    for (const Link& l : robot.links()) body_[l.name] = l.name;
    for (const Joint& j : robot.joints()) {
      if (j.type == JointType::kFixed) body_[j.child_link] = body_[j.parent_link];
    }
    for (const Joint& j : robot.joints()) {
      if (j.type != JointType::kFixed) {
        adjacent_.insert({body_[j.parent_link], body_[j.child_link]});
        adjacent_.insert({body_[j.child_link], body_[j.parent_link]});
      }
    }
    for (const Link& l : robot.links()) {
      for (const PlacedShape& ps : l.collision) {
        for (const Ball& b : InscribedBalls(ps)) balls_[l.name].push_back(b);
      }
    }
  }

  /// Collisions of the robot at X_W_base, q with itself and with the cell's solids (the solids
  /// in `ignore` are skipped). Penetrations below `tolerance` are ignored.
  std::vector<Collision> Check(const Eigen::VectorXd& q, const Eigen::Isometry3d& X_W_base,
                               const CellDescription* cell,
                               const std::set<std::string>& ignore = {},
                               double tolerance = 1e-4) const {
    std::vector<Collision> out;
    const std::map<std::string, Eigen::Isometry3d> poses = robot_.LinkPoses(q);
    std::map<std::string, std::vector<Ball>> world;
    for (const auto& [link, balls] : balls_) {
      for (const Ball& b : balls) world[link].push_back({X_W_base * (poses.at(link) * b.p), b.r});
    }
    for (auto a = world.begin(); a != world.end(); ++a) {
      for (auto b = std::next(a); b != world.end(); ++b) {
        const std::string &ba = body_.at(a->first), &bb = body_.at(b->first);
        if (ba == bb || adjacent_.count({ba, bb})) continue;
        double depth = 0;
        for (const Ball& x : a->second) {
          for (const Ball& y : b->second) depth = std::max(depth, x.r + y.r - (x.p - y.p).norm());
        }
        if (depth > tolerance) out.push_back({a->first, b->first, depth});
      }
    }
    if (cell == nullptr) return out;
    for (const Solid& solid : cell->solids) {
      if (ignore.count(solid.name)) continue;
      const Eigen::Isometry3d X_solid_W = solid.X_W_solid.inverse();
      for (const auto& [link, balls] : world) {
        double depth = 0;
        for (const Ball& x : balls) {
          for (const PlacedShape& ps : solid.shapes) {
            depth = std::max(depth, x.r - PointDistance(ps, X_solid_W * x.p));
          }
        }
        if (depth > tolerance) out.push_back({link, solid.name, depth});
      }
    }
    return out;
  }

 private:
  const RobotModel& robot_;
  std::map<std::string, std::string> body_;
  std::set<std::pair<std::string, std::string>> adjacent_;
  std::map<std::string, std::vector<Ball>> balls_;
};

inline std::string Describe(const std::vector<Collision>& c) {
  std::string s;
  for (const Collision& x : c) {
    s += x.a + " vs " + x.b + " (" + std::to_string(x.depth * 1000) + " mm); ";
  }
  return s;
}

}  // namespace cell::model::testing
