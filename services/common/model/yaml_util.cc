#include "services/common/model/yaml_util.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <map>
#include <set>
#include <string>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_join.h"
#include "services/common/core/status_macros.h"

namespace cell::model {
namespace {

std::string LineSuffix(const YAML::Node& node) {
  try {
    const YAML::Mark mark = node.Mark();
    if (mark.is_null() || mark.line < 0) return "";
    return absl::StrCat(" (line ", mark.line + 1, ")");
  } catch (const YAML::Exception&) {
    return "";
  }
}

std::string Describe(const YAML::Node& node) {
  switch (node.Type()) {
    case YAML::NodeType::Undefined:
      return "nothing";
    case YAML::NodeType::Null:
      return "null";
    case YAML::NodeType::Scalar:
      return absl::StrCat("'", node.Scalar(), "'");
    case YAML::NodeType::Sequence:
      return absl::StrCat("a sequence of ", node.size());
    case YAML::NodeType::Map:
      return "a map";
  }
  return "?";
}

}  // namespace

std::string Child(absl::string_view path, absl::string_view key) {
  if (path.empty()) return std::string(key);
  return absl::StrCat(path, ".", key);
}

std::string Index(absl::string_view path, size_t i) { return absl::StrCat(path, "[", i, "]"); }

absl::Status YamlError(const YAML::Node& node, absl::string_view path, absl::string_view message) {
  return absl::InvalidArgumentError(absl::StrCat(path, ": ", message, LineSuffix(node)));
}

absl::StatusOr<YAML::Node> LoadYamlFile(const std::string& path) {
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec)) {
    return absl::NotFoundError(absl::StrCat("YAML file '", path, "' not found"));
  }
  try {
    return YAML::LoadFile(path);
  } catch (const YAML::Exception& e) {
    return absl::InvalidArgumentError(absl::StrCat(path, ": bad YAML: ", e.what()));
  }
}

absl::StatusOr<YAML::Node> Required(const YAML::Node& node, absl::string_view path,
                                    absl::string_view key) {
  if (!node.IsMap())
    return YamlError(node, path, absl::StrCat("expected a map, got ", Describe(node)));
  const YAML::Node child = node[std::string(key)];
  if (!child.IsDefined() || child.IsNull()) {
    return YamlError(node, Child(path, key), "missing");
  }
  return child;
}

absl::Status CheckKeys(const YAML::Node& node, absl::string_view path,
                       std::initializer_list<absl::string_view> allowed) {
  if (!node.IsMap())
    return YamlError(node, path, absl::StrCat("expected a map, got ", Describe(node)));
  for (auto it = node.begin(); it != node.end(); ++it) {
    const std::string key = it->first.Scalar();
    bool known = false;
    for (absl::string_view a : allowed) known = known || a == key;
    if (!known) {
      return YamlError(
          it->first, Child(path, key),
          absl::StrCat("unknown key (expected one of: ", absl::StrJoin(allowed, ", "), ")"));
    }
  }
  return absl::OkStatus();
}

absl::StatusOr<double> ReadDouble(const YAML::Node& node, absl::string_view path) {
  if (!node.IsScalar())
    return YamlError(node, path, absl::StrCat("expected a number, got ", Describe(node)));
  double value = 0.0;
  try {
    value = node.as<double>();
  } catch (const YAML::Exception&) {
    return YamlError(node, path, absl::StrCat("expected a number, got ", Describe(node)));
  }
  if (!std::isfinite(value)) return YamlError(node, path, "expected a finite number");
  return value;
}

absl::StatusOr<int> ReadInt(const YAML::Node& node, absl::string_view path) {
  if (!node.IsScalar())
    return YamlError(node, path, absl::StrCat("expected an integer, got ", Describe(node)));
  try {
    return node.as<int>();
  } catch (const YAML::Exception&) {
    return YamlError(node, path, absl::StrCat("expected an integer, got ", Describe(node)));
  }
}

absl::StatusOr<bool> ReadBool(const YAML::Node& node, absl::string_view path) {
  if (!node.IsScalar())
    return YamlError(node, path, absl::StrCat("expected true/false, got ", Describe(node)));
  try {
    return node.as<bool>();
  } catch (const YAML::Exception&) {
    return YamlError(node, path, absl::StrCat("expected true/false, got ", Describe(node)));
  }
}

