#include "services/motion/core/srdf.h"

#include <tinyxml2.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <set>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_join.h"
#include "services/common/core/status_macros.h"

namespace cell::motion {
namespace {

using tinyxml2::XMLElement;

// A group as written in the file, before subgroups are resolved.
struct RawGroup {
  std::set<std::string> joints;         // actuated members
  std::vector<std::string> subgroups;   // names, resolved later
  std::vector<std::string> chain_tips;  // tip_link of each <chain>
  std::string where;                    // "file:line" of the <group>
};

class Parser {
 public:
  Parser(const std::string& path, const model::RobotModel& robot) : path_(path), robot_(robot) {
    const std::vector<std::string>& act = robot.actuated_joints();
    for (size_t i = 0; i < act.size(); ++i) q_index_[act[i]] = static_cast<int>(i);
  }

  std::string Where(const XMLElement* e) const { return absl::StrCat(path_, ":", e->GetLineNum()); }

  absl::StatusOr<std::string> Attribute(const XMLElement* e, const char* name,
                                        const std::string& context) const {
    const char* v = e->Attribute(name);
    if (v == nullptr || *v == '\0') {
      return absl::InvalidArgumentError(
          absl::StrCat(Where(e), ": <", e->Name(), ">", context, " needs attribute '", name, "'"));
    }
    return std::string(v);
  }

  absl::Status CheckLink(const XMLElement* e, const std::string& attr, const std::string& link,
                         const std::string& context) const {
    if (robot_.FindLink(link) != nullptr) return absl::OkStatus();
    return absl::InvalidArgumentError(absl::StrCat(Where(e), ": <", e->Name(), ">", context, " ",
                                                   attr, " '", link, "' is not a link of robot '",
                                                   robot_.name(), "'"));
  }

  absl::StatusOr<const model::Joint*> FindJoint(const XMLElement* e, const std::string& joint,
                                                const std::string& context) const {
    const model::Joint* j = robot_.FindJoint(joint);
    if (j != nullptr) return j;
    return absl::InvalidArgumentError(absl::StrCat(Where(e), ": <", e->Name(), ">", context,
                                                   " name '", joint, "' is not a joint of robot '",
                                                   robot_.name(), "'"));
  }

  bool Actuated(const std::string& joint) const { return q_index_.count(joint) > 0; }

  const model::Joint* ParentJoint(const std::string& link) const {
    for (const model::Joint& j : robot_.joints()) {
      if (j.child_link == link) return &j;
    }
    return nullptr;
  }

  absl::Status ParseGroup(const XMLElement* g, const std::string& name, RawGroup* out) const {
    const std::string ctx = absl::StrCat(" in group '", name, "'");
    for (const XMLElement* e = g->FirstChildElement(); e; e = e->NextSiblingElement()) {
      const std::string tag = e->Name();
      if (tag == "chain") {
        CELL_ASSIGN_OR_RETURN(std::string base, Attribute(e, "base_link", ctx));
        CELL_ASSIGN_OR_RETURN(std::string tip, Attribute(e, "tip_link", ctx));
        CELL_RETURN_IF_ERROR(CheckLink(e, "base_link", base, ctx));
        CELL_RETURN_IF_ERROR(CheckLink(e, "tip_link", tip, ctx));
        std::string link = tip;
        while (link != base) {
          const model::Joint* j = ParentJoint(link);
          if (j == nullptr) {
            return absl::InvalidArgumentError(
                absl::StrCat(Where(e), ": <chain>", ctx, " base_link '", base,
                             "' is not an ancestor of tip_link '", tip, "'"));
          }
          if (Actuated(j->name)) out->joints.insert(j->name);
          link = j->parent_link;
        }
        out->chain_tips.push_back(tip);
      } else if (tag == "joint" || tag == "passive_joint") {
        CELL_ASSIGN_OR_RETURN(std::string joint, Attribute(e, "name", ctx));
        CELL_ASSIGN_OR_RETURN(const model::Joint* j, FindJoint(e, joint, ctx));
        if (tag == "joint" && Actuated(j->name)) out->joints.insert(j->name);
      } else if (tag == "link") {
        CELL_ASSIGN_OR_RETURN(std::string link, Attribute(e, "name", ctx));
        CELL_RETURN_IF_ERROR(CheckLink(e, "name", link, ctx));
        const model::Joint* j = ParentJoint(link);
        if (j != nullptr && Actuated(j->name)) out->joints.insert(j->name);
      } else if (tag == "group") {
        CELL_ASSIGN_OR_RETURN(std::string sub, Attribute(e, "name", ctx));
        out->subgroups.push_back(sub);
      } else {
        return absl::InvalidArgumentError(
            absl::StrCat(Where(e), ": <", tag, ">", ctx,
                         " unknown (expected chain, joint, passive_joint, link or group)"));
      }
    }
    return absl::OkStatus();
  }

