#include "services/common/model/cell_description.h"

#include <filesystem>
#include <map>
#include <set>

#include "absl/strings/str_cat.h"
#include "services/common/core/status_macros.h"
#include "services/common/model/yaml_util.h"

namespace cell::model {
namespace {

namespace fs = std::filesystem;

absl::StatusOr<std::string> ReadSolidRef(const YAML::Node& node, const std::string& path,
                                         const CellDescription& cell) {
  CELL_ASSIGN_OR_RETURN(YAML::Node n, Required(node, path, "solid"));
  CELL_ASSIGN_OR_RETURN(std::string name, ReadString(n, Child(path, "solid")));
  if (cell.FindSolid(name) == nullptr) {
    return YamlError(n, Child(path, "solid"), absl::StrCat("no solid named '", name, "'"));
  }
  return name;
}

absl::StatusOr<Eigen::Isometry3d> RequiredPose(const YAML::Node& node, const std::string& path) {
  CELL_ASSIGN_OR_RETURN(YAML::Node n, Required(node, path, "pose"));
  return ReadPose(n, Child(path, "pose"));
}

absl::StatusOr<double> RequiredPositive(const YAML::Node& node, const std::string& path,
                                        const char* key) {
  CELL_ASSIGN_OR_RETURN(YAML::Node n, Required(node, path, key));
  return ReadPositive(n, Child(path, key));
}

absl::Status ReadSolids(const YAML::Node& root, const fs::path& dir, CellDescription& cell) {
  std::map<std::string, Material> materials;
  if (root["materials"]) {
    const YAML::Node m = root["materials"];
    if (!m.IsMap()) return YamlError(m, "materials", "expected a map of named materials");
    for (auto it = m.begin(); it != m.end(); ++it) {
      const std::string name = it->first.Scalar();
      CELL_ASSIGN_OR_RETURN(materials[name],
                            ReadMaterial(it->second, Child("materials", name), name));
    }
  }
  CELL_ASSIGN_OR_RETURN(YAML::Node solids, Required(root, "", "solids"));
  if (!solids.IsSequence() || solids.size() == 0) {
    return YamlError(solids, "solids", "expected a non-empty list");
  }
  for (size_t i = 0; i < solids.size(); ++i) {
    const YAML::Node s = solids[i];
    const std::string path = Index("solids", i);
    CELL_RETURN_IF_ERROR(CheckKeys(s, path, {"name", "category", "pose", "material", "shapes"}));
    Solid solid;
    CELL_ASSIGN_OR_RETURN(YAML::Node name, Required(s, path, "name"));
    CELL_ASSIGN_OR_RETURN(solid.name, ReadString(name, Child(path, "name")));
    if (cell.FindSolid(solid.name) != nullptr) {
      return YamlError(name, Child(path, "name"),
                       absl::StrCat("duplicate solid name '", solid.name, "'"));
    }
    CELL_ASSIGN_OR_RETURN(YAML::Node category, Required(s, path, "category"));
    CELL_ASSIGN_OR_RETURN(solid.category, ReadString(category, Child(path, "category")));
    CELL_ASSIGN_OR_RETURN(solid.X_W_solid, RequiredPose(s, path));
    CELL_ASSIGN_OR_RETURN(YAML::Node mat, Required(s, path, "material"));
    if (mat.IsScalar()) {
      auto it = materials.find(mat.Scalar());
      if (it == materials.end()) {
        return YamlError(mat, Child(path, "material"),
                         absl::StrCat("no material named '", mat.Scalar(), "' under materials"));
      }
      solid.material = it->second;
    } else {
      CELL_ASSIGN_OR_RETURN(solid.material, ReadMaterial(mat, Child(path, "material"), solid.name));
    }
    CELL_ASSIGN_OR_RETURN(YAML::Node shapes, Required(s, path, "shapes"));
    if (!shapes.IsSequence() || shapes.size() == 0) {
      return YamlError(shapes, Child(path, "shapes"), "expected a non-empty list");
    }
    for (size_t k = 0; k < shapes.size(); ++k) {
      CELL_ASSIGN_OR_RETURN(
          PlacedShape ps,
          ReadPlacedShape(shapes[k], Index(Child(path, "shapes"), k), dir.string()));
      solid.shapes.push_back(std::move(ps));
    }
    cell.solids.push_back(std::move(solid));
  }
  return absl::OkStatus();
}

absl::Status ReadComponents(const YAML::Node& root, CellDescription& cell) {
  // Stations.
  CELL_ASSIGN_OR_RETURN(YAML::Node stations, Required(root, "", "stations"));
  if (!stations.IsSequence() || stations.size() == 0) {
    return YamlError(stations, "stations", "expected a non-empty list");
  }
  for (size_t i = 0; i < stations.size(); ++i) {
    const std::string path = Index("stations", i);
    CELL_RETURN_IF_ERROR(CheckKeys(stations[i], path, {"name", "pose"}));
    Station st;
    CELL_ASSIGN_OR_RETURN(YAML::Node name, Required(stations[i], path, "name"));
    CELL_ASSIGN_OR_RETURN(st.name, ReadString(name, Child(path, "name")));
    if (cell.FindStation(st.name) != nullptr) {
      return YamlError(name, Child(path, "name"),
                       absl::StrCat("duplicate station '", st.name, "'"));
    }
    CELL_ASSIGN_OR_RETURN(st.X_W_base, RequiredPose(stations[i], path));
    cell.stations.push_back(st);
  }

  {  // Bin.
    CELL_ASSIGN_OR_RETURN(YAML::Node n, Required(root, "", "bin"));
    CELL_RETURN_IF_ERROR(CheckKeys(n, "bin", {"solid", "pose", "inner_size", "wall_thickness"}));
    CELL_ASSIGN_OR_RETURN(cell.bin.solid, ReadSolidRef(n, "bin", cell));
    CELL_ASSIGN_OR_RETURN(cell.bin.X_W_bin, RequiredPose(n, "bin"));
    CELL_ASSIGN_OR_RETURN(YAML::Node size, Required(n, "bin", "inner_size"));
    CELL_ASSIGN_OR_RETURN(cell.bin.inner_size, ReadVector3(size, "bin.inner_size"));
    if (cell.bin.inner_size.minCoeff() <= 0) {
      return YamlError(size, "bin.inner_size", "every extent must be > 0");
    }
    CELL_ASSIGN_OR_RETURN(cell.bin.wall_thickness, RequiredPositive(n, "bin", "wall_thickness"));
  }
  {  // Fixture.
    CELL_ASSIGN_OR_RETURN(YAML::Node n, Required(root, "", "fixture"));
    CELL_RETURN_IF_ERROR(
        CheckKeys(n, "fixture", {"solid", "pose", "seat_tolerance_m", "seat_tolerance_rad"}));
    CELL_ASSIGN_OR_RETURN(cell.fixture.solid, ReadSolidRef(n, "fixture", cell));
    CELL_ASSIGN_OR_RETURN(cell.fixture.X_W_fixture, RequiredPose(n, "fixture"));
    CELL_ASSIGN_OR_RETURN(cell.fixture.seat_tolerance_m,
                          RequiredPositive(n, "fixture", "seat_tolerance_m"));
    CELL_ASSIGN_OR_RETURN(cell.fixture.seat_tolerance_rad,
                          RequiredPositive(n, "fixture", "seat_tolerance_rad"));
  }
  {  // Door.
    CELL_ASSIGN_OR_RETURN(YAML::Node n, Required(root, "", "door"));
    CELL_RETURN_IF_ERROR(CheckKeys(n, "door", {"solid", "open_direction", "travel", "speed"}));
    CELL_ASSIGN_OR_RETURN(cell.door.solid, ReadSolidRef(n, "door", cell));
    CELL_ASSIGN_OR_RETURN(YAML::Node dir, Required(n, "door", "open_direction"));
    CELL_ASSIGN_OR_RETURN(cell.door.open_direction_W, ReadVector3(dir, "door.open_direction"));
    if (std::abs(cell.door.open_direction_W.norm() - 1.0) > 1e-6) {
      return YamlError(
          dir, "door.open_direction",
          absl::StrCat("must be a unit vector, has norm ", cell.door.open_direction_W.norm()));
    }
    CELL_ASSIGN_OR_RETURN(cell.door.travel, RequiredPositive(n, "door", "travel"));
    CELL_ASSIGN_OR_RETURN(cell.door.speed, RequiredPositive(n, "door", "speed"));
  }
  {  // Conveyor.
    CELL_ASSIGN_OR_RETURN(YAML::Node n, Required(root, "", "conveyor"));
    CELL_RETURN_IF_ERROR(CheckKeys(n, "conveyor", {"solid", "pose", "length", "width", "speed"}));
    CELL_ASSIGN_OR_RETURN(cell.conveyor.solid, ReadSolidRef(n, "conveyor", cell));
    CELL_ASSIGN_OR_RETURN(cell.conveyor.X_W_belt, RequiredPose(n, "conveyor"));
    CELL_ASSIGN_OR_RETURN(cell.conveyor.length, RequiredPositive(n, "conveyor", "length"));
    CELL_ASSIGN_OR_RETURN(cell.conveyor.width, RequiredPositive(n, "conveyor", "width"));
    CELL_ASSIGN_OR_RETURN(cell.conveyor.speed, RequiredPositive(n, "conveyor", "speed"));
  }
  {  // Button.
    CELL_ASSIGN_OR_RETURN(YAML::Node n, Required(root, "", "button"));
    CELL_RETURN_IF_ERROR(CheckKeys(n, "button", {"solid", "pose"}));
    CELL_ASSIGN_OR_RETURN(cell.button.solid, ReadSolidRef(n, "button", cell));
    CELL_ASSIGN_OR_RETURN(cell.button.X_W_button, RequiredPose(n, "button"));
  }
  {  // Light curtain.
    CELL_ASSIGN_OR_RETURN(YAML::Node n, Required(root, "", "light_curtain"));
    CELL_RETURN_IF_ERROR(CheckKeys(n, "light_curtain", {"p_a", "p_b", "height"}));
    CELL_ASSIGN_OR_RETURN(YAML::Node a, Required(n, "light_curtain", "p_a"));
    CELL_ASSIGN_OR_RETURN(cell.light_curtain.p_W_a, ReadVector3(a, "light_curtain.p_a"));
    CELL_ASSIGN_OR_RETURN(YAML::Node b, Required(n, "light_curtain", "p_b"));
    CELL_ASSIGN_OR_RETURN(cell.light_curtain.p_W_b, ReadVector3(b, "light_curtain.p_b"));
    if ((cell.light_curtain.p_W_a - cell.light_curtain.p_W_b).norm() < 1e-3) {
      return YamlError(b, "light_curtain.p_b", "must be apart from p_a");
    }
    CELL_ASSIGN_OR_RETURN(cell.light_curtain.height,
                          RequiredPositive(n, "light_curtain", "height"));
  }
  // Fiducials (optional list).
  if (root["fiducials"]) {
    const YAML::Node f = root["fiducials"];
    if (!f.IsSequence()) return YamlError(f, "fiducials", "expected a list");
    std::set<int> ids;
    for (size_t i = 0; i < f.size(); ++i) {
      const std::string path = Index("fiducials", i);
      CELL_RETURN_IF_ERROR(CheckKeys(f[i], path, {"id", "family", "size", "pose"}));
      Fiducial fid;
      CELL_ASSIGN_OR_RETURN(YAML::Node id, Required(f[i], path, "id"));
      CELL_ASSIGN_OR_RETURN(fid.id, ReadInt(id, Child(path, "id")));
      CELL_ASSIGN_OR_RETURN(YAML::Node fam, Required(f[i], path, "family"));
      CELL_ASSIGN_OR_RETURN(fid.family, ReadString(fam, Child(path, "family")));
      if (fid.family != "tag36h11" && fid.family != "tag25h9" && fid.family != "tag16h5") {
        return YamlError(fam, Child(path, "family"),
                         absl::StrCat("unknown family '", fid.family,
                                      "' (expected tag36h11, tag25h9 or tag16h5)"));
      }
      if (fid.id < 0 || !ids.insert(fid.id).second) {
        return YamlError(id, Child(path, "id"),
                         absl::StrCat("id ", fid.id, " negative or used twice"));
      }
      CELL_ASSIGN_OR_RETURN(fid.size, RequiredPositive(f[i], path, "size"));
      CELL_ASSIGN_OR_RETURN(fid.X_W_tag, RequiredPose(f[i], path));
      cell.fiducials.push_back(fid);
    }
  }
  return absl::OkStatus();
}

}  // namespace

const Solid* CellDescription::FindSolid(const std::string& name) const {
  for (const Solid& s : solids) {
    if (s.name == name) return &s;
  }
  return nullptr;
}

const Station* CellDescription::FindStation(const std::string& name) const {
  for (const Station& s : stations) {
    if (s.name == name) return &s;
  }
  return nullptr;
}

absl::StatusOr<CellDescription> LoadCellDescription(const std::string& path) {
  CELL_ASSIGN_OR_RETURN(const YAML::Node root, LoadYamlFile(path));
  CellDescription cell;
  const fs::path dir = fs::absolute(fs::path(path)).parent_path();
  absl::Status s = CheckKeys(root, "",
                             {"name", "materials", "solids", "stations", "bin", "fixture", "door",
                              "conveyor", "button", "light_curtain", "fiducials"});
  if (s.ok()) {
    absl::StatusOr<YAML::Node> name = Required(root, "", "name");
    s = name.status();
    if (s.ok()) {
      absl::StatusOr<std::string> n = ReadString(*name, "name");
      s = n.status();
      if (s.ok()) cell.name = *n;
    }
  }
  if (s.ok()) s = ReadSolids(root, dir, cell);
  if (s.ok()) s = ReadComponents(root, cell);
  if (!s.ok()) return absl::Status(s.code(), absl::StrCat(path, ": ", s.message()));
  return cell;
}

}  // namespace cell::model
