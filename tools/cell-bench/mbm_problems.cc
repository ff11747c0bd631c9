#include "tools/cell-bench/mbm_problems.h"

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <map>
#include <regex>
#include <sstream>

#include "absl/strings/str_format.h"
#include "services/motion/core/srdf.h"

namespace cell::bench::mbm {
namespace {

namespace fs = std::filesystem;

// sceneNNNN.yaml / requestNNNN.yaml pairs of one folder, sorted by number; empty if none.
absl::StatusOr<std::vector<ProblemFiles>> FolderProblems(const fs::path& dir) {
  static const std::regex kName("(scene|request)([0-9]+)\\.yaml");
  std::map<std::string, std::pair<std::string, std::string>> by_id;
  for (const auto& entry : fs::directory_iterator(dir)) {
    std::smatch m;
    const std::string name = entry.path().filename().string();
    if (!entry.is_regular_file() || !std::regex_match(name, m, kName)) continue;
    auto& pair = by_id[m[2].str()];
    (m[1].str() == "scene" ? pair.first : pair.second) = entry.path().string();
  }
  std::vector<ProblemFiles> out;
  for (const auto& [id, files] : by_id) {
    if (files.first.empty() || files.second.empty()) {
      return absl::NotFoundError(absl::StrFormat("%s/%s%s.yaml is missing (its %s%s.yaml exists)",
                                                 dir.string(),
                                                 files.first.empty() ? "scene" : "request", id,
                                                 files.first.empty() ? "request" : "scene", id));
    }
    out.push_back({dir.filename().string(), id, files.first, files.second});
  }
  return out;
}

}  // namespace

absl::StatusOr<std::vector<std::vector<ProblemFiles>>> FindProblems(const std::string& dir,
                                                                    int limit) {
  std::error_code ec;
  if (!fs::is_directory(dir, ec)) {
    return absl::NotFoundError("--problems " + dir + " is not a directory");
  }
  std::vector<fs::path> folders;
  auto own = FolderProblems(dir);
  if (!own.ok()) return own.status();
  if (!own->empty()) {
    folders.push_back(dir);
  } else {
    for (const auto& entry : fs::directory_iterator(dir)) {
      if (entry.is_directory()) folders.push_back(entry.path());
    }
    std::sort(folders.begin(), folders.end());
  }
  std::vector<std::vector<ProblemFiles>> out;
  for (const fs::path& f : folders) {
    auto problems = FolderProblems(f);
    if (!problems.ok()) return problems.status();
    if (problems->empty()) continue;
    if (limit > 0 && static_cast<int>(problems->size()) > limit) problems->resize(limit);
    out.push_back(std::move(*problems));
  }
  if (out.empty()) {
    return absl::InvalidArgumentError(
        "--problems " + dir +
        " holds no MotionBenchMaker problems: expected sceneNNNN.yaml + requestNNNN.yaml pairs "
        "in it or in its subfolders");
  }
  return out;
}

absl::StatusOr<std::string> ReadFile(const std::string& path) {
  std::ifstream in(path);
  if (!in) return absl::NotFoundError("cannot read " + path);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

absl::StatusOr<Robot> LoadRobot(const std::string& urdf, const std::string& srdf_path) {
  Robot r;
  auto model = model::RobotModel::Load(urdf, "");
  if (!model.ok()) return model.status();
  r.model = std::make_unique<model::RobotModel>(std::move(*model));
  auto kinematics = motion::Kinematics::Create(*r.model);
  if (!kinematics.ok()) return kinematics.status();
  r.kinematics = std::make_unique<motion::Kinematics>(std::move(*kinematics));
  std::vector<std::pair<std::string, std::string>> disabled;
  if (!srdf_path.empty()) {
    auto srdf = motion::LoadSrdf(srdf_path, *r.model);
    if (!srdf.ok()) return srdf.status();
    r.kinematics->AddGroups(srdf->groups, srdf->group_tips);
    disabled = srdf->disabled_collisions;
  }
  auto collision = motion::RobotCollisionModel::Create(*r.model, disabled);
  if (!collision.ok()) return collision.status();
  r.collision = std::make_unique<motion::RobotCollisionModel>(std::move(*collision));
  return r;
}

absl::StatusOr<Request> MakeRequest(const Robot& robot, const motion::MoveItRequest& mr) {
  const motion::Kinematics& k = *robot.kinematics;
  Request r;
  r.group_name = mr.group;
  auto group = k.Group(mr.group);
  if (!group.ok()) return group.status();
  r.group = *group;
  const int n = k.num_positions();
  r.q_start = Eigen::VectorXd::Zero(n);
  for (int i = 0; i < n; ++i) r.q_start[i] = std::clamp(0.0, k.lower()[i], k.upper()[i]);
  auto in_group = [&](int qi) { return std::count(r.group.begin(), r.group.end(), qi) > 0; };
  for (const auto& [name, value] : mr.start) {
    const int qi = k.PositionIndex(name);
    if (qi < 0) continue;  // mimic or unknown joints: not entries of q
    // Joints outside the group (the Panda's fingers at 0.065 > 0.04) are clamped into limits.
    const double v = in_group(qi) ? value : std::clamp(value, k.lower()[qi], k.upper()[qi]);
    r.q_start[qi] = v;
    r.start_in.name.push_back(name);
    r.start_in.position.push_back(v);
  }
  r.start.resize(static_cast<int>(r.group.size()));
  r.goal.resize(static_cast<int>(r.group.size()));
  for (size_t g = 0; g < r.group.size(); ++g) {
    const std::string& name = k.JointName(r.group[g]);
    auto it = mr.goal.find(name);
    if (it == mr.goal.end()) return absl::InvalidArgumentError("goal misses joint " + name);
    r.goal[static_cast<int>(g)] = it->second;
    r.start[static_cast<int>(g)] = r.q_start[r.group[g]];
    r.goal_in.name.push_back(name);
    r.goal_in.position.push_back(it->second);
  }
  return r;
}

std::string CheckPath(motion::internal::StateChecker& exact,
                      const std::vector<Eigen::VectorXd>& path, const Eigen::VectorXd& start,
                      const Eigen::VectorXd& goal, double step) {
  if (path.empty()) return "empty path";
  if ((path.front() - start).lpNorm<Eigen::Infinity>() > 1e-6 ||
      (path.back() - goal).lpNorm<Eigen::Infinity>() > 1e-6) {
    return "the path does not run from the start to the goal";
  }
  motion::Contact contact;
  if (path.size() == 1 && !exact.IsFree(path[0], &contact)) {
    return absl::StrFormat("state 0 collides: %s with %s", contact.link, contact.obstacle);
  }
  for (size_t i = 0; i + 1 < path.size(); ++i) {
    double fraction = 0;
    if (!exact.MotionFree(path[i], path[i + 1], step, false, &fraction, &contact)) {
      return absl::StrFormat("edge %d collides at %.3f of its length: %s with %s", i, fraction,
                             contact.link, contact.obstacle);
    }
  }
  return "";
}

}  // namespace cell::bench::mbm
