// LoadMoveItScene and LoadMoveItRequest: MoveIt planning-scene and motion-plan-request YAML (as
// MotionBenchMaker writes them) to SceneGeometry and MoveItRequest.
#include <cmath>
#include <map>
#include <set>

#include "absl/status/status.h"
#include "absl/strings/ascii.h"
#include "absl/strings/str_cat.h"
#include "services/common/core/status_macros.h"
#include "services/common/model/yaml_util.h"
#include "services/motion/core/scene_sources.h"
#include "yaml-cpp/yaml.h"

namespace cell::motion {
namespace {

using model::Child;
using model::Index;
using model::YamlError;

bool NonEmptySequence(const YAML::Node& n) { return n && n.IsSequence() && n.size() > 0; }

// node[key] for a map that has the key, else an undefined node (never yaml-cpp's invalid
// "zombie" nodes, which throw when indexed again).
YAML::Node Sub(const YAML::Node& node, const char* key) {
  if (!node.IsDefined() || !node.IsMap() || !node[key])
    return YAML::Node(YAML::NodeType::Undefined);
  return node[key];
}

// [x, y, z] or {x, y, z}.
absl::StatusOr<Eigen::Vector3d> ReadPoint(const YAML::Node& node, const std::string& path) {
  if (node.IsSequence()) return model::ReadVector3(node, path);
  if (!node.IsMap()) return YamlError(node, path, "expected [x, y, z] or {x, y, z}");
  Eigen::Vector3d v;
  const char* keys[] = {"x", "y", "z"};
  for (int i = 0; i < 3; ++i) {
    CELL_ASSIGN_OR_RETURN(YAML::Node c, model::Required(node, path, keys[i]));
    CELL_ASSIGN_OR_RETURN(v[i], model::ReadDouble(c, Child(path, keys[i])));
  }
  return v;
}

// [x, y, z, w] or {x, y, z, w}, normalized.
absl::StatusOr<Eigen::Quaterniond> ReadQuaternion(const YAML::Node& node, const std::string& path) {
  Eigen::Vector4d xyzw;
  if (node.IsSequence()) {
    if (node.size() != 4) {
      return YamlError(node, path,
                       absl::StrCat("expected 4 numbers [x, y, z, w], got ", node.size()));
    }
    for (int i = 0; i < 4; ++i) {
      CELL_ASSIGN_OR_RETURN(xyzw[i], model::ReadDouble(node[i], Index(path, i)));
    }
  } else if (node.IsMap()) {
    const char* keys[] = {"x", "y", "z", "w"};
    for (int i = 0; i < 4; ++i) {
      CELL_ASSIGN_OR_RETURN(YAML::Node c, model::Required(node, path, keys[i]));
      CELL_ASSIGN_OR_RETURN(xyzw[i], model::ReadDouble(c, Child(path, keys[i])));
    }
  } else {
    return YamlError(node, path, "expected [x, y, z, w] or {x, y, z, w}");
  }
  if (!(xyzw.norm() > 1e-6)) return YamlError(node, path, "quaternion has zero length");
  xyzw.normalize();
  return Eigen::Quaterniond(xyzw[3], xyzw[0], xyzw[1], xyzw[2]);
}

// A geometry_msgs/Pose {position, orientation} or Transform {translation, rotation}; a missing
// part is zero / identity.
absl::StatusOr<Eigen::Isometry3d> ReadRigid(const YAML::Node& node, const std::string& path,
                                            const char* position, const char* orientation) {
  if (!node.IsMap()) return YamlError(node, path, "expected a map");
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  if (Sub(node, position)) {
    CELL_ASSIGN_OR_RETURN(Eigen::Vector3d p, ReadPoint(Sub(node, position), Child(path, position)));
    X.translation() = p;
  }
  if (Sub(node, orientation)) {
    CELL_ASSIGN_OR_RETURN(Eigen::Quaterniond q,
                          ReadQuaternion(Sub(node, orientation), Child(path, orientation)));
    X.linear() = q.toRotationMatrix();
  }
  return X;
}

absl::StatusOr<model::Shape> ReadPrimitive(const YAML::Node& node, const std::string& path) {
  CELL_ASSIGN_OR_RETURN(YAML::Node type_node, model::Required(node, path, "type"));
  CELL_ASSIGN_OR_RETURN(std::string type, model::ReadString(type_node, Child(path, "type")));
  type = absl::AsciiStrToLower(type);
  // shape_msgs/SolidPrimitive numbers: BOX 1, SPHERE 2, CYLINDER 3, CONE 4.
  const std::map<std::string, std::string> numbers = {
      {"1", "box"}, {"2", "sphere"}, {"3", "cylinder"}, {"4", "cone"}};
  if (numbers.contains(type)) type = numbers.at(type);
  CELL_ASSIGN_OR_RETURN(YAML::Node dims, model::Required(node, path, "dimensions"));
  const std::string dpath = Child(path, "dimensions");
  const size_t want = type == "box" ? 3 : type == "sphere" ? 1 : 2;
  if (type != "box" && type != "sphere" && type != "cylinder" && type != "cone") {
    return YamlError(
        type_node, Child(path, "type"),
        absl::StrCat("unsupported primitive type '", type, "' (box, sphere, cylinder, cone)"));
  }
  if (!dims.IsSequence() || dims.size() != want) {
    const char* form = type == "box"      ? "[x, y, z]"
                       : type == "sphere" ? "[radius]"
                                          : "[height, radius]";
    return YamlError(dims, dpath,
                     absl::StrCat(type, " needs ", form, ", got ",
                                  dims.IsSequence() ? absl::StrCat(dims.size(), " values")
                                                    : std::string("no sequence")));
  }
  std::vector<double> d(want);
  for (size_t i = 0; i < want; ++i) {
    CELL_ASSIGN_OR_RETURN(d[i], model::ReadPositive(dims[i], Index(dpath, i)));
  }
  model::Shape s;
  if (type == "box") {
    s.type = model::ShapeType::kBox;
    s.size = Eigen::Vector3d(d[0], d[1], d[2]);
  } else if (type == "sphere") {
    s.type = model::ShapeType::kSphere;
    s.radius = d[0];
  } else {
    // MoveIt: [height, radius]; a cone (apex up, base down) lies inside its cylinder.
    s.type = model::ShapeType::kCylinder;
    s.length = d[0];
    s.radius = d[1];
  }
  return s;
}

absl::StatusOr<SceneGeometry> LoadScene(const std::string& yaml_text,
                                        const std::string& base_link) {
  YAML::Node root;
  try {
    root = YAML::Load(yaml_text);
  } catch (const YAML::Exception& e) {
    return absl::InvalidArgumentError(absl::StrCat("MoveIt scene: malformed YAML: ", e.what()));
  }
  if (!root.IsMap()) return YamlError(root, "(scene)", "expected a map");
  SceneGeometry scene;

  // Robot pose in the planning frame (the virtual joint), and the fixed frames.
  Eigen::Isometry3d X_plan_base = Eigen::Isometry3d::Identity();
  if (const YAML::Node t =
          Sub(Sub(Sub(root, "robot_state"), "multi_dof_joint_state"), "transforms");
      NonEmptySequence(t)) {
    CELL_ASSIGN_OR_RETURN(X_plan_base,
                          ReadRigid(t[0], "robot_state.multi_dof_joint_state.transforms[0]",
                                    "translation", "rotation"));
  }
  std::map<std::string, Eigen::Isometry3d> frames = {{"", Eigen::Isometry3d::Identity()},
                                                     {"world", Eigen::Isometry3d::Identity()},
                                                     {"/world", Eigen::Isometry3d::Identity()}};
  if (!base_link.empty()) frames[base_link] = X_plan_base;
  if (const YAML::Node fixed = Sub(root, "fixed_frame_transforms"); fixed) {
    if (!fixed.IsSequence())
      return YamlError(fixed, "fixed_frame_transforms", "expected a sequence");
    for (size_t i = 0; i < fixed.size(); ++i) {
      const std::string path = Index("fixed_frame_transforms", i);
      CELL_ASSIGN_OR_RETURN(YAML::Node child, model::Required(fixed[i], path, "child_frame_id"));
      CELL_ASSIGN_OR_RETURN(std::string name,
                            model::ReadString(child, Child(path, "child_frame_id")));
      CELL_ASSIGN_OR_RETURN(YAML::Node tf, model::Required(fixed[i], path, "transform"));
      CELL_ASSIGN_OR_RETURN(Eigen::Isometry3d X,
                            ReadRigid(tf, Child(path, "transform"), "translation", "rotation"));
      frames[name] = X;
    }
  }
  const Eigen::Isometry3d X_base_plan = X_plan_base.inverse();

  // Collision objects.
  const YAML::Node world = Sub(root, "world");
  if (world && NonEmptySequence(Sub(Sub(Sub(world, "octomap"), "octomap"), "data"))) {
    return YamlError(Sub(world, "octomap"), "world.octomap", "octomaps are not supported");
  }
  const YAML::Node objects = Sub(world, "collision_objects");
  if (objects && !objects.IsSequence()) {
    return YamlError(objects, "world.collision_objects", "expected a sequence");
  }
  std::set<std::string> ids;
  for (size_t i = 0; objects && i < objects.size(); ++i) {
    const YAML::Node o = objects[i];
    const std::string path = Index("world.collision_objects", i);
    if (!o.IsMap()) return YamlError(o, path, "expected a map");
    CELL_ASSIGN_OR_RETURN(YAML::Node id_node, model::Required(o, path, "id"));
    Obstacle ob;
    CELL_ASSIGN_OR_RETURN(ob.name, model::ReadString(id_node, Child(path, "id")));
    if (ob.name.empty() || !ids.insert(ob.name).second) {
      return YamlError(id_node, Child(path, "id"),
                       absl::StrCat("id '", ob.name, "' is empty or used twice"));
    }
    if (const YAML::Node op = Sub(o, "operation"); op) {
      const std::string v = op.IsScalar() ? absl::AsciiStrToLower(op.Scalar()) : "";
      if (v != "0" && v != "add") {
        return YamlError(op, Child(path, "operation"),
                         absl::StrCat("only ADD (0) is supported, got '", v, "'"));
      }
    }
    for (const char* unsupported : {"meshes", "planes"}) {
      if (NonEmptySequence(Sub(o, unsupported))) {
        return YamlError(Sub(o, unsupported), Child(path, unsupported),
                         "not supported (primitives only)");
      }
    }
    std::string frame;
    const YAML::Node frame_node = Sub(Sub(o, "header"), "frame_id");
    if (frame_node) {
      CELL_ASSIGN_OR_RETURN(frame, model::ReadString(frame_node, Child(path, "header.frame_id")));
    }
    if (!frames.contains(frame)) {
      return YamlError(frame_node, Child(path, "header.frame_id"),
                       absl::StrCat("unknown frame '", frame,
                                    "' (world, a fixed frame or the robot's base link)"));
    }
    Eigen::Isometry3d X_frame_object = Eigen::Isometry3d::Identity();
    if (Sub(o, "pose")) {
      CELL_ASSIGN_OR_RETURN(X_frame_object, ReadRigid(Sub(o, "pose"), Child(path, "pose"),
                                                      "position", "orientation"));
    }
    ob.X_base_obstacle = X_base_plan * frames.at(frame) * X_frame_object;
    CELL_ASSIGN_OR_RETURN(YAML::Node prims, model::Required(o, path, "primitives"));
    const YAML::Node poses = Sub(o, "primitive_poses");
    if (!NonEmptySequence(prims) || !poses || !poses.IsSequence() || poses.size() != prims.size()) {
      return YamlError(prims, Child(path, "primitives"),
                       absl::StrCat("expected a non-empty sequence with one primitive_poses entry "
                                    "each, got ",
                                    prims.IsSequence() ? prims.size() : 0, " primitives and ",
                                    poses && poses.IsSequence() ? poses.size() : 0, " poses"));
    }
    for (size_t k = 0; k < prims.size(); ++k) {
      model::PlacedShape ps;
      CELL_ASSIGN_OR_RETURN(ps.shape, ReadPrimitive(prims[k], Index(Child(path, "primitives"), k)));
      CELL_ASSIGN_OR_RETURN(
          ps.X_parent_shape,
          ReadRigid(poses[k], Index(Child(path, "primitive_poses"), k), "position", "orientation"));
      ob.shapes.push_back(std::move(ps));
    }
    scene.obstacles.push_back(std::move(ob));
  }

  // Allowed collision matrix: a true entry allows the pair; a true default allows a name
  // against everything.
  if (const YAML::Node acm = Sub(root, "allowed_collision_matrix"); acm) {
    const std::string path = "allowed_collision_matrix";
    std::vector<std::string> names;
    if (const YAML::Node n = Sub(acm, "entry_names"); n) {
      if (!n.IsSequence()) return YamlError(n, Child(path, "entry_names"), "expected a sequence");
      for (size_t i = 0; i < n.size(); ++i) {
        CELL_ASSIGN_OR_RETURN(std::string s,
                              model::ReadString(n[i], Index(Child(path, "entry_names"), i)));
        names.push_back(s);
      }
    }
    const YAML::Node values = Sub(acm, "entry_values");
    if (!names.empty() && (!values || !values.IsSequence() || values.size() != names.size())) {
      return YamlError(values, Child(path, "entry_values"),
                       absl::StrCat("expected ", names.size(), " rows (one per entry name)"));
    }
    std::vector<std::vector<bool>> m(names.size(), std::vector<bool>(names.size(), false));
    for (size_t i = 0; i < names.size(); ++i) {
      const std::string rpath = Index(Child(path, "entry_values"), i);
      const YAML::Node row = values[i].IsMap() ? Sub(values[i], "enabled") : values[i];
      if (!row || !row.IsSequence() || row.size() != names.size()) {
        return YamlError(values[i], rpath, absl::StrCat("expected ", names.size(), " booleans"));
      }
      for (size_t j = 0; j < names.size(); ++j) {
        CELL_ASSIGN_OR_RETURN(bool v, model::ReadBool(row[j], Index(rpath, j)));
        m[i][j] = v;
      }
    }
    for (size_t i = 0; i < names.size(); ++i) {
      for (size_t j = i + 1; j < names.size(); ++j) {
        if (m[i][j] || m[j][i]) scene.allowed.emplace_back(names[i], names[j]);
      }
    }
    const YAML::Node dn = Sub(acm, "default_entry_names"), dv = Sub(acm, "default_entry_values");
    if (NonEmptySequence(dn)) {
      if (!dv || !dv.IsSequence() || dv.size() != dn.size()) {
        return YamlError(dv, Child(path, "default_entry_values"),
                         absl::StrCat("expected ", dn.size(), " booleans"));
      }
      for (size_t i = 0; i < dn.size(); ++i) {
        CELL_ASSIGN_OR_RETURN(
            std::string s, model::ReadString(dn[i], Index(Child(path, "default_entry_names"), i)));
        CELL_ASSIGN_OR_RETURN(
            bool v, model::ReadBool(dv[i], Index(Child(path, "default_entry_values"), i)));
        if (v) scene.allowed.emplace_back(s, "*");
      }
    }
  }
  return scene;
}

absl::StatusOr<MoveItRequest> LoadRequest(const std::string& yaml_text) {
  YAML::Node root;
  try {
    root = YAML::Load(yaml_text);
  } catch (const YAML::Exception& e) {
    return absl::InvalidArgumentError(absl::StrCat("MoveIt request: malformed YAML: ", e.what()));
  }
  if (!root.IsMap()) return YamlError(root, "(request)", "expected a map");
  MoveItRequest out;
  CELL_ASSIGN_OR_RETURN(YAML::Node group, model::Required(root, "", "group_name"));
  CELL_ASSIGN_OR_RETURN(out.group, model::ReadString(group, "group_name"));
  if (Sub(root, "allowed_planning_time")) {
    CELL_ASSIGN_OR_RETURN(
        out.allowed_planning_time,
        model::ReadDouble(Sub(root, "allowed_planning_time"), "allowed_planning_time"));
  }
  // Start state.
  if (const YAML::Node js = Sub(Sub(root, "start_state"), "joint_state"); js) {
    const std::string path = "start_state.joint_state";
    const YAML::Node names = Sub(js, "name"), positions = Sub(js, "position");
    if (!names.IsSequence() || !positions.IsSequence() || names.size() != positions.size()) {
      return YamlError(js, path,
                       absl::StrCat("name and position must be sequences of equal length, got ",
                                    names.IsSequence() ? names.size() : 0, " names and ",
                                    positions.IsSequence() ? positions.size() : 0, " positions"));
    }
    for (size_t i = 0; i < names.size(); ++i) {
      CELL_ASSIGN_OR_RETURN(std::string name,
                            model::ReadString(names[i], Index(Child(path, "name"), i)));
      CELL_ASSIGN_OR_RETURN(double q,
                            model::ReadDouble(positions[i], Index(Child(path, "position"), i)));
      out.start[name] = q;
    }
  }
  // Goal: joint constraints of the first goal.
  CELL_ASSIGN_OR_RETURN(YAML::Node goals, model::Required(root, "", "goal_constraints"));
  if (!goals.IsSequence() || goals.size() == 0) {
    return YamlError(goals, "goal_constraints", "expected a non-empty sequence");
  }
  const std::string gpath = "goal_constraints[0]";
  for (const char* unsupported :
       {"position_constraints", "orientation_constraints", "visibility_constraints"}) {
    const YAML::Node c = Sub(goals[0], unsupported);
    if (c && c.IsSequence() && c.size() > 0) {
      return YamlError(c, Child(gpath, unsupported), "only joint goals are supported");
    }
  }
  CELL_ASSIGN_OR_RETURN(YAML::Node joints, model::Required(goals[0], gpath, "joint_constraints"));
  const std::string jpath = Child(gpath, "joint_constraints");
  if (!joints.IsSequence() || joints.size() == 0) {
    return YamlError(joints, jpath, "expected a non-empty sequence");
  }
  for (size_t i = 0; i < joints.size(); ++i) {
    const std::string p = Index(jpath, i);
    CELL_ASSIGN_OR_RETURN(YAML::Node n, model::Required(joints[i], p, "joint_name"));
    CELL_ASSIGN_OR_RETURN(std::string name, model::ReadString(n, Child(p, "joint_name")));
    CELL_ASSIGN_OR_RETURN(YAML::Node v, model::Required(joints[i], p, "position"));
    CELL_ASSIGN_OR_RETURN(double q, model::ReadDouble(v, Child(p, "position")));
    if (out.goal.contains(name))
      return YamlError(n, Child(p, "joint_name"), absl::StrCat("joint '", name, "' given twice"));
    out.goal[name] = q;
  }
  return out;
}

}  // namespace

absl::StatusOr<SceneGeometry> LoadMoveItScene(const std::string& yaml_text,
                                              const std::string& base_link) {
  try {
    return LoadScene(yaml_text, base_link);
  } catch (const YAML::Exception& e) {
    return absl::InvalidArgumentError(
        absl::StrCat("MoveIt scene: unexpected YAML structure: ", e.what()));
  }
}

absl::StatusOr<MoveItRequest> LoadMoveItRequest(const std::string& yaml_text) {
  try {
    return LoadRequest(yaml_text);
  } catch (const YAML::Exception& e) {
    return absl::InvalidArgumentError(
        absl::StrCat("MoveIt request: unexpected YAML structure: ", e.what()));
  }
}

}  // namespace cell::motion
