#pragma once
// The MotionBenchMaker side of `cell-bench mbm`: finding the problems (scene folders of
// sceneNNNN.yaml + requestNNNN.yaml), the robot as the suite sees it (its own model, kinematics
// and collision model, independent of the planner's instance), a request's start and goal, and
// the independent check of a returned path.
#include <memory>
#include <string>
#include <vector>

#include "Eigen/Core"
#include "absl/status/statusor.h"
#include "services/common/model/robot_model.h"
#include "services/motion/core/kinematics.h"
#include "services/motion/core/motion_planner.h"
#include "services/motion/core/robot_collision_model.h"
#include "services/motion/core/scene_sources.h"
#include "services/motion/core/state_checker.h"

namespace cell::bench::mbm {

struct ProblemFiles {
  std::string folder;  // scene folder name (per_scene key)
  std::string id;      // "0001"
  std::string scene, request;
};

/// The problems of DIR: DIR is one scene folder, or holds scene folders (other entries are
/// ignored); one vector per folder, sorted by folder name and problem number, at most `limit`
/// (> 0) per folder. NOT_FOUND for a missing directory or a scene without its request (or the
/// reverse), INVALID_ARGUMENT when there is no problem at all.
absl::StatusOr<std::vector<std::vector<ProblemFiles>>> FindProblems(const std::string& dir,
                                                                    int limit);

/// The whole file; NOT_FOUND naming it when unreadable.
absl::StatusOr<std::string> ReadFile(const std::string& path);

struct Robot {
  std::unique_ptr<model::RobotModel> model;
  std::unique_ptr<motion::Kinematics> kinematics;
  std::unique_ptr<motion::RobotCollisionModel> collision;
};

/// The URDF (no limits file) with the SRDF's groups and disabled pairs ("" for none).
absl::StatusOr<Robot> LoadRobot(const std::string& urdf, const std::string& srdf_path);

/// A request's start and goal in q indices and as the planner's named joint states.
struct Request {
  std::vector<int> group;
  Eigen::VectorXd q_start;      // full
  Eigen::VectorXd start, goal;  // group
  motion::JointStateIn start_in, goal_in;
  std::string group_name;
};

/// The start state's joints of q (other joints clamped into their limits, e.g. the Panda's
/// fingers at 0.065 > 0.04; mimic joints dropped) and the group's goal. INVALID_ARGUMENT for an
/// unknown group or a goal missing a group joint.
absl::StatusOr<Request> MakeRequest(const Robot& robot, const motion::MoveItRequest& mr);

/// Every state and every straight edge of `path` (group positions) free at metric step `step`
/// (edges with their end points, states counted by the displacement bound of `exact`'s
/// collision model), and the path runs from `start` to `goal` (1e-6 rad). "" when valid, else
/// why not.
std::string CheckPath(motion::internal::StateChecker& exact,
                      const std::vector<Eigen::VectorXd>& path, const Eigen::VectorXd& start,
                      const Eigen::VectorXd& goal, double step);

}  // namespace cell::bench::mbm
