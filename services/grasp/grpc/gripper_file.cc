#include "services/grasp/grpc/gripper_file.h"

#include <filesystem>
#include <set>

#include "absl/strings/str_cat.h"
#include "services/common/core/status_macros.h"
#include "services/common/model/yaml_util.h"
#include "services/grasp/core/gripper.h"

namespace cell::grasp {
namespace {

absl::StatusOr<std::vector<model::PlacedShape>> ReadShapes(const YAML::Node& node,
                                                           const std::string& path,
                                                           const std::string& dir) {
  if (!node.IsSequence()) return model::YamlError(node, path, "expected a list of shapes");
  std::vector<model::PlacedShape> out;
  for (size_t i = 0; i < node.size(); ++i) {
    CELL_ASSIGN_OR_RETURN(model::PlacedShape s,
                          model::ReadPlacedShape(node[i], model::Index(path, i), dir));
    out.push_back(std::move(s));
  }
  return out;
}

absl::StatusOr<double> Number(const YAML::Node& node, const std::string& path, const char* key) {
  CELL_ASSIGN_OR_RETURN(const YAML::Node n, model::Required(node, path, key));
  return model::ReadDouble(n, model::Child(path, key));
}

absl::StatusOr<Gripper> ReadGripper(const YAML::Node& node, const std::string& path,
                                    const std::string& dir) {
  CELL_RETURN_IF_ERROR(model::CheckKeys(
      node, path,
      {"name", "width_min", "width_max", "force_max", "speed_max", "x_flange_tcp", "palm", "finger",
       "pad_length", "pad_width", "pad_center_z", "friction_coefficient"}));
  Gripper g;
  CELL_ASSIGN_OR_RETURN(const YAML::Node name, model::Required(node, path, "name"));
  CELL_ASSIGN_OR_RETURN(g.name, model::ReadString(name, model::Child(path, "name")));
  CELL_ASSIGN_OR_RETURN(g.width_min, Number(node, path, "width_min"));
  CELL_ASSIGN_OR_RETURN(g.width_max, Number(node, path, "width_max"));
  CELL_ASSIGN_OR_RETURN(g.force_max, Number(node, path, "force_max"));
  CELL_ASSIGN_OR_RETURN(g.speed_max, Number(node, path, "speed_max"));
  CELL_ASSIGN_OR_RETURN(const YAML::Node tcp, model::Required(node, path, "x_flange_tcp"));
  CELL_ASSIGN_OR_RETURN(g.X_flange_tcp, model::ReadPose(tcp, model::Child(path, "x_flange_tcp")));
  CELL_ASSIGN_OR_RETURN(const YAML::Node palm, model::Required(node, path, "palm"));
  CELL_ASSIGN_OR_RETURN(g.palm, ReadShapes(palm, model::Child(path, "palm"), dir));
  CELL_ASSIGN_OR_RETURN(const YAML::Node finger, model::Required(node, path, "finger"));
  CELL_ASSIGN_OR_RETURN(g.finger, ReadShapes(finger, model::Child(path, "finger"), dir));
  CELL_ASSIGN_OR_RETURN(g.pad_length, Number(node, path, "pad_length"));
  CELL_ASSIGN_OR_RETURN(g.pad_width, Number(node, path, "pad_width"));
  if (!g.finger.empty()) g.pad_center_z = g.finger.front().X_parent_shape.translation().z();
  if (node["pad_center_z"]) {
    CELL_ASSIGN_OR_RETURN(g.pad_center_z, Number(node, path, "pad_center_z"));
  }
  if (node["friction_coefficient"]) {
    CELL_ASSIGN_OR_RETURN(g.friction_coefficient, Number(node, path, "friction_coefficient"));
  }
  CELL_RETURN_IF_ERROR(ValidateGripper(g, path));
  return g;
}

}  // namespace

absl::StatusOr<std::vector<Gripper>> LoadGrippersFile(const std::string& path) {
  CELL_ASSIGN_OR_RETURN(const YAML::Node root, model::LoadYamlFile(path));
  const std::string dir = std::filesystem::path(path).parent_path().string();
  const std::string where = absl::StrCat(path, ": grippers");
  CELL_RETURN_IF_ERROR(model::CheckKeys(root, path, {"grippers"}));
  CELL_ASSIGN_OR_RETURN(const YAML::Node list, model::Required(root, path, "grippers"));
  if (!list.IsSequence()) return model::YamlError(list, where, "expected a list of grippers");
  std::vector<Gripper> out;
  std::set<std::string> names;
  for (size_t i = 0; i < list.size(); ++i) {
    const std::string item = model::Index("grippers", i);
    CELL_ASSIGN_OR_RETURN(Gripper g, ReadGripper(list[i], item, dir));
    if (!names.insert(g.name).second) {
      return model::YamlError(list[i], model::Child(item, "name"),
                              absl::StrCat("gripper '", g.name, "' is defined twice"));
    }
    out.push_back(std::move(g));
  }
  return out;
}

}  // namespace cell::grasp
