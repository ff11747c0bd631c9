#pragma once
// Internal: what the world attaches to each Bullet collision object (names for Contacts(),
// per-child friction, the conveyor belt surface), the collision groups, and the friction rule.
// Thread safety: plain data.

#include <string>
#include <vector>

#include "Eigen/Core"
#include "Eigen/Geometry"

namespace cell::sim::internal {

/// The moving surface of the conveyor: parts touching it within the belt rectangle are driven
/// by friction toward `speed` along +x of X_W_belt.
struct BeltSurface {
  Eigen::Isometry3d X_W_belt = Eigen::Isometry3d::Identity();
  double length = 0.0;
  double width = 0.0;
  double speed = 0.0;  ///< m/s
};

/// Set as the user pointer of every collision object the world creates.
struct BodyTag {
  std::string name;                      ///< "link:<name>", "solid:<name>", "part:<id>"
  std::vector<std::string> child_names;  ///< per compound child; empty: `name` for all
  std::vector<double> child_friction;    ///< per compound child; empty: the object's friction
  double friction = 0.6;
  const BeltSurface* belt = nullptr;  ///< set on the conveyor solid only

  const std::string& NameOf(int child) const {
    if (child >= 0 && child < static_cast<int>(child_names.size())) return child_names[child];
    return name;
  }
  double FrictionOf(int child) const {
    if (child >= 0 && child < static_cast<int>(child_friction.size())) {
      return child_friction[child];
    }
    return friction;
  }
};

/// Friction coefficient of a pair of surfaces: 2ab/(a+b), the rule Drake uses (Bullet's
/// default product would make two 0.6 surfaces 0.36).
inline double CombineFriction(double a, double b) {
  return a + b > 0.0 ? 2.0 * a * b / (a + b) : 0.0;
}

// Collision groups and masks (broadphase filtering). Static and kinematic workstation solids
// never test against each other; the robot's kinematic base only against parts and the arm.
inline constexpr int kGroupRobot = 1 << 6;
inline constexpr int kGroupRobotBase = 1 << 7;
inline constexpr int kGroupStatic = 1 << 8;
inline constexpr int kGroupKinematic = 1 << 9;
inline constexpr int kGroupPart = 1 << 10;

inline constexpr int kMaskRobot =
    kGroupRobot | kGroupRobotBase | kGroupStatic | kGroupKinematic | kGroupPart;
inline constexpr int kMaskRobotBase = kGroupRobot | kGroupPart;
inline constexpr int kMaskStatic = kGroupRobot | kGroupPart;
inline constexpr int kMaskKinematic = kGroupRobot | kGroupPart;
inline constexpr int kMaskPart =
    kGroupRobot | kGroupRobotBase | kGroupStatic | kGroupKinematic | kGroupPart;

}  // namespace cell::sim::internal
