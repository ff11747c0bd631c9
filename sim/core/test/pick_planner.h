#pragma once
// Test helper for the scripted pick: collision-free joint-space paths for the arm group from
// the model tests' coarse sphere checker (test_collision.h) and collision-aware IK (test_ik.h),
// with an optional held part (spheres inscribed in its collision primitives). A small seeded
// RRT-connect plus shortcutting; motion planning proper is the motion service's.

#include <algorithm>
#include <cmath>
#include <map>
#include <optional>
#include <random>
#include <set>
#include <string>
#include <vector>

#include "Eigen/Core"
#include "Eigen/Geometry"
#include "services/common/model/test/test_collision.h"
#include "services/common/model/test/test_ik.h"
#include "sim/core/test/sim_test_util.h"

namespace cell::sim::testing {

class PickPlanner {
 public:
  PickPlanner(const model::RobotModel& robot, const model::CellDescription& cell)
      : robot_(robot), cell_(cell), arm_(ArmIndices(robot)) {
    for (int i : arm_) {
      const model::JointLimits& l = robot.FindJoint(robot.actuated_joints()[i])->limits;
      lo_.push_back(l.lower + 0.02);
      hi_.push_back(l.upper - 0.02);
    }
    // As test_collision.h's CollisionChecker, with a clearance against the cell.
    for (const model::Link& l : robot.links()) body_[l.name] = l.name;
    for (const model::Joint& j : robot.joints()) {
      if (j.type == model::JointType::kFixed) body_[j.child_link] = body_[j.parent_link];
    }
    for (const model::Joint& j : robot.joints()) {
      if (j.type != model::JointType::kFixed) {
        adjacent_.insert({body_[j.parent_link], body_[j.child_link]});
        adjacent_.insert({body_[j.child_link], body_[j.parent_link]});
      }
    }
    for (const model::Link& l : robot.links()) {
      if (l.name == "torso" || l.name == "torso_mount" || l.name == "base_link") {
        shapes_[l.name] = l.collision;
      }
      for (const model::PlacedShape& ps : l.collision) {
        for (const model::testing::Ball& b : model::testing::InscribedBalls(ps)) {
          balls_[l.name].push_back(b);
        }
      }
    }
  }

  void set_base(const Eigen::Isometry3d& X_W_base) { X_W_base_ = X_W_base; }
  void SetDoorOpen(bool open) {
    for (model::Solid& s : cell_.solids) {
      if (s.name != cell_.door.solid) continue;
      if (open_ == open) return;
      const Eigen::Vector3d d = cell_.door.open_direction_W * cell_.door.travel;
      s.X_W_solid.pretranslate(open ? d : Eigen::Vector3d(-d));
    }
    open_ = open;
  }
  /// The part held at X_tcp_part (nullopt: nothing held).
  void SetHeld(const model::PartType* part, const Eigen::Isometry3d& X_tcp_part) {
    held_.clear();
    if (part == nullptr) return;
    for (const model::PlacedShape& ps : part->collision) {
      for (const model::testing::Ball& b : model::testing::InscribedBalls(ps)) {
        held_.push_back({X_tcp_part * b.p, b.r});
      }
    }
  }
  /// Solids the held part may touch (the bin while lifting, the fixture while placing).
  void set_part_ignore(std::set<std::string> s) { part_ignore_ = std::move(s); }
  /// Clearance demanded (m).
  void set_margin(double m) { margin_ = m; }
  /// Clearance demanded between the forearm or hand and the body (m).
  void set_self_margin(double m) { self_margin_ = m; }

  std::string Why(const Eigen::VectorXd& q) const {
    std::string out;
    RobotFree(q, &out);
    if (!HeldFree(q)) out += "held part hits the cell; ";
    return out;
  }

  bool Free(const Eigen::VectorXd& q) const { return RobotFree(q, nullptr) && HeldFree(q); }