absl::StatusOr<std::string> ReadString(const YAML::Node& node, absl::string_view path) {
  if (!node.IsScalar() || node.Scalar().empty()) {
    return YamlError(node, path, absl::StrCat("expected a non-empty string, got ", Describe(node)));
  }
  return node.Scalar();
}

absl::StatusOr<double> ReadPositive(const YAML::Node& node, absl::string_view path) {
  auto value = ReadDouble(node, path);
  if (!value.ok()) return value.status();
  if (*value <= 0.0) return YamlError(node, path, absl::StrCat("must be > 0, got ", *value));
  return *value;
}

absl::StatusOr<Eigen::Vector3d> ReadVector3(const YAML::Node& node, absl::string_view path) {
  if (!node.IsSequence() || node.size() != 3) {
    return YamlError(node, path, absl::StrCat("expected 3 numbers, got ", Describe(node)));
  }
  Eigen::Vector3d v;
  for (size_t i = 0; i < 3; ++i) {
    auto x = ReadDouble(node[i], Index(path, i));
    if (!x.ok()) return x.status();
    v[static_cast<int>(i)] = *x;
  }
  return v;
}

absl::StatusOr<Eigen::Isometry3d> ReadPose(const YAML::Node& node, absl::string_view path) {
  if (absl::Status s = CheckKeys(node, path, {"xyz", "rpy"}); !s.ok()) return s;
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  if (node["xyz"]) {
    auto xyz = ReadVector3(node["xyz"], Child(path, "xyz"));
    if (!xyz.ok()) return xyz.status();
    X.translation() = *xyz;
  }
  if (node["rpy"]) {
    auto rpy = ReadVector3(node["rpy"], Child(path, "rpy"));
    if (!rpy.ok()) return rpy.status();
    X.linear() = RpyToRotation(*rpy);
  }
  return X;
}

absl::StatusOr<Eigen::Matrix3d> ReadMatrix3(const YAML::Node& node, absl::string_view path) {
  if (!node.IsSequence() || node.size() != 3) {
    return YamlError(node, path,
                     absl::StrCat("expected 3 rows of 3 numbers, got ", Describe(node)));
  }
  Eigen::Matrix3d M;
  for (size_t r = 0; r < 3; ++r) {
    auto row = ReadVector3(node[r], Index(path, r));
    if (!row.ok()) return row.status();
    M.row(static_cast<int>(r)) = row->transpose();
  }
  return M;
}

namespace fs = std::filesystem;

absl::StatusOr<Material> ReadMaterial(const YAML::Node& node, absl::string_view path_view,
                                      const std::string& name) {
  const std::string path(path_view);
  CELL_RETURN_IF_ERROR(
      CheckKeys(node, path, {"albedo", "specular", "shininess", "friction", "restitution"}));
  Material m;
  m.name = name;
  CELL_ASSIGN_OR_RETURN(YAML::Node albedo, Required(node, path, "albedo"));
  CELL_ASSIGN_OR_RETURN(m.albedo, ReadVector3(albedo, Child(path, "albedo")));
  if (m.albedo.minCoeff() < 0 || m.albedo.maxCoeff() > 1) {
    return YamlError(albedo, Child(path, "albedo"), "components must be in [0, 1]");
  }
  struct Field {
    const char* key;
    double* value;
    double lo, hi;
  };
  const Field fields[] = {{"specular", &m.specular, 0, 1},
                          {"shininess", &m.shininess, 1, 10000},
                          {"friction", &m.friction, 0, 10},
                          {"restitution", &m.restitution, 0, 1}};
  for (const Field& f : fields) {
    if (!node[f.key]) continue;
    const std::string p = Child(path, f.key);
    CELL_ASSIGN_OR_RETURN(*f.value, ReadDouble(node[f.key], p));
    if (*f.value < f.lo || *f.value > f.hi) {
      return YamlError(node[f.key], p, absl::StrCat(*f.value, " outside [", f.lo, ", ", f.hi, "]"));
    }
  }
  return m;
}

