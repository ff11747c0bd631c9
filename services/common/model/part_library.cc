#include "services/common/model/part_library.h"

#include <algorithm>
#include <cmath>
#include <filesystem>

#include "Eigen/Eigenvalues"
#include "absl/strings/str_cat.h"
#include "services/common/core/status_macros.h"
#include "services/common/model/yaml_util.h"

namespace cell::model {
namespace {

namespace fs = std::filesystem;

absl::StatusOr<std::string> ReadFileRef(const YAML::Node& root, const char* key,
                                        const fs::path& dir) {
  CELL_ASSIGN_OR_RETURN(YAML::Node n, Required(root, "", key));
  CELL_ASSIGN_OR_RETURN(std::string file, ReadString(n, key));
  const fs::path p =
      (fs::path(file).is_absolute() ? fs::path(file) : dir / file).lexically_normal();
  std::error_code ec;
  if (!fs::is_regular_file(p, ec)) {
    return YamlError(n, key, absl::StrCat("mesh file '", p.string(), "' not found"));
  }
  return p.string();
}

absl::StatusOr<GraspAnnotation> ReadGrasp(const YAML::Node& node, const std::string& path) {
  CELL_RETURN_IF_ERROR(CheckKeys(node, path, {"name", "pose", "width", "quality"}));
  GraspAnnotation g;
  CELL_ASSIGN_OR_RETURN(YAML::Node name, Required(node, path, "name"));
  CELL_ASSIGN_OR_RETURN(g.name, ReadString(name, Child(path, "name")));
  CELL_ASSIGN_OR_RETURN(YAML::Node pose, Required(node, path, "pose"));
  CELL_ASSIGN_OR_RETURN(g.X_P_tcp, ReadPose(pose, Child(path, "pose")));
  CELL_ASSIGN_OR_RETURN(YAML::Node width, Required(node, path, "width"));
  CELL_ASSIGN_OR_RETURN(g.width, ReadPositive(width, Child(path, "width")));
  CELL_ASSIGN_OR_RETURN(YAML::Node quality, Required(node, path, "quality"));
  CELL_ASSIGN_OR_RETURN(g.quality, ReadDouble(quality, Child(path, "quality")));
  if (g.quality < 0 || g.quality > 1) {
    return YamlError(quality, Child(path, "quality"), "must be in [0, 1]");
  }
  return g;
}

absl::StatusOr<PartType> ReadPart(const YAML::Node& root, const fs::path& dir,
                                  const std::string& folder) {
  CELL_RETURN_IF_ERROR(
      CheckKeys(root, "",
                {"name", "description", "frame", "generator", "mesh_stl", "mesh_ply", "density",
                 "volume", "mass", "com", "inertia", "bbox_min", "bbox_max", "material",
                 "collision", "grasps", "fixture_seat", "symmetry_orders", "features"}));
  PartType p;
  CELL_ASSIGN_OR_RETURN(YAML::Node name, Required(root, "", "name"));
  CELL_ASSIGN_OR_RETURN(p.name, ReadString(name, "name"));
  if (p.name != folder) {
    return YamlError(name, "name",
                     absl::StrCat("'", p.name, "' differs from its folder name '", folder, "'"));
  }
  CELL_ASSIGN_OR_RETURN(p.mesh_stl, ReadFileRef(root, "mesh_stl", dir));
  CELL_ASSIGN_OR_RETURN(p.mesh_ply, ReadFileRef(root, "mesh_ply", dir));
  CELL_ASSIGN_OR_RETURN(YAML::Node mass, Required(root, "", "mass"));
  CELL_ASSIGN_OR_RETURN(p.mass, ReadPositive(mass, "mass"));
  CELL_ASSIGN_OR_RETURN(YAML::Node com, Required(root, "", "com"));
  CELL_ASSIGN_OR_RETURN(p.p_P_com, ReadVector3(com, "com"));
  CELL_ASSIGN_OR_RETURN(YAML::Node inertia, Required(root, "", "inertia"));
  CELL_ASSIGN_OR_RETURN(p.inertia_com, ReadMatrix3(inertia, "inertia"));
  if ((p.inertia_com - p.inertia_com.transpose()).cwiseAbs().maxCoeff() >
      1e-9 * p.inertia_com.cwiseAbs().maxCoeff()) {
    return YamlError(inertia, "inertia", "must be symmetric");
  }
  const Eigen::Vector3d e =
      Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d>(p.inertia_com).eigenvalues();
  if (e.minCoeff() <= 0 || e[0] + e[1] < e[2] * (1 - 1e-9)) {
    return YamlError(
        inertia, "inertia",
        absl::StrCat("not physical (principal moments ", e[0], ", ", e[1], ", ", e[2], ")"));
  }
  CELL_ASSIGN_OR_RETURN(YAML::Node bmin, Required(root, "", "bbox_min"));
  CELL_ASSIGN_OR_RETURN(p.bbox_min, ReadVector3(bmin, "bbox_min"));
  CELL_ASSIGN_OR_RETURN(YAML::Node bmax, Required(root, "", "bbox_max"));
  CELL_ASSIGN_OR_RETURN(p.bbox_max, ReadVector3(bmax, "bbox_max"));
  if (!((p.bbox_max - p.bbox_min).minCoeff() > 0)) {
    return YamlError(bmax, "bbox_max", "must exceed bbox_min in every axis");
  }
  CELL_ASSIGN_OR_RETURN(YAML::Node material, Required(root, "", "material"));
  CELL_RETURN_IF_ERROR(
      CheckKeys(material, "material",
                {"name", "albedo", "specular", "shininess", "friction", "restitution"}));
  std::string material_name = p.name;
  if (material["name"]) {
    CELL_ASSIGN_OR_RETURN(material_name, ReadString(material["name"], "material.name"));
  }
  YAML::Node material_values = YAML::Clone(material);
  material_values.remove("name");
  CELL_ASSIGN_OR_RETURN(p.material, ReadMaterial(material_values, "material", material_name));

  CELL_ASSIGN_OR_RETURN(YAML::Node collision, Required(root, "", "collision"));
  if (!collision.IsSequence() || collision.size() == 0) {
    return YamlError(collision, "collision", "expected a non-empty list of primitives");
  }
  for (size_t i = 0; i < collision.size(); ++i) {
    CELL_ASSIGN_OR_RETURN(PlacedShape s,
                          ReadPlacedShape(collision[i], Index("collision", i), dir.string()));
    if (s.shape.type == ShapeType::kMesh) {
      return YamlError(collision[i], Index("collision", i),
                       "collision shapes of parts are primitives (box, cylinder, sphere)");
    }
    p.collision.push_back(s);
  }
  CELL_ASSIGN_OR_RETURN(YAML::Node grasps, Required(root, "", "grasps"));
  if (!grasps.IsSequence()) return YamlError(grasps, "grasps", "expected a list");
  for (size_t i = 0; i < grasps.size(); ++i) {
    CELL_ASSIGN_OR_RETURN(GraspAnnotation g, ReadGrasp(grasps[i], Index("grasps", i)));
    p.grasps.push_back(g);
  }
  CELL_ASSIGN_OR_RETURN(YAML::Node seat, Required(root, "", "fixture_seat"));
  CELL_ASSIGN_OR_RETURN(p.X_fixture_P, ReadPose(seat, "fixture_seat"));
  CELL_ASSIGN_OR_RETURN(YAML::Node sym, Required(root, "", "symmetry_orders"));
  if (!sym.IsSequence() || sym.size() != 3) {
    return YamlError(sym, "symmetry_orders", "expected 3 integers (orders about x, y, z)");
  }
  for (int k = 0; k < 3; ++k) {
    CELL_ASSIGN_OR_RETURN(p.symmetry_orders[k], ReadInt(sym[k], Index("symmetry_orders", k)));
    if (p.symmetry_orders[k] < 1) {
      return YamlError(sym[k], Index("symmetry_orders", k), "must be >= 1");
    }
  }
  return p;
}

}  // namespace

absl::StatusOr<PartLibrary> PartLibrary::Load(const std::string& dir) {
  std::error_code ec;
  if (!fs::is_directory(dir, ec)) {
    return absl::NotFoundError(absl::StrCat("part library folder '", dir, "' not found"));
  }
  std::vector<fs::path> folders;
  for (const fs::directory_entry& e : fs::directory_iterator(dir, ec)) {
    if (e.is_directory()) folders.push_back(e.path());
  }
  std::sort(folders.begin(), folders.end());
  PartLibrary library;
  for (const fs::path& folder : folders) {
    const fs::path file = folder / "part.yaml";
    if (!fs::is_regular_file(file, ec)) {
      return absl::InvalidArgumentError(
          absl::StrCat("part library folder '", folder.string(), "' has no part.yaml"));
    }
    CELL_ASSIGN_OR_RETURN(const YAML::Node root, LoadYamlFile(file.string()));
    absl::StatusOr<PartType> part =
        ReadPart(root, fs::absolute(folder), folder.filename().string());
    if (!part.ok()) {
      return absl::Status(part.status().code(),
                          absl::StrCat(file.string(), ": ", part.status().message()));
    }
    library.parts_.push_back(std::move(*part));
  }
  if (library.parts_.empty()) {
    return absl::NotFoundError(absl::StrCat("part library folder '", dir, "' has no part"));
  }
  return library;
}

const PartType* PartLibrary::Find(const std::string& name) const {
  for (const PartType& p : parts_) {
    if (p.name == name) return &p;
  }
  return nullptr;
}

std::vector<Eigen::Matrix3d> SymmetryRotations(const PartType& part) {
  const Eigen::Vector3i n = part.symmetry_orders.cwiseMax(1);
  std::vector<Eigen::Matrix3d> out;
  for (int i = 0; i < n.x(); ++i) {
    for (int j = 0; j < n.y(); ++j) {
      for (int k = 0; k < n.z(); ++k) {
        out.push_back((Eigen::AngleAxisd(2 * M_PI * i / n.x(), Eigen::Vector3d::UnitX()) *
                       Eigen::AngleAxisd(2 * M_PI * j / n.y(), Eigen::Vector3d::UnitY()) *
                       Eigen::AngleAxisd(2 * M_PI * k / n.z(), Eigen::Vector3d::UnitZ()))
                          .toRotationMatrix());
      }
    }
  }
  return out;
}

}  // namespace cell::model