  bool SegmentFree(const Eigen::VectorXd& a, const Eigen::VectorXd& b) const {
    const double d = (b - a).cwiseAbs().maxCoeff();
    const int n = std::max(1, static_cast<int>(std::ceil(d / 0.02)));
    for (int k = 1; k <= n; ++k) {
      if (!Free(a + (b - a) * (static_cast<double>(k) / n))) return false;
    }
    return true;
  }

  /// Collision-free IK for the tcp at X_W_tcp, seeded by `seed` first.
  std::optional<Eigen::VectorXd> Ik(const Eigen::Isometry3d& X_W_tcp, const Eigen::VectorXd& seed,
                                    int restarts = 150) const {
    model::testing::IkTarget t;
    t.X_base_target = X_W_base_.inverse() * X_W_tcp;
    std::vector<std::string> names;
    for (int i : arm_) names.push_back(robot_.actuated_joints()[i]);
    auto accept = [&](const Eigen::VectorXd& q) {
      for (size_t k = 0; k < arm_.size(); ++k) {
        if (q[arm_[k]] < lo_[k] || q[arm_[k]] > hi_[k]) return false;
      }
      return Free(q);
    };
    auto r = model::testing::SolveIk(robot_, t, names, seed, accept, restarts);
    if (!r) return std::nullopt;
    return r->q;
  }

  /// A collision-free path of configurations from a to b (both included), or nullopt.
  std::optional<std::vector<Eigen::VectorXd>> Plan(const Eigen::VectorXd& a,
                                                   const Eigen::VectorXd& b) const {
    if (!Free(a) || !Free(b)) return std::nullopt;
    if (SegmentFree(a, b)) return std::vector<Eigen::VectorXd>{a, b};
    std::mt19937_64 rng(11);
    struct Node {
      Eigen::VectorXd q;
      int parent;
    };
    std::vector<Node> ta = {{a, -1}}, tb = {{b, -1}};
    bool swapped = false;
    auto nearest = [](const std::vector<Node>& t, const Eigen::VectorXd& q) {
      int best = 0;
      for (size_t i = 1; i < t.size(); ++i) {
        if ((t[i].q - q).squaredNorm() < (t[best].q - q).squaredNorm()) best = static_cast<int>(i);
      }
      return best;
    };
    auto steer = [](const Eigen::VectorXd& from, const Eigen::VectorXd& to) {
      const double d = (to - from).norm();
      return d < 0.3 ? to : Eigen::VectorXd(from + (to - from) * (0.3 / d));
    };
    for (int it = 0; it < 4000; ++it) {
      Eigen::VectorXd r = a;
      for (size_t k = 0; k < arm_.size(); ++k) {
        r[arm_[k]] = std::uniform_real_distribution<double>(lo_[k], hi_[k])(rng);
      }
      const int n = nearest(ta, r);
      const Eigen::VectorXd q = steer(ta[n].q, r);
      if (SegmentFree(ta[n].q, q)) {
        ta.push_back({q, n});
        int c = nearest(tb, q);
        while (true) {
          const Eigen::VectorXd next = steer(tb[c].q, q);
          if (!SegmentFree(tb[c].q, next)) break;
          tb.push_back({next, c});
          c = static_cast<int>(tb.size()) - 1;
          if ((next - q).norm() < 1e-12) {
            std::vector<Eigen::VectorXd> pa, pb;
            for (int i = static_cast<int>(ta.size()) - 1; i >= 0; i = ta[i].parent) {
              pa.push_back(ta[i].q);
            }
            std::reverse(pa.begin(), pa.end());
            for (int i = tb[c].parent; i >= 0; i = tb[i].parent) pb.push_back(tb[i].q);
            pa.insert(pa.end(), pb.begin(), pb.end());
            if (swapped) std::reverse(pa.begin(), pa.end());
            return Shortcut(pa, rng);
          }
        }
      }
      std::swap(ta, tb);
      swapped = !swapped;
    }
    return std::nullopt;
  }