  // Members and tip of `name`, with its subgroups expanded. `visiting` detects cycles.
  absl::Status Resolve(const std::string& name, const std::map<std::string, RawGroup>& raw,
                       std::set<std::string>* visiting, Srdf* srdf) const {
    if (srdf->groups.count(name)) return absl::OkStatus();
    const RawGroup& g = raw.at(name);
    if (!visiting->insert(name).second) {
      return absl::InvalidArgumentError(
          absl::StrCat(g.where, ": <group name='", name, "'> includes itself"));
    }
    std::set<std::string> joints = g.joints;
    std::vector<std::string> sub_tips;
    for (const std::string& sub : g.subgroups) {
      if (!raw.count(sub)) {
        return absl::InvalidArgumentError(absl::StrCat(g.where, ": <group name='", sub,
                                                       "'> in group '", name,
                                                       "' is not a group of this file"));
      }
      CELL_RETURN_IF_ERROR(Resolve(sub, raw, visiting, srdf));
      for (const std::string& j : srdf->groups.at(sub)) joints.insert(j);
      if (auto t = srdf->group_tips.find(sub); t != srdf->group_tips.end()) {
        sub_tips.push_back(t->second);
      }
    }
    std::vector<std::string> ordered(joints.begin(), joints.end());
    std::sort(ordered.begin(), ordered.end(), [this](const std::string& a, const std::string& b) {
      return q_index_.at(a) < q_index_.at(b);
    });
    srdf->groups[name] = std::move(ordered);
    if (g.chain_tips.size() == 1) {
      srdf->group_tips[name] = g.chain_tips[0];
    } else if (g.chain_tips.empty() && sub_tips.size() == 1) {
      srdf->group_tips[name] = sub_tips[0];
    }
    visiting->erase(name);
    return absl::OkStatus();
  }

  absl::Status ParseState(const XMLElement* s, Srdf* srdf) const {
    CELL_ASSIGN_OR_RETURN(std::string name, Attribute(s, "name", ""));
    CELL_ASSIGN_OR_RETURN(std::string group, Attribute(s, "group", ""));
    const std::string ctx = absl::StrCat(" in group_state '", name, "'");
    if (!srdf->groups.count(group)) {
      return absl::InvalidArgumentError(absl::StrCat(Where(s), ": <group_state name='", name,
                                                     "'> group '", group,
                                                     "' is not a group of this file"));
    }
    std::map<std::string, double> values;
    for (const XMLElement* e = s->FirstChildElement("joint"); e;
         e = e->NextSiblingElement("joint")) {
      CELL_ASSIGN_OR_RETURN(std::string joint, Attribute(e, "name", ctx));
      CELL_RETURN_IF_ERROR(FindJoint(e, joint, ctx).status());
      CELL_ASSIGN_OR_RETURN(std::string text, Attribute(e, "value", ctx));
      char* end = nullptr;
      errno = 0;
      const double v = std::strtod(text.c_str(), &end);
      if (end == text.c_str() || *end != '\0' || errno != 0 || !std::isfinite(v)) {
        return absl::InvalidArgumentError(absl::StrCat(Where(e), ": <joint name='", joint, "'>",
                                                       ctx, " value '", text,
                                                       "' is not a finite number"));
      }
      if (Actuated(joint)) values[joint] = v;
    }
    const std::string key = srdf->group_states.count(name) ? absl::StrCat(group, "/", name) : name;
    if (srdf->group_states.count(key)) {
      return absl::InvalidArgumentError(absl::StrCat(Where(s), ": <group_state name='", name,
                                                     "' group='", group, "'> defined twice"));
    }
    srdf->group_states[key] = std::move(values);
    srdf->group_state_groups[key] = group;
    return absl::OkStatus();
  }

  absl::StatusOr<Srdf> Parse(const XMLElement* robot) const {
    Srdf srdf;
    std::map<std::string, RawGroup> raw;
    std::vector<std::string> order;
    for (const XMLElement* e = robot->FirstChildElement("group"); e;
         e = e->NextSiblingElement("group")) {
      CELL_ASSIGN_OR_RETURN(std::string name, Attribute(e, "name", ""));
      if (raw.count(name)) {
        return absl::InvalidArgumentError(absl::StrCat(Where(e), ": <group name='", name,
                                                       "'> defined twice (first at ",
                                                       raw.at(name).where, ")"));
      }
      RawGroup g;
      g.where = Where(e);
      CELL_RETURN_IF_ERROR(ParseGroup(e, name, &g));
      raw[name] = std::move(g);
      order.push_back(name);
    }
    for (const std::string& name : order) {
      std::set<std::string> visiting;
      CELL_RETURN_IF_ERROR(Resolve(name, raw, &visiting, &srdf));
    }
    for (const XMLElement* e = robot->FirstChildElement("group_state"); e;
         e = e->NextSiblingElement("group_state")) {
      CELL_RETURN_IF_ERROR(ParseState(e, &srdf));
    }
    for (const XMLElement* e = robot->FirstChildElement("disable_collisions"); e;
         e = e->NextSiblingElement("disable_collisions")) {
      CELL_ASSIGN_OR_RETURN(std::string a, Attribute(e, "link1", ""));
      CELL_ASSIGN_OR_RETURN(std::string b, Attribute(e, "link2", ""));
      CELL_RETURN_IF_ERROR(CheckLink(e, "link1", a, ""));
      CELL_RETURN_IF_ERROR(CheckLink(e, "link2", b, ""));
      srdf.disabled_collisions.emplace_back(a, b);
    }
    return srdf;
  }

 private:
  const std::string& path_;
  const model::RobotModel& robot_;
  std::map<std::string, int> q_index_;
};

}  // namespace

absl::StatusOr<Srdf> LoadSrdf(const std::string& path, const model::RobotModel& robot) {
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec)) {
    return absl::NotFoundError(absl::StrCat("SRDF file '", path, "' not found"));
  }
  tinyxml2::XMLDocument doc;
  if (doc.LoadFile(path.c_str()) != tinyxml2::XML_SUCCESS) {
    return absl::InvalidArgumentError(
        absl::StrCat(path, ": malformed XML: ", doc.ErrorStr() ? doc.ErrorStr() : "parse failed"));
  }
  const XMLElement* root = doc.RootElement();
  if (root == nullptr || std::string(root->Name()) != "robot") {
    return absl::InvalidArgumentError(absl::StrCat(path, ": root element must be <robot>, got <",
                                                   root == nullptr ? "" : root->Name(), ">"));
  }
  return Parser(path, robot).Parse(root);
}

}  // namespace cell::motion
