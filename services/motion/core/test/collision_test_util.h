#pragma once
// Helpers shared by the collision tests: the Panda (MotionBenchMaker files) and the humanoid
// with the cell, loaded once; forward kinematics by RobotModel::LinkPoses in links() order;
// random configurations; SRDF disable_collisions pairs (a small reader: the kinematics module
// owns the real SRDF parser).

#include <cstdlib>
#include <fstream>
#include <map>
#include <memory>
#include <random>
#include <regex>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include "Eigen/Core"
#include "Eigen/Geometry"
#include "gtest/gtest.h"
#include "services/common/model/cell_description.h"
#include "services/common/model/robot_model.h"
#include "services/motion/core/robot_collision_model.h"

namespace cell::motion::testing {

inline std::string SourceDir() {
  const char* dir = std::getenv("CELL_SOURCE_DIR");
  return dir != nullptr ? dir : ".";
}

/// The MotionBenchMaker data: $CELL_TESTDATA_DIR/mbm (ctest sets it), else ../shared/testdata/mbm.
inline std::string MbmDir() {
  const char* d = std::getenv("CELL_TESTDATA_DIR");  // set by ctest (cmake/CellHelpers.cmake)
  return (d != nullptr && *d != 0 ? std::string(d) : SourceDir() + "/../shared/testdata") + "/mbm";
}

inline std::string ReadFile(const std::string& path) {
  std::ifstream in(path);
  std::stringstream text;
  text << in.rdbuf();
  return text.str();
}

inline std::vector<std::pair<std::string, std::string>> SrdfDisabledPairs(const std::string& path) {
  std::vector<std::pair<std::string, std::string>> out;
  const std::string text = ReadFile(path);
  const std::regex re(R"re(<disable_collisions\s+link1="([^"]+)"\s+link2="([^"]+)")re");
  for (std::sregex_iterator it(text.begin(), text.end(), re), end; it != end; ++it) {
    out.emplace_back((*it)[1], (*it)[2]);
  }
  return out;
}

struct LoadedRobot {
  std::unique_ptr<model::RobotModel> robot;
  std::unique_ptr<RobotCollisionModel> model;
};

inline const LoadedRobot& Panda() {
  static const LoadedRobot* loaded = [] {
    auto* out = new LoadedRobot;
    auto robot = model::RobotModel::Load(MbmDir() + "/panda/panda.urdf", "");
    if (!robot.ok()) {
      ADD_FAILURE() << robot.status();
      std::abort();
    }
    out->robot = std::make_unique<model::RobotModel>(std::move(*robot));
    auto model =
        RobotCollisionModel::Create(*out->robot, SrdfDisabledPairs(MbmDir() + "/panda/panda.srdf"));
    if (!model.ok()) {
      ADD_FAILURE() << model.status();
      std::abort();
    }
    out->model = std::make_unique<RobotCollisionModel>(std::move(*model));
    return out;
  }();
  return *loaded;
}

inline const LoadedRobot& Humanoid() {
  static const LoadedRobot* loaded = [] {
    auto* out = new LoadedRobot;
    auto robot = model::RobotModel::Load(SourceDir() + "/sim/assets/robot/humanoid.urdf",
                                         SourceDir() + "/sim/assets/robot/limits.yaml");
    if (!robot.ok()) {
      ADD_FAILURE() << robot.status();
      std::abort();
    }
    out->robot = std::make_unique<model::RobotModel>(std::move(*robot));
    auto model = RobotCollisionModel::Create(*out->robot, {});
    if (!model.ok()) {
      ADD_FAILURE() << model.status();
      std::abort();
    }
    out->model = std::make_unique<RobotCollisionModel>(std::move(*model));
    return out;
  }();
  return *loaded;
}

inline const model::CellDescription& Cell() {
  static const model::CellDescription* cell = [] {
    auto c = model::LoadCellDescription(SourceDir() + "/sim/assets/cell/cell.yaml");
    if (!c.ok()) {
      ADD_FAILURE() << c.status();
      std::abort();
    }
    return new model::CellDescription(std::move(*c));
  }();
  return *cell;
}

/// X_base_link for every link, in RobotModel::links() order.
inline std::vector<Eigen::Isometry3d> LinkPoses(const model::RobotModel& robot,
                                                const Eigen::VectorXd& q) {
  const std::map<std::string, Eigen::Isometry3d> by_name = robot.LinkPoses(q);
  std::vector<Eigen::Isometry3d> out;
  for (const model::Link& link : robot.links()) out.push_back(by_name.at(link.name));
  return out;
}

/// Uniform within the joint limits (continuous joints in [-pi, pi]).
inline Eigen::VectorXd RandomQ(const model::RobotModel& robot, std::mt19937_64& rng) {
  const auto& names = robot.actuated_joints();
  Eigen::VectorXd q(static_cast<int>(names.size()));
  for (size_t i = 0; i < names.size(); ++i) {
    const model::JointLimits& l = robot.FindJoint(names[i])->limits;
    const double lo = std::isfinite(l.lower) ? l.lower : -M_PI;
    const double hi = std::isfinite(l.upper) ? l.upper : M_PI;
    q[static_cast<int>(i)] = std::uniform_real_distribution<double>(lo, hi)(rng);
  }
  return q;
}

inline Eigen::VectorXd NamedQ(const model::RobotModel& robot,
                              const std::map<std::string, double>& values) {
  Eigen::VectorXd q = Eigen::VectorXd::Zero(static_cast<int>(robot.actuated_joints().size()));
  for (const auto& [name, v] : values) {
    for (size_t i = 0; i < robot.actuated_joints().size(); ++i) {
      if (robot.actuated_joints()[i] == name) q[static_cast<int>(i)] = v;
    }
  }
  return q;
}

}  // namespace cell::motion::testing
