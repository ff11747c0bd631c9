#include "sim/core/physics/multibody_builder.h"

#include <algorithm>
#include <utility>

#include "Eigen/Eigenvalues"
#include "absl/status/status.h"
#include "absl/strings/str_cat.h"
#include "services/common/core/status_macros.h"

namespace cell::sim::internal {
namespace {

constexpr double kMinPrincipalInertia = 1e-8;  // kg·m², floor for degenerate (point) masses

// Torsional friction of a finger pad's elastomer patch (MakeCollider), m.
constexpr double kPadSpinningFriction = 0.002;

// One Bullet body: a URDF link and every link fixed to it. U is the frame of its first link.
struct Body {
  std::string name;
  int parent = -1;  // body index; -1 for the base
  const model::Joint* joint = nullptr;
  Eigen::Isometry3d X_Uparent_J = Eigen::Isometry3d::Identity();
  double mass = 0.0;
  Eigen::Vector3d first_moment = Eigen::Vector3d::Zero();               // sum of m * p_U_com
  std::vector<std::pair<const model::Link*, Eigen::Isometry3d>> links;  // with X_U_link
  Eigen::Isometry3d X_U_B = Eigen::Isometry3d::Identity();              // principal COM frame
  Eigen::Vector3d principal_inertia = Eigen::Vector3d::Constant(kMinPrincipalInertia);
};

// Combines the links' inertias about the body's COM and finds its principal frame.
absl::Status ComputeMassProperties(Body& body, bool is_base) {
  if (!(body.mass > 0.0)) {
    if (!is_base) {
      return absl::InvalidArgumentError(
          absl::StrCat("link '", body.name, "' (with the links fixed to it) has mass ", body.mass,
                       " kg; a link moved by a joint needs a positive mass"));
    }
    // The base never moves dynamically: any positive mass will do.
    body.mass = 1.0;
    body.X_U_B = Eigen::Isometry3d::Identity();
    body.principal_inertia = Eigen::Vector3d::Constant(0.1);
    return absl::OkStatus();
  }
  const Eigen::Vector3d com = body.first_moment / body.mass;
  Eigen::Matrix3d inertia = Eigen::Matrix3d::Zero();
  for (const auto& [link, X_U_link] : body.links) {
    if (!(link->mass > 0.0)) continue;
    const Eigen::Matrix3d R = X_U_link.linear();
    const Eigen::Vector3d d = X_U_link * link->p_link_com - com;
    inertia += R * link->inertia_com * R.transpose() +
               link->mass * (d.squaredNorm() * Eigen::Matrix3d::Identity() - d * d.transpose());
  }
  // The drive's rotor inertia (armature), reflected through the gear, adds to the body's inertia
  // about the joint axis (the child link's frame is the joint frame at q = 0).
  if (body.joint != nullptr && body.joint->type != model::JointType::kPrismatic &&
      body.joint->armature > 0.0) {
    const Eigen::Vector3d a = body.joint->axis.normalized();
    inertia += body.joint->armature * a * a.transpose();
  }
  inertia = 0.5 * (inertia + inertia.transpose());
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eigen(inertia);
  if (eigen.info() != Eigen::Success) {
    return absl::InvalidArgumentError(
        absl::StrCat("link '", body.name, "': inertia has no principal axes"));
  }
  Eigen::Matrix3d V = eigen.eigenvectors();
  if (V.determinant() < 0.0) V.col(2) = -V.col(2);
  body.X_U_B = Eigen::Isometry3d::Identity();
  body.X_U_B.linear() = V;
  body.X_U_B.translation() = com;
  body.principal_inertia = eigen.eigenvalues().cwiseMax(kMinPrincipalInertia);
  return absl::OkStatus();
}

btQuaternion ToBtQuaternion(const Eigen::Matrix3d& R) {
  btQuaternion q;
  ToBt(R).getRotation(q);
  return q;
}

// Groups the URDF links into bodies (fixed joints merge a child into its parent's body).
absl::StatusOr<std::vector<Body>> GroupLinks(const model::RobotModel& robot,
                                             std::map<std::string, int>& body_of,
                                             std::map<std::string, Eigen::Isometry3d>& X_U_link) {
  std::vector<Body> bodies(1);
  bodies[0].name = robot.root_link();
  body_of[robot.root_link()] = 0;
  X_U_link[robot.root_link()] = Eigen::Isometry3d::Identity();
  for (const model::Joint& joint : robot.joints()) {
    auto parent = body_of.find(joint.parent_link);
    if (parent == body_of.end()) {
      return absl::InvalidArgumentError(absl::StrCat("joint '", joint.name, "': parent link '",
                                                     joint.parent_link,
                                                     "' is not reached from the root link"));
    }
    if (body_of.count(joint.child_link) != 0) {
      return absl::InvalidArgumentError(absl::StrCat("joint '", joint.name, "': child link '",
                                                     joint.child_link, "' has two parents"));
    }
    const Eigen::Isometry3d X_U_J = X_U_link[joint.parent_link] * joint.X_parent_joint;
    if (joint.type == model::JointType::kFixed) {
      body_of[joint.child_link] = parent->second;
      X_U_link[joint.child_link] = X_U_J;
      continue;
    }
    if (!(joint.axis.norm() > 1e-9)) {
      return absl::InvalidArgumentError(
          absl::StrCat("joint '", joint.name, "': axis must not be zero"));
    }
    Body body;
    body.name = joint.child_link;
    body.parent = parent->second;
    body.joint = &joint;
    body.X_Uparent_J = X_U_J;
    body_of[joint.child_link] = static_cast<int>(bodies.size());
    X_U_link[joint.child_link] = Eigen::Isometry3d::Identity();
    bodies.push_back(std::move(body));
  }
  for (const model::Link& link : robot.links()) {
    auto it = body_of.find(link.name);
    if (it == body_of.end()) {
      return absl::InvalidArgumentError(
          absl::StrCat("link '", link.name, "' is not connected to the root link"));
    }
    Body& body = bodies[it->second];
    const Eigen::Isometry3d& X = X_U_link[link.name];
    body.links.emplace_back(&link, X);
    if (link.mass > 0.0) {
      body.mass += link.mass;
      body.first_moment += link.mass * (X * link.p_link_com);
    }
  }
  return bodies;
}

// The compound of a body's collision shapes (in its Bullet frame) and its tag.
absl::Status MakeCollider(const Body& body, int link_index, RobotBuild& build, ShapeStore& shapes) {
  std::vector<model::PlacedShape> placed;
  auto tag = std::make_unique<BodyTag>();
  tag->name = "link:" + body.name;
  for (const auto& [link, X_U_link] : body.links) {
    for (const model::PlacedShape& shape : link->collision) {
      placed.push_back({shape.shape, X_U_link * shape.X_parent_shape});
      tag->child_names.push_back("link:" + link->name);
      tag->child_friction.push_back(link->material.friction);
    }
  }
  const bool is_base = link_index < 0;
  if (placed.empty() && !is_base) return absl::OkStatus();
  btMultiBody* mb = build.multibody.get();
  auto collider = std::make_unique<RobotLinkCollider>(mb, link_index, build.self_filter.get());
  if (placed.empty()) {
    // The kinematic flag of the base lives on its collider, so the base always has one.
    collider->setCollisionShape(shapes.Adopt(std::make_unique<btSphereShape>(0.01)));
  } else {
    CELL_ASSIGN_OR_RETURN(btCompoundShape * compound,
                          shapes.MakeCompound(placed, body.X_U_B.inverse(), /*is_static=*/false,
                                              absl::StrCat("link '", body.name, "'")));
    collider->setCollisionShape(compound);
  }
  tag->friction = tag->child_friction.empty() ? 0.6 : tag->child_friction.front();
  const bool uniform = std::all_of(tag->child_friction.begin(), tag->child_friction.end(),
                                   [&](double f) { return f == tag->friction; });
  collider->setFriction(tag->friction);
  collider->setRestitution(0.0);
  // Finger pads are elastomer: pressed on a part they flatten into a patch, which holds a
  // torque about the contact normal (the closing axis). Bullet's contact between a pad and a
  // curved surface (the bracket's boss is a cylinder) is a single point, which holds none, and
  // a part gripped on its boss swung in the jaws like a pendulum as soon as the hand tilted.
  // Spinning friction (m: torque limit per newton of grip) stands for the patch: (2/3) μ R for
  // R = 6 mm and the pads' μ ≈ 0.5. The other robot links keep none.
  if (body.name.rfind("finger", 0) == 0) collider->setSpinningFriction(kPadSpinningFriction);
  if (!uniform) {
    collider->setCollisionFlags(collider->getCollisionFlags() |
                                btCollisionObject::CF_CUSTOM_MATERIAL_CALLBACK);
  }
  collider->setUserPointer(tag.get());
  if (is_base) {
    build.base_collides = !placed.empty();
    mb->setBaseCollider(collider.get());
  } else {
    mb->getLink(link_index).m_collider = collider.get();
  }
  build.colliders.push_back(std::move(collider));
  build.tags.push_back(std::move(tag));
  return absl::OkStatus();
}

}  // namespace

absl::StatusOr<RobotBuild> BuildRobot(const model::RobotModel& robot, ShapeStore& shapes) {
  std::map<std::string, int> body_of;
  std::map<std::string, Eigen::Isometry3d> X_U_link;
  CELL_ASSIGN_OR_RETURN(std::vector<Body> bodies, GroupLinks(robot, body_of, X_U_link));
  for (size_t k = 0; k < bodies.size(); ++k) {
    CELL_RETURN_IF_ERROR(ComputeMassProperties(bodies[k], k == 0));
  }

  RobotBuild build;
  const int num_links = static_cast<int>(bodies.size()) - 1;
  build.multibody =
      std::make_unique<btMultiBody>(num_links, bodies[0].mass, ToBt(bodies[0].principal_inertia),
                                    /*fixedBase=*/true, /*canSleep=*/false);
  btMultiBody* mb = build.multibody.get();
  for (int k = 1; k <= num_links; ++k) {
    const Body& body = bodies[k];
    const Body& parent = bodies[body.parent];
    const Eigen::Isometry3d X_Bp_J = parent.X_U_B.inverse() * body.X_Uparent_J;
    const Eigen::Matrix3d V = body.X_U_B.linear();  // R_U_B of the child
    const btQuaternion rot_parent_to_this = ToBtQuaternion((X_Bp_J.linear() * V).transpose());
    const btVector3 axis = ToBt(Eigen::Vector3d(V.transpose() * body.joint->axis.normalized()));
    const btVector3 parent_com_to_pivot = ToBt(Eigen::Vector3d(X_Bp_J.translation()));
    const btVector3 pivot_to_com = ToBt(Eigen::Vector3d(V.transpose() * body.X_U_B.translation()));
    const btVector3 inertia = ToBt(body.principal_inertia);
    if (body.joint->type == model::JointType::kPrismatic) {
      mb->setupPrismatic(k - 1, body.mass, inertia, body.parent - 1, rot_parent_to_this, axis,
                         parent_com_to_pivot, pivot_to_com, /*disableParentCollision=*/true);
    } else {
      mb->setupRevolute(k - 1, body.mass, inertia, body.parent - 1, rot_parent_to_this, axis,
                        parent_com_to_pivot, pivot_to_com, /*disableParentCollision=*/true);
    }
  }
  mb->finalizeMultiDof();
  // Joint damping and friction belong to the caller's controller (they change with
  // temperature), so Bullet's own velocity damping is off.
  mb->setLinearDamping(0.0);
  mb->setAngularDamping(0.0);
  mb->setUseGyroTerm(true);
  mb->setHasSelfCollision(true);

  // Self-collision: adjacent bodies never collide (their shapes meet at the joint).
  build.self_filter = std::make_unique<SelfCollisionFilter>(num_links + 1);
  for (int k = 1; k <= num_links; ++k) build.self_filter->Disable(k - 1, bodies[k].parent - 1);
  // Nor do a body and its grandparent: in a shoulder or wrist with three axes meeting in one
  // point, the short middle link leaves the outer two overlapping over much of the range.
  for (int k = 1; k <= num_links; ++k) {
    const int parent = bodies[k].parent;
    if (parent >= 1) build.self_filter->Disable(k - 1, bodies[parent].parent - 1);
  }

  for (int k = 0; k <= num_links; ++k) {
    CELL_RETURN_IF_ERROR(MakeCollider(bodies[k], k - 1, build, shapes));
  }
  mb->setBaseDynamicType(btCollisionObject::CF_KINEMATIC_OBJECT);

  for (const auto& [name, body] : body_of) {
    build.frames[name] = RobotFrame{body - 1, bodies[body].X_U_B.inverse() * X_U_link[name]};
  }
  build.X_Bbase_root = bodies[0].X_U_B.inverse();

  for (const std::string& name : robot.actuated_joints()) {
    const model::Joint* joint = robot.FindJoint(name);
    if (joint == nullptr || joint->type == model::JointType::kFixed) {
      return absl::InvalidArgumentError(
          absl::StrCat("actuated joint '", name, "' is missing or fixed in the robot model"));
    }
    ActuatedJoint actuated;
    actuated.name = name;
    actuated.link = body_of.at(joint->child_link) - 1;
    actuated.effort = joint->limits.effort;
    actuated.limited = joint->type != model::JointType::kContinuous;
    actuated.lower = joint->limits.lower;
    actuated.upper = joint->limits.upper;
    if (actuated.limited && !(actuated.lower <= actuated.upper)) {
      return absl::InvalidArgumentError(absl::StrCat("joint '", name, "': lower limit ",
                                                     actuated.lower, " above upper limit ",
                                                     actuated.upper));
    }
    build.actuated.push_back(actuated);
  }
  for (const model::Joint& joint : robot.joints()) {
    if (!joint.mimic.has_value() || joint.type == model::JointType::kFixed) continue;
    auto master = std::find_if(build.actuated.begin(), build.actuated.end(),
                               [&](const ActuatedJoint& a) { return a.name == *joint.mimic; });
    if (master == build.actuated.end()) {
      return absl::InvalidArgumentError(absl::StrCat(
          "joint '", joint.name, "' mimics '", *joint.mimic, "', which is not an actuated joint"));
    }
    build.mimics.push_back(MimicJoint{body_of.at(joint.child_link) - 1,
                                      static_cast<int>(master - build.actuated.begin())});
  }
  return build;
}

}  // namespace cell::sim::internal
