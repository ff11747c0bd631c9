#pragma once
// Reader of the semantic robot description (SRDF, the MoveIt format) for planning groups,
// named group states and the links whose mutual collisions are never checked.
//
// Read: <group> with <chain base_link tip_link> (the actuated joints on the path from base_link
// down to tip_link), <joint name> (the joint, if actuated), <link name> (its parent joint, if
// actuated), <group name> (a subgroup, defined anywhere in the file), <passive_joint> (checked,
// not a member); <group_state name group> with <joint name value>; <disable_collisions link1
// link2>. Other elements (virtual_joint, end_effector, ...) are ignored. Fixed and mimic joints
// are never group members (they are not entries of q).
//
// Thread safety: free function (tinyxml2 keeps no global state).

#include <map>
#include <string>
#include <utility>
#include <vector>

#include "absl/status/statusor.h"
#include "services/common/model/robot_model.h"

namespace cell::motion {

struct Srdf {
  /// Group name -> its actuated joint names, in q order (RobotModel::actuated_joints()); may be
  /// empty (a group of fixed joints only, e.g. the Panda's "hand" in the MotionBenchMaker URDF).
  std::map<std::string, std::vector<std::string>> groups;
  /// Group name -> tip link, for groups defined by exactly one <chain> (its tip_link), or without
  /// a chain but with exactly one subgroup that has a tip (which it inherits).
  std::map<std::string, std::string> group_tips;
  /// State name -> actuated joint -> value (rad or m). Values of fixed or mimic joints are
  /// dropped. A state name already used by another group is stored as "<group>/<name>".
  std::map<std::string, std::map<std::string, double>> group_states;
  /// Key of group_states -> the group the state belongs to.
  std::map<std::string, std::string> group_state_groups;
  /// <disable_collisions> pairs (link1, link2) in file order.
  std::vector<std::pair<std::string, std::string>> disabled_collisions;
};

/// Parses the SRDF at `path` against `robot`. NOT_FOUND when the file does not exist.
/// INVALID_ARGUMENT naming the file, line, element and value for malformed XML, a missing
/// attribute, a non-numeric value, a link, joint or group the robot / file does not have, a chain
/// whose base_link is not an ancestor of its tip_link, a group defined twice or including itself.
absl::StatusOr<Srdf> LoadSrdf(const std::string& path, const model::RobotModel& robot);

}  // namespace cell::motion