 private:
  bool RobotFree(const Eigen::VectorXd& q, std::string* why) const {
    const std::map<std::string, Eigen::Isometry3d> poses = robot_.LinkPoses(q);
    std::map<std::string, std::vector<model::testing::Ball>> world;
    for (const auto& [link, balls] : balls_) {
      for (const model::testing::Ball& b : balls) {
        world[link].push_back({X_W_base_ * (poses.at(link) * b.p), b.r});
      }
    }
    bool free = true;
    for (auto a = world.begin(); a != world.end(); ++a) {
      for (auto b = std::next(a); b != world.end(); ++b) {
        const std::string &ba = body_.at(a->first), &bb = body_.at(b->first);
        if (ba == bb || adjacent_.count({ba, bb})) continue;
        if (SelfMargin(a->first, b->first) > 0) {
          // The body's boxes exactly (their inscribed spheres leave the edges out).
          const bool a_body = shapes_.count(a->first) > 0;
          const std::string& body = a_body ? a->first : b->first;
          const auto& balls = a_body ? b->second : a->second;
          const Eigen::Isometry3d X_link_W = (X_W_base_ * poses.at(body)).inverse();
          bool hit = false;
          for (const auto& x : balls) {
            for (const model::PlacedShape& ps : shapes_.at(body)) {
              hit = hit || model::testing::PointDistance(ps, X_link_W * x.p) < x.r + self_margin_;
            }
          }
          if (hit) {
            if (why == nullptr) return false;
            free = false;
            *why += a->first + " vs " + b->first + "; ";
          }
          continue;
        }
        for (const auto& x : a->second) {
          for (const auto& y : b->second) {
            if (x.r + y.r + SelfMargin(a->first, b->first) > (x.p - y.p).norm()) {
              if (why == nullptr) return false;
              free = false;
              *why += a->first + " vs " + b->first + "; ";
              goto next_pair;
            }
          }
        }
      next_pair:;
      }
    }
    for (const model::Solid& solid : cell_.solids) {
      const Eigen::Isometry3d X_solid_W = solid.X_W_solid.inverse();
      for (const auto& [link, balls] : world) {
        if (link == "base_link" && solid.category == "floor") continue;  // it stands on it
        for (const auto& x : balls) {
          bool hit = false;
          for (const model::PlacedShape& ps : solid.shapes) {
            hit = hit || model::testing::PointDistance(ps, X_solid_W * x.p) < x.r + margin_;
          }
          if (hit) {
            if (why == nullptr) return false;
            free = false;
            *why += link + " vs " + solid.name + "; ";
            break;
          }
        }
      }
    }
    return free;
  }

  // Between the forearm or hand and the body (the inscribed spheres leave gaps); none between
  // the upper arm links and the shoulder, which sit close by design.
  double SelfMargin(const std::string& a, const std::string& b) const {
    auto body = [](const std::string& l) {
      return l == "torso" || l == "torso_mount" || l == "base_link";
    };
    auto near = [](const std::string& l) {
      return l == "shoulder" || l == "arm_link_1" || l == "arm_link_2";
    };
    if ((body(a) && !near(b) && !body(b)) || (body(b) && !near(a) && !body(a))) {
      return self_margin_;
    }
    return 0.0;
  }

  bool HeldFree(const Eigen::VectorXd& q) const {
    if (held_.empty()) return true;
    const Eigen::Isometry3d X_W_tcp = X_W_base_ * *robot_.ForwardKinematics(q, "tcp");
    for (const model::Solid& s : cell_.solids) {
      if (part_ignore_.count(s.name)) continue;
      const Eigen::Isometry3d X_solid_W = s.X_W_solid.inverse();
      for (const model::testing::Ball& b : held_) {
        const Eigen::Vector3d p = X_solid_W * (X_W_tcp * b.p);
        for (const model::PlacedShape& ps : s.shapes) {
          if (model::testing::PointDistance(ps, p) < b.r + margin_) return false;
        }
      }
    }
    return true;
  }

