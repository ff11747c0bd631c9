#include "services/common/model/robot_limits.h"

#include <algorithm>
#include <cmath>
#include <set>

#include "absl/strings/str_cat.h"
#include "services/common/core/status_macros.h"
#include "services/common/model/yaml_util.h"

namespace cell::model::internal {
namespace {

const Joint* FindIn(const std::vector<Joint>& joints, const std::string& name) {
  for (const Joint& j : joints) {
    if (j.name == name) return &j;
  }
  return nullptr;
}

// INVALID_ARGUMENT unless `name` is an actuated joint.
absl::Status CheckActuated(const std::vector<Joint>& joints,
                           const std::vector<std::string>& actuated, const std::string& name,
                           const YAML::Node& node, const std::string& path) {
  if (std::find(actuated.begin(), actuated.end(), name) != actuated.end()) {
    return absl::OkStatus();
  }
  const Joint* j = FindIn(joints, name);
  if (j == nullptr) return YamlError(node, path, absl::StrCat("unknown joint '", name, "'"));
  if (j->mimic) {
    return YamlError(node, path,
                     absl::StrCat("joint '", name, "' mimics '", *j->mimic,
                                  "'; it is not actuated (give values for the master)"));
  }
  return YamlError(node, path, absl::StrCat("joint '", name, "' is fixed, not actuated"));
}

}  // namespace

absl::StatusOr<LimitsFile> ReadLimitsFile(const std::string& path, const std::vector<Joint>& joints,
                                          const std::vector<std::string>& actuated) {
  CELL_ASSIGN_OR_RETURN(const YAML::Node root, LoadYamlFile(path));
  auto in_file = [&path](absl::Status s) {
    return absl::Status(s.code(), absl::StrCat(path, ": ", s.message()));
  };
  LimitsFile out;
  if (absl::Status s = CheckKeys(root, "", {"joints", "groups", "named_poses"}); !s.ok()) {
    return in_file(s);
  }

  // joints: acceleration and jerk of every actuated joint.
  absl::StatusOr<YAML::Node> joints_node = Required(root, "", "joints");
  if (!joints_node.ok()) return in_file(joints_node.status());
  if (!joints_node->IsMap()) return in_file(YamlError(*joints_node, "joints", "expected a map"));
  for (auto it = joints_node->begin(); it != joints_node->end(); ++it) {
    const std::string name = it->first.Scalar();
    const std::string p = Child("joints", name);
    if (absl::Status s = CheckActuated(joints, actuated, name, it->first, p); !s.ok()) {
      return in_file(s);
    }
    if (absl::Status s = CheckKeys(it->second, p, {"acceleration", "jerk", "armature"}); !s.ok()) {
      return in_file(s);
    }
    absl::StatusOr<double> acc = ReadPositive(it->second["acceleration"], Child(p, "acceleration"));
    if (!acc.ok()) return in_file(acc.status());
    absl::StatusOr<double> jerk = ReadPositive(it->second["jerk"], Child(p, "jerk"));
    if (!jerk.ok()) return in_file(jerk.status());
    out.acceleration_jerk[name] = {*acc, *jerk};
    if (it->second["armature"]) {
      absl::StatusOr<double> armature = ReadPositive(it->second["armature"], Child(p, "armature"));
      if (!armature.ok()) return in_file(armature.status());
      out.armature[name] = *armature;
    }
  }
  for (const std::string& name : actuated) {
    if (!out.acceleration_jerk.count(name)) {
      return in_file(YamlError(*joints_node, Child("joints", name),
                               "missing: every actuated joint needs acceleration and jerk"));
    }
  }

  // groups.
  if (root["groups"]) {
    const YAML::Node groups = root["groups"];
    if (!groups.IsMap()) return in_file(YamlError(groups, "groups", "expected a map"));
    for (auto it = groups.begin(); it != groups.end(); ++it) {
      const std::string gp = Child("groups", it->first.Scalar());
      if (!it->second.IsSequence() || it->second.size() == 0) {
        return in_file(YamlError(it->second, gp, "expected a non-empty list of joints"));
      }
      std::vector<std::string> members;
      std::set<std::string> seen;
      for (size_t i = 0; i < it->second.size(); ++i) {
        absl::StatusOr<std::string> name = ReadString(it->second[i], Index(gp, i));
        if (!name.ok()) return in_file(name.status());
        if (absl::Status s = CheckActuated(joints, actuated, *name, it->second[i], Index(gp, i));
            !s.ok()) {
          return in_file(s);
        }
        if (!seen.insert(*name).second) {
          return in_file(YamlError(it->second[i], Index(gp, i),
                                   absl::StrCat("joint '", *name, "' listed twice")));
        }
        members.push_back(*name);
      }
      out.groups[it->first.Scalar()] = members;
    }
  }

  // named_poses: every actuated joint, inside its limits.
  if (root["named_poses"]) {
    const YAML::Node poses = root["named_poses"];
    if (!poses.IsMap()) return in_file(YamlError(poses, "named_poses", "expected a map"));
    for (auto it = poses.begin(); it != poses.end(); ++it) {
      const std::string pp = Child("named_poses", it->first.Scalar());
      if (!it->second.IsMap()) return in_file(YamlError(it->second, pp, "expected a map"));
      Eigen::VectorXd q = Eigen::VectorXd::Constant(static_cast<int>(actuated.size()), NAN);
      for (auto jt = it->second.begin(); jt != it->second.end(); ++jt) {
        const std::string name = jt->first.Scalar();
        const std::string jp = Child(pp, name);
        if (absl::Status s = CheckActuated(joints, actuated, name, jt->first, jp); !s.ok()) {
          return in_file(s);
        }
        absl::StatusOr<double> value = ReadDouble(jt->second, jp);
        if (!value.ok()) return in_file(value.status());
        const Joint* j = FindIn(joints, name);
        if (*value < j->limits.lower || *value > j->limits.upper) {
          return in_file(YamlError(jt->second, jp,
                                   absl::StrCat(*value, " outside the joint's limits [",
                                                j->limits.lower, ", ", j->limits.upper, "]")));
        }
        const auto idx = std::find(actuated.begin(), actuated.end(), name) - actuated.begin();
        q[static_cast<int>(idx)] = *value;
      }
      for (size_t i = 0; i < actuated.size(); ++i) {
        if (std::isnan(q[static_cast<int>(i)])) {
          return in_file(YamlError(it->second, Child(pp, actuated[i]),
                                   "missing: a named pose gives every actuated joint"));
        }
      }
      out.named_poses[it->first.Scalar()] = q;
    }
  }
  return out;
}

}  // namespace cell::model::internal
