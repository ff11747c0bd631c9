// The gripper model: validation, reading it from the URDF, placing its shapes (gripper.h).
#include "services/grasp/core/gripper.h"

#include <cmath>

#include "absl/strings/str_cat.h"
#include "services/common/core/status_macros.h"

namespace cell::grasp {
namespace {

bool FinitePose(const Eigen::Isometry3d& X) { return X.matrix().allFinite(); }

absl::Status ValidateShapes(const std::vector<model::PlacedShape>& shapes,
                            const std::string& field) {
  if (shapes.empty()) return absl::InvalidArgumentError(absl::StrCat(field, ": no shape"));
  for (size_t i = 0; i < shapes.size(); ++i) {
    const model::PlacedShape& s = shapes[i];
    const std::string f = absl::StrCat(field, "[", i, "]");
    if (!FinitePose(s.X_parent_shape)) {
      return absl::InvalidArgumentError(absl::StrCat(f, ".pose: not finite"));
    }
    switch (s.shape.type) {
      case model::ShapeType::kBox:
        if (!(s.shape.size.minCoeff() > 0) || !s.shape.size.allFinite()) {
          return absl::InvalidArgumentError(absl::StrCat(f, ".box.size: (", s.shape.size.x(), ", ",
                                                         s.shape.size.y(), ", ", s.shape.size.z(),
                                                         ") must be positive"));
        }
        break;
      case model::ShapeType::kCylinder:
        if (!(s.shape.radius > 0) || !(s.shape.length > 0) || !std::isfinite(s.shape.radius) ||
            !std::isfinite(s.shape.length)) {
          return absl::InvalidArgumentError(absl::StrCat(f, ".cylinder: radius ", s.shape.radius,
                                                         " and length ", s.shape.length,
                                                         " must be positive"));
        }
        break;
      case model::ShapeType::kSphere:
        if (!(s.shape.radius > 0) || !std::isfinite(s.shape.radius)) {
          return absl::InvalidArgumentError(
              absl::StrCat(f, ".sphere.radius: ", s.shape.radius, " must be positive"));
        }
        break;
      case model::ShapeType::kMesh:
        return absl::InvalidArgumentError(
            absl::StrCat(f, ": meshes are not supported for gripper shapes (use primitives)"));
    }
  }
  return absl::OkStatus();
}

Eigen::Isometry3d Mirror(const Eigen::Isometry3d& X) {
  const Eigen::Matrix3d M = Eigen::Vector3d(1, -1, 1).asDiagonal();
  Eigen::Isometry3d out = Eigen::Isometry3d::Identity();
  out.linear() = M * X.linear() * M;
  out.translation() = M * X.translation();
  return out;
}

}  // namespace

absl::Status ValidateGripper(const Gripper& g, const std::string& field) {
  auto bad = [&](const std::string& key, auto value, const std::string& why) {
    return absl::InvalidArgumentError(absl::StrCat(field, ".", key, ": ", value, " ", why));
  };
  if (g.name.empty()) return absl::InvalidArgumentError(absl::StrCat(field, ".name: empty"));
  if (!(g.width_min >= 0) || !std::isfinite(g.width_min)) {
    return bad("width_min", g.width_min, "must be >= 0");
  }
  if (!(g.width_max > g.width_min) || !std::isfinite(g.width_max)) {
    return bad("width_max", g.width_max, absl::StrCat("must be > width_min ", g.width_min));
  }
  if (!(g.force_max > 0) || !std::isfinite(g.force_max)) {
    return bad("force_max", g.force_max, "must be > 0");
  }
  if (!(g.speed_max > 0) || !std::isfinite(g.speed_max)) {
    return bad("speed_max", g.speed_max, "must be > 0");
  }
  if (!FinitePose(g.X_flange_tcp)) {
    return absl::InvalidArgumentError(absl::StrCat(field, ".x_flange_tcp: not finite"));
  }
  CELL_RETURN_IF_ERROR(ValidateShapes(g.palm, field + ".palm"));
  CELL_RETURN_IF_ERROR(ValidateShapes(g.finger, field + ".finger"));
  if (!(g.pad_length > 0) || !std::isfinite(g.pad_length)) {
    return bad("pad_length", g.pad_length, "must be > 0");
  }
  if (!(g.pad_width > 0) || !std::isfinite(g.pad_width)) {
    return bad("pad_width", g.pad_width, "must be > 0");
  }
  if (!(g.friction_coefficient >= 0) || !std::isfinite(g.friction_coefficient)) {
    return bad("friction_coefficient", g.friction_coefficient, "must be >= 0");
  }
  if (!std::isfinite(g.pad_center_z)) return bad("pad_center_z", g.pad_center_z, "not finite");
  return absl::OkStatus();
}

absl::StatusOr<Gripper> GripperFromRobot(const model::RobotModel& robot,
                                         const GripperFromRobotOptions& o) {
  const model::Joint* finger = robot.FindJoint(o.finger_joint);
  if (finger == nullptr) {
    return absl::NotFoundError(
        absl::StrCat("gripper: the robot has no joint '", o.finger_joint, "'"));
  }
  if (finger->type != model::JointType::kPrismatic) {
    return absl::InvalidArgumentError(
        absl::StrCat("gripper: joint '", o.finger_joint, "' is not prismatic"));
  }
  const model::Link* finger_link = robot.FindLink(finger->child_link);
  if (finger_link == nullptr || finger_link->collision.empty()) {
    return absl::NotFoundError(
        absl::StrCat("gripper: finger link '", finger->child_link, "' has no collision shape"));
  }
  // Every link pose at q = 0 (the fingers closed): the hand is rigid except for the jaws.
  const Eigen::VectorXd q0 = Eigen::VectorXd::Zero(robot.actuated_joints().size());
  const std::map<std::string, Eigen::Isometry3d> poses = robot.LinkPoses(q0);
  auto pose_of = [&](const std::string& link) -> absl::StatusOr<Eigen::Isometry3d> {
    const auto it = poses.find(link);
    if (it == poses.end()) {
      return absl::NotFoundError(absl::StrCat("gripper: the robot has no link '", link, "'"));
    }
    return it->second;
  };
  CELL_ASSIGN_OR_RETURN(const Eigen::Isometry3d X_B_T, robot.ForwardKinematics(q0, o.tcp_link));
  CELL_ASSIGN_OR_RETURN(const Eigen::Isometry3d X_B_flange, pose_of(o.flange_link));
  CELL_ASSIGN_OR_RETURN(const Eigen::Isometry3d X_B_L0, pose_of(finger->child_link));
  const Eigen::Isometry3d X_T_B = X_B_T.inverse();

  Gripper g;
  g.name = o.name;
  g.width_min = 2.0 * std::max(0.0, finger->limits.lower);
  g.width_max = 2.0 * finger->limits.upper;
  g.force_max = finger->limits.effort;
  g.speed_max = 2.0 * finger->limits.velocity;
  g.friction_coefficient = o.friction_coefficient;
  g.X_flange_tcp = X_B_flange.inverse() * X_B_T;
  for (const std::string& name : o.housing_links) {
    const model::Link* link = robot.FindLink(name);
    if (link == nullptr) {
      return absl::NotFoundError(absl::StrCat("gripper: the robot has no link '", name, "'"));
    }
    CELL_ASSIGN_OR_RETURN(const Eigen::Isometry3d X_B_link, pose_of(name));
    for (const model::PlacedShape& s : link->collision) {
      g.palm.push_back({s.shape, X_T_B * X_B_link * s.X_parent_shape});
    }
  }
  // L: T's orientation, at +width/2 along T's y; at width 0 it is T itself. The URDF's finger
  // frame sits on the contact face but further back along z, so its shapes move into L.
  const Eigen::Isometry3d X_T_L0 = X_T_B * X_B_L0;
  for (const model::PlacedShape& s : finger_link->collision) {
    g.finger.push_back({s.shape, X_T_L0 * s.X_parent_shape});
  }
  // The pad: the finger's first box, its extent along T's z and x.
  const model::PlacedShape& pad = finger_link->collision.front();
  if (pad.shape.type != model::ShapeType::kBox) {
    return absl::InvalidArgumentError(absl::StrCat("gripper: the first collision shape of '",
                                                   finger->child_link,
                                                   "' must be a box (the pad)"));
  }
  const Eigen::Isometry3d X_T_pad = X_T_L0 * pad.X_parent_shape;
  const Eigen::Vector3d extent = (X_T_pad.linear().cwiseAbs() * pad.shape.size);
  g.pad_length = extent.z();
  g.pad_width = extent.x();
  g.pad_center_z = X_T_pad.translation().z();
  CELL_RETURN_IF_ERROR(ValidateGripper(g, "gripper"));
  return g;
}

Eigen::Isometry3d LeftFingerPose(const Gripper& g, double width) {
  (void)g;
  Eigen::Isometry3d X_T_L = Eigen::Isometry3d::Identity();
  X_T_L.translation().y() = 0.5 * width;
  return X_T_L;
}

PlacedGripper PlaceGripper(const Gripper& g, const Eigen::Isometry3d& X_A_T, double width) {
  PlacedGripper out;
  for (const model::PlacedShape& s : g.palm)
    out.palm.push_back({s.shape, X_A_T * s.X_parent_shape});
  const Eigen::Isometry3d X_T_L = LeftFingerPose(g, width);
  for (const model::PlacedShape& s : g.finger) {
    const Eigen::Isometry3d X_T_shape = X_T_L * s.X_parent_shape;
    out.left.push_back({s.shape, X_A_T * X_T_shape});
    out.right.push_back({s.shape, X_A_T * Mirror(X_T_shape)});
  }
  return out;
}

}  // namespace cell::grasp