  std::vector<Eigen::VectorXd> Shortcut(std::vector<Eigen::VectorXd> p,
                                        std::mt19937_64& rng) const {
    for (int it = 0; it < 150 && p.size() > 2; ++it) {
      std::uniform_int_distribution<size_t> pick(0, p.size() - 1);
      size_t i = pick(rng), j = pick(rng);
      if (i > j) std::swap(i, j);
      if (j < i + 2) continue;
      if (SegmentFree(p[i], p[j]))
        p.erase(p.begin() + static_cast<long>(i) + 1, p.begin() + static_cast<long>(j));
    }
    return p;
  }

  const model::RobotModel& robot_;
  std::map<std::string, std::string> body_;
  std::set<std::pair<std::string, std::string>> adjacent_;
  std::map<std::string, std::vector<model::testing::Ball>> balls_;
  std::map<std::string, std::vector<model::PlacedShape>> shapes_;  ///< of the body links
  double self_margin_ = 0.015;  // m, between links (the inscribed spheres leave gaps)
  model::CellDescription cell_;
  std::vector<int> arm_;
  std::vector<double> lo_, hi_;
  Eigen::Isometry3d X_W_base_ = Eigen::Isometry3d::Identity();
  bool open_ = false;
  std::vector<model::testing::Ball> held_;
  std::set<std::string> part_ignore_;
  double margin_ = 0.01;
};

/// A rest-to-rest trajectory of the arm group through the configurations `path` (starting at
/// the current state), densified to steps of at most 0.03 rad, timed by a cycloidal profile
/// over the path length at `speed` rad/s (at least `min_seconds`).
inline JointTrajectory PathTrajectory(const model::RobotModel& robot,
                                      const std::vector<Eigen::VectorXd>& path, double speed,
                                      double min_seconds = 1.0) {
  std::vector<Eigen::VectorXd> dense = {path.front()};
  for (size_t i = 1; i < path.size(); ++i) {
    const double d = (path[i] - path[i - 1]).cwiseAbs().maxCoeff();
    const int n = std::max(1, static_cast<int>(std::ceil(d / 0.03)));
    for (int k = 1; k <= n; ++k) {
      dense.push_back(path[i - 1] + (path[i] - path[i - 1]) * (static_cast<double>(k) / n));
    }
  }
  std::vector<double> s = {0.0};
  for (size_t i = 1; i < dense.size(); ++i) {
    s.push_back(s.back() + (dense[i] - dense[i - 1]).norm());
  }
  const double total = std::max(s.back(), 1e-9);
  // Cycloid: 2x the mean speed at the middle, zero at the ends.
  const double seconds = std::max(min_seconds, 2.0 * total / speed);
  const std::vector<int> arm = ArmIndices(robot);
  JointTrajectory t;
  for (int i : arm) t.joint_names.push_back(robot.actuated_joints()[i]);
  for (size_t i = 0; i < dense.size(); ++i) {
    const double u = s[i] / total;
    double lo = 0, hi = 1;  // tau with tau - sin(2 pi tau) / (2 pi) = u
    for (int k = 0; k < 50; ++k) {
      const double m = 0.5 * (lo + hi);
      (m - std::sin(2 * M_PI * m) / (2 * M_PI) < u ? lo : hi) = m;
    }
    TrajectoryPoint p;
    p.time_from_start = i == 0 ? 0.0 : seconds * 0.5 * (lo + hi);
    if (i > 0 && p.time_from_start <= t.points.back().time_from_start + 1e-4) continue;
    for (int j : arm) p.positions.push_back(dense[i][j]);
    if (i == 0 || i + 1 == dense.size()) p.velocities.assign(arm.size(), 0.0);
    t.points.push_back(p);
  }
  if (t.points.size() < 2) {
    TrajectoryPoint p = t.points.front();
    p.time_from_start = min_seconds;
    p.positions.clear();
    for (int j : arm) p.positions.push_back(dense.back()[j]);
    p.velocities.assign(arm.size(), 0.0);
    t.points.push_back(p);
  }
  return t;
}

}  // namespace cell::sim::testing
