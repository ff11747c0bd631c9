#include "services/common/model/robot_model.h"

#include <console_bridge/console.h>
#include <urdf_parser/urdf_parser.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>
#include <mutex>
#include <sstream>

#include "Eigen/Eigenvalues"
#include "absl/strings/match.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_join.h"
#include "services/common/core/status_macros.h"
#include "services/common/model/robot_limits.h"

namespace cell::model {
namespace {

namespace fs = std::filesystem;

// Collects urdfdom's console_bridge errors so they end up in our status message instead of on
// stderr. console_bridge's handler is process-global, hence the mutex.
class CaptureHandler : public console_bridge::OutputHandler {
 public:
  void log(const std::string& text, console_bridge::LogLevel level, const char*, int) override {
    if (level >= console_bridge::CONSOLE_BRIDGE_LOG_ERROR) messages.push_back(text);
  }
  std::vector<std::string> messages;
};
std::mutex& ParserMutex() {
  static std::mutex m;
  return m;
}

Eigen::Isometry3d ToIsometry(const urdf::Pose& p) {
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.translation() << p.position.x, p.position.y, p.position.z;
  X.linear() = Eigen::Quaterniond(p.rotation.w, p.rotation.x, p.rotation.y, p.rotation.z)
                   .normalized()
                   .toRotationMatrix();
  return X;
}

// package://pkg/x resolves to <urdf dir>/pkg/x, or <urdf dir>/x when that does not exist;
// file:///abs stays absolute; a relative path is relative to the URDF's folder.
std::string ResolveMeshPath(const std::string& filename, const fs::path& urdf_dir) {
  std::string rest = filename;
  if (absl::StartsWith(rest, "file://")) return rest.substr(7);
  if (absl::StartsWith(rest, "package://")) {
    rest = rest.substr(10);
    const fs::path direct = urdf_dir / rest;
    std::error_code ec;
    if (fs::exists(direct, ec)) return direct.lexically_normal().string();
    const size_t slash = rest.find('/');
    if (slash != std::string::npos) {
      const fs::path without_package = urdf_dir / rest.substr(slash + 1);
      if (fs::exists(without_package, ec)) return without_package.lexically_normal().string();
    }
    return direct.lexically_normal().string();
  }
  const fs::path p(rest);
  return p.is_absolute() ? rest : (urdf_dir / p).lexically_normal().string();
}

absl::StatusOr<Shape> ToShape(const urdf::GeometrySharedPtr& g, const fs::path& urdf_dir,
                              const std::string& where) {
  if (!g) return absl::InvalidArgumentError(absl::StrCat(where, ": <geometry> missing"));
  Shape s;
  switch (g->type) {
    case urdf::Geometry::BOX: {
      const auto& b = static_cast<const urdf::Box&>(*g);
      s.type = ShapeType::kBox;
      s.size << b.dim.x, b.dim.y, b.dim.z;
      if (!(s.size.minCoeff() > 0)) {
        return absl::InvalidArgumentError(absl::StrCat(where, ": <box size> must be > 0, got ",
                                                       b.dim.x, " ", b.dim.y, " ", b.dim.z));
      }
      break;
    }
    case urdf::Geometry::CYLINDER: {
      const auto& c = static_cast<const urdf::Cylinder&>(*g);
      s.type = ShapeType::kCylinder;
      s.radius = c.radius;
      s.length = c.length;
      if (!(c.radius > 0) || !(c.length > 0)) {
        return absl::InvalidArgumentError(absl::StrCat(
            where, ": <cylinder> radius and length must be > 0, got ", c.radius, ", ", c.length));
      }
      break;
    }
    case urdf::Geometry::SPHERE: {
      const auto& sp = static_cast<const urdf::Sphere&>(*g);
      s.type = ShapeType::kSphere;
      s.radius = sp.radius;
      if (!(sp.radius > 0)) {
        return absl::InvalidArgumentError(
            absl::StrCat(where, ": <sphere radius> must be > 0, got ", sp.radius));
      }
      break;
    }
    case urdf::Geometry::MESH: {
      const auto& m = static_cast<const urdf::Mesh&>(*g);
      s.type = ShapeType::kMesh;
      s.mesh_path = ResolveMeshPath(m.filename, urdf_dir);
      s.mesh_scale << m.scale.x, m.scale.y, m.scale.z;
      if (!(s.mesh_scale.minCoeff() > 0)) {
        return absl::InvalidArgumentError(absl::StrCat(where, ": <mesh scale> must be > 0"));
      }
      break;
    }
  }
  return s;
}

absl::StatusOr<Link> ToLink(const urdf::Link& l, const fs::path& urdf_dir,
                            const std::string& file) {
  Link link;
  link.name = l.name;
  const std::string where = absl::StrCat(file, ": link '", l.name, "'");
  if (l.inertial) {
    const urdf::Inertial& in = *l.inertial;
    if (!(in.mass >= 0) || !std::isfinite(in.mass)) {
      return absl::InvalidArgumentError(
          absl::StrCat(where, ": <mass value> must be >= 0, got ", in.mass));
    }
    const Eigen::Isometry3d X = ToIsometry(in.origin);
    Eigen::Matrix3d I;
    I << in.ixx, in.ixy, in.ixz, in.ixy, in.iyy, in.iyz, in.ixz, in.iyz, in.izz;
    link.mass = in.mass;
    link.p_link_com = X.translation();
    link.inertia_com = X.linear() * I * X.linear().transpose();
    if (in.mass > 0) {
      const Eigen::Vector3d e = Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d>(I).eigenvalues();
      const double tol = 1e-9 * std::max(1e-12, e.cwiseAbs().maxCoeff());
      if (e.minCoeff() <= 0 || e[0] + e[1] < e[2] - tol) {
        return absl::InvalidArgumentError(absl::StrCat(
            where, ": <inertia> is not physical for mass ", in.mass, " (principal moments ", e[0],
            ", ", e[1], ", ", e[2], " must be > 0 and satisfy the triangle inequality)"));
      }
    }
  }
  for (size_t i = 0; i < l.collision_array.size(); ++i) {
    const std::string w = absl::StrCat(where, " <collision> ", i);
    CELL_ASSIGN_OR_RETURN(Shape s, ToShape(l.collision_array[i]->geometry, urdf_dir, w));
    std::error_code ec;
    if (s.type == ShapeType::kMesh && !fs::is_regular_file(s.mesh_path, ec)) {
      return absl::NotFoundError(absl::StrCat(w, ": mesh file '", s.mesh_path, "' not found"));
    }
    link.collision.push_back({s, ToIsometry(l.collision_array[i]->origin)});
  }
  bool have_material = false;
  for (size_t i = 0; i < l.visual_array.size(); ++i) {
    const urdf::Visual& v = *l.visual_array[i];
    CELL_ASSIGN_OR_RETURN(Shape s,
                          ToShape(v.geometry, urdf_dir, absl::StrCat(where, " <visual> ", i)));
    link.visual.push_back({s, ToIsometry(v.origin)});
    if (!have_material && v.material) {
      link.material.name = v.material_name.empty() ? v.material->name : v.material_name;
      link.material.albedo << v.material->color.r, v.material->color.g, v.material->color.b;
      have_material = true;
    }
  }
  return link;
}

absl::StatusOr<Joint> ToJoint(const urdf::Joint& j, const std::string& file) {
  Joint joint;
  joint.name = j.name;
  joint.parent_link = j.parent_link_name;
  joint.child_link = j.child_link_name;
  joint.X_parent_joint = ToIsometry(j.parent_to_joint_origin_transform);
  const std::string where = absl::StrCat(file, ": joint '", j.name, "'");
  switch (j.type) {
    case urdf::Joint::FIXED:
      joint.type = JointType::kFixed;
      break;
    case urdf::Joint::REVOLUTE:
      joint.type = JointType::kRevolute;
      break;
    case urdf::Joint::CONTINUOUS:
      joint.type = JointType::kContinuous;
      break;
    case urdf::Joint::PRISMATIC:
      joint.type = JointType::kPrismatic;
      break;
    default:
      return absl::InvalidArgumentError(
          absl::StrCat(where, ": type must be fixed, revolute, continuous or prismatic"));
  }
  if (joint.type == JointType::kFixed) return joint;

  joint.axis << j.axis.x, j.axis.y, j.axis.z;
  if (!(joint.axis.norm() > 1e-9)) {
    return absl::InvalidArgumentError(absl::StrCat(where, ": <axis xyz> must not be zero"));
  }
  joint.axis.normalize();
  if (!j.limits) {
    return absl::InvalidArgumentError(absl::StrCat(where, ": <limit> missing"));
  }
  joint.limits.velocity = j.limits->velocity;
  joint.limits.effort = j.limits->effort;
  if (joint.type == JointType::kContinuous) {
    joint.limits.lower = -std::numeric_limits<double>::infinity();
    joint.limits.upper = std::numeric_limits<double>::infinity();
  } else {
    joint.limits.lower = j.limits->lower;
    joint.limits.upper = j.limits->upper;
    if (!(joint.limits.lower < joint.limits.upper)) {
      return absl::InvalidArgumentError(absl::StrCat(where, ": <limit lower=", j.limits->lower,
                                                     " upper=", j.limits->upper,
                                                     "> needs lower < upper"));
    }
  }
  if (!(joint.limits.velocity > 0)) {
    return absl::InvalidArgumentError(
        absl::StrCat(where, ": <limit velocity> must be > 0, got ", j.limits->velocity));
  }
  if (!(joint.limits.effort > 0)) {
    return absl::InvalidArgumentError(
        absl::StrCat(where, ": <limit effort> must be > 0, got ", j.limits->effort));
  }
  if (j.dynamics) {
    joint.damping = j.dynamics->damping;
    joint.friction = j.dynamics->friction;
    if (!(joint.damping >= 0) || !(joint.friction >= 0)) {
      return absl::InvalidArgumentError(absl::StrCat(where, ": <dynamics damping=", joint.damping,
                                                     " friction=", joint.friction,
                                                     "> must be >= 0"));
    }
  }
  if (j.mimic) {
    if (j.mimic->multiplier != 1.0 || j.mimic->offset != 0.0) {
      return absl::InvalidArgumentError(absl::StrCat(
          where, ": <mimic multiplier=", j.mimic->multiplier, " offset=", j.mimic->offset,
          "> unsupported: only multiplier 1 and offset 0"));
    }
    joint.mimic = j.mimic->joint_name;
  }
  return joint;
}

}  // namespace

absl::StatusOr<RobotModel> RobotModel::Load(const std::string& urdf_path,
                                            const std::string& limits_path) {
  std::error_code ec;
  if (!fs::is_regular_file(urdf_path, ec)) {
    return absl::NotFoundError(absl::StrCat("URDF file '", urdf_path, "' not found"));
  }
  std::ifstream in(urdf_path);
  std::stringstream text;
  text << in.rdbuf();

  urdf::ModelInterfaceSharedPtr urdf;
  CaptureHandler capture;
  {
    std::lock_guard<std::mutex> lock(ParserMutex());
    console_bridge::OutputHandler* previous = console_bridge::getOutputHandler();
    console_bridge::useOutputHandler(&capture);
    try {
      urdf = urdf::parseURDF(text.str());
    } catch (const std::exception& e) {
      capture.messages.push_back(e.what());
    }
    console_bridge::useOutputHandler(previous);
  }
  if (!urdf) {
    return absl::InvalidArgumentError(absl::StrCat(
        urdf_path, ": malformed URDF: ",
        capture.messages.empty() ? "parse failed" : absl::StrJoin(capture.messages, "; ")));
  }
  const urdf::LinkConstSharedPtr root = urdf->getRoot();
  if (!root) return absl::InvalidArgumentError(absl::StrCat(urdf_path, ": no root link"));

  const fs::path urdf_dir = fs::absolute(fs::path(urdf_path)).parent_path();
  RobotModel model;
  model.name_ = urdf->getName();
  model.root_link_ = root->name;

  // Depth-first from the root, siblings in joint-name order (deterministic); each link's parent
  // joint is listed when the link is, so joints are in tree order.
  std::vector<urdf::LinkConstSharedPtr> stack = {root};
  while (!stack.empty()) {
    const urdf::LinkConstSharedPtr l = stack.back();
    stack.pop_back();
    CELL_ASSIGN_OR_RETURN(Link link, ToLink(*l, urdf_dir, urdf_path));
    model.links_.push_back(std::move(link));
    if (l->parent_joint) {
      CELL_ASSIGN_OR_RETURN(Joint joint, ToJoint(*l->parent_joint, urdf_path));
      model.joints_.push_back(std::move(joint));
    }
    std::vector<urdf::LinkSharedPtr> children = l->child_links;
    std::sort(children.begin(), children.end(), [](const auto& a, const auto& b) {
      return a->parent_joint->name < b->parent_joint->name;
    });
    for (auto it = children.rbegin(); it != children.rend(); ++it) stack.push_back(*it);
  }
  for (const Joint& j : model.joints_) {
    if (j.type == JointType::kFixed || j.mimic) continue;
    model.actuated_.push_back(j.name);
  }
  for (Joint& j : model.joints_) {
    if (!j.mimic) continue;
    const Joint* master = model.FindJoint(*j.mimic);
    if (master == nullptr || master->type == JointType::kFixed || master->mimic) {
      return absl::InvalidArgumentError(absl::StrCat(urdf_path, ": joint '", j.name,
                                                     "': <mimic joint='", *j.mimic,
                                                     "'> must name an actuated joint"));
    }
  }
  for (const Joint& j : model.joints_) {
    int idx = -1;
    if (j.type != JointType::kFixed) {
      const std::string& source = j.mimic ? *j.mimic : j.name;
      idx = static_cast<int>(std::find(model.actuated_.begin(), model.actuated_.end(), source) -
                             model.actuated_.begin());
    }
    model.q_index_.push_back(idx);
  }
  for (const Link& link : model.links_) {
    int parent = -1;
    for (size_t i = 0; i < model.joints_.size(); ++i) {
      if (model.joints_[i].child_link == link.name) parent = static_cast<int>(i);
    }
    model.parent_joint_.push_back(parent);
  }

  if (!limits_path.empty()) {
    CELL_ASSIGN_OR_RETURN(internal::LimitsFile limits,
                          internal::ReadLimitsFile(limits_path, model.joints_, model.actuated_));
    for (Joint& j : model.joints_) {
      const std::string& source = j.mimic ? *j.mimic : j.name;
      auto it = limits.acceleration_jerk.find(source);
      if (j.type == JointType::kFixed || it == limits.acceleration_jerk.end()) continue;
      j.limits.acceleration = it->second.first;
      j.limits.jerk = it->second.second;
      if (auto a = limits.armature.find(source); a != limits.armature.end()) j.armature = a->second;
    }
    model.groups_ = std::move(limits.groups);
    model.named_poses_ = std::move(limits.named_poses);
  }
  return model;
}

const Link* RobotModel::FindLink(const std::string& name) const {
  for (const Link& l : links_) {
    if (l.name == name) return &l;
  }
  return nullptr;
}

const Joint* RobotModel::FindJoint(const std::string& name) const {
  for (const Joint& j : joints_) {
    if (j.name == name) return &j;
  }
  return nullptr;
}

namespace {

Eigen::Isometry3d JointMotion(const Joint& j, double q) {
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  switch (j.type) {
    case JointType::kRevolute:
    case JointType::kContinuous:
      X.linear() = Eigen::AngleAxisd(q, j.axis).toRotationMatrix();
      break;
    case JointType::kPrismatic:
      X.translation() = q * j.axis;
      break;
    case JointType::kFixed:
      break;
  }
  return X;
}

}  // namespace

std::map<std::string, Eigen::Isometry3d> RobotModel::LinkPoses(const Eigen::VectorXd& q) const {
  CELL_DEMAND(q.size() == static_cast<int>(actuated_.size()));
  std::map<std::string, Eigen::Isometry3d> poses;
  poses[root_link_] = Eigen::Isometry3d::Identity();
  for (size_t i = 0; i < joints_.size(); ++i) {
    const Joint& j = joints_[i];
    const double qi = q_index_[i] >= 0 ? q[q_index_[i]] : 0.0;
    poses[j.child_link] = poses.at(j.parent_link) * j.X_parent_joint * JointMotion(j, qi);
  }
  return poses;
}

absl::StatusOr<Eigen::Isometry3d> RobotModel::ForwardKinematics(const Eigen::VectorXd& q,
                                                                const std::string& link) const {
  CELL_DEMAND(q.size() == static_cast<int>(actuated_.size()));
  int li = -1;
  for (size_t i = 0; i < links_.size(); ++i) {
    if (links_[i].name == link) li = static_cast<int>(i);
  }
  if (li < 0) {
    return absl::NotFoundError(absl::StrCat("robot '", name_, "' has no link '", link, "'"));
  }
  // Walk up to the root, then compose downwards.
  std::vector<int> chain;
  for (int ji = parent_joint_[li]; ji >= 0;) {
    chain.push_back(ji);
    const std::string& parent = joints_[ji].parent_link;
    int next = -1;
    for (size_t k = 0; k < links_.size(); ++k) {
      if (links_[k].name == parent) next = parent_joint_[k];
    }
    ji = next;
  }
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  for (auto it = chain.rbegin(); it != chain.rend(); ++it) {
    const Joint& j = joints_[*it];
    const double qi = q_index_[*it] >= 0 ? q[q_index_[*it]] : 0.0;
    X = X * j.X_parent_joint * JointMotion(j, qi);
  }
  return X;
}

}  // namespace cell::model