absl::StatusOr<PlacedShape> ReadPlacedShape(const YAML::Node& node, absl::string_view path_view,
                                            const std::string& base_dir) {
  const std::string path(path_view);
  const fs::path dir(base_dir);
  CELL_RETURN_IF_ERROR(
      CheckKeys(node, path, {"type", "size", "radius", "length", "file", "scale", "pose"}));
  PlacedShape ps;
  CELL_ASSIGN_OR_RETURN(YAML::Node type_node, Required(node, path, "type"));
  CELL_ASSIGN_OR_RETURN(std::string type, ReadString(type_node, Child(path, "type")));
  auto need = [&](const char* key) { return Required(node, path, key); };
  if (type == "box") {
    CELL_ASSIGN_OR_RETURN(YAML::Node n, need("size"));
    ps.shape.type = ShapeType::kBox;
    CELL_ASSIGN_OR_RETURN(ps.shape.size, ReadVector3(n, Child(path, "size")));
    if (ps.shape.size.minCoeff() <= 0) {
      return YamlError(n, Child(path, "size"), "every extent must be > 0");
    }
  } else if (type == "cylinder") {
    ps.shape.type = ShapeType::kCylinder;
    CELL_ASSIGN_OR_RETURN(YAML::Node r, need("radius"));
    CELL_ASSIGN_OR_RETURN(ps.shape.radius, ReadPositive(r, Child(path, "radius")));
    CELL_ASSIGN_OR_RETURN(YAML::Node l, need("length"));
    CELL_ASSIGN_OR_RETURN(ps.shape.length, ReadPositive(l, Child(path, "length")));
  } else if (type == "sphere") {
    ps.shape.type = ShapeType::kSphere;
    CELL_ASSIGN_OR_RETURN(YAML::Node r, need("radius"));
    CELL_ASSIGN_OR_RETURN(ps.shape.radius, ReadPositive(r, Child(path, "radius")));
  } else if (type == "mesh") {
    ps.shape.type = ShapeType::kMesh;
    CELL_ASSIGN_OR_RETURN(YAML::Node f, need("file"));
    CELL_ASSIGN_OR_RETURN(std::string file, ReadString(f, Child(path, "file")));
    const fs::path p(file);
    ps.shape.mesh_path = (p.is_absolute() ? p : dir / p).lexically_normal().string();
    std::error_code ec;
    if (!fs::is_regular_file(ps.shape.mesh_path, ec)) {
      return YamlError(f, Child(path, "file"),
                       absl::StrCat("mesh file '", ps.shape.mesh_path, "' not found"));
    }
    if (node["scale"]) {
      CELL_ASSIGN_OR_RETURN(ps.shape.mesh_scale, ReadVector3(node["scale"], Child(path, "scale")));
      if (ps.shape.mesh_scale.minCoeff() <= 0) {
        return YamlError(node["scale"], Child(path, "scale"), "must be > 0");
      }
    }
  } else {
    return YamlError(
        type_node, Child(path, "type"),
        absl::StrCat("unknown shape type '", type, "' (expected box, cylinder, sphere or mesh)"));
  }
  // Keys that belong to another type are typos, not silently ignored.
  const std::map<std::string, std::set<std::string>> keys = {{"box", {"size"}},
                                                             {"cylinder", {"radius", "length"}},
                                                             {"sphere", {"radius"}},
                                                             {"mesh", {"file", "scale"}}};
  for (const char* k : {"size", "radius", "length", "file", "scale"}) {
    if (node[k] && !keys.at(type).count(k)) {
      return YamlError(node[k], Child(path, k), absl::StrCat("not a property of a ", type));
    }
  }
  if (node["pose"]) {
    CELL_ASSIGN_OR_RETURN(ps.X_parent_shape, ReadPose(node["pose"], Child(path, "pose")));
  }
  return ps;
}

Eigen::Matrix3d RpyToRotation(const Eigen::Vector3d& rpy) {
  return (Eigen::AngleAxisd(rpy.z(), Eigen::Vector3d::UnitZ()) *
          Eigen::AngleAxisd(rpy.y(), Eigen::Vector3d::UnitY()) *
          Eigen::AngleAxisd(rpy.x(), Eigen::Vector3d::UnitX()))
      .toRotationMatrix();
}

Eigen::Vector3d RotationToRpy(const Eigen::Matrix3d& R) {
  const double cp = std::hypot(R(0, 0), R(1, 0));
  const double pitch = std::atan2(-R(2, 0), cp);
  if (cp < 1e-9) {
    // Gimbal lock: only yaw -/+ roll is defined; put it all in yaw.
    return Eigen::Vector3d(0.0, pitch, std::atan2(-R(0, 1), R(1, 1)));
  }
  return Eigen::Vector3d(std::atan2(R(2, 1), R(2, 2)), pitch, std::atan2(R(1, 0), R(0, 0)));
}

}  // namespace cell::model
