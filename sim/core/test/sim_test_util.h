#pragma once
// Helpers of the simulator's tests: the repo's assets, a RobotSim stepped by the test, simple
// joint-space moves and a damped-least-squares IK on the robot model (motion planning proper is
// the motion service's; these tests only need to reach known poses).

#include <cstdlib>
#include <memory>
#include <optional>
#include <string>

#include "Eigen/Core"
#include "Eigen/Geometry"
#include "sim/core/robot_sim.h"

namespace cell::sim::testing {

inline std::string SourceDir() {
  const char* d = std::getenv("CELL_SOURCE_DIR");
  return d != nullptr ? d : ".";
}

inline RobotSimOptions TestOptions() {
  RobotSimOptions o;
  const std::string root = SourceDir();
  o.urdf_path = root + "/sim/assets/robot/humanoid.urdf";
  o.limits_path = root + "/sim/assets/robot/limits.yaml";
  o.cell_path = root + "/sim/assets/cell/cell.yaml";
  o.parts_dir = root + "/sim/assets/parts";
  o.randomization_path = root + "/sim/config/randomization.yaml";
  o.start_thread = false;
  o.randomize = false;
  o.default_parts = {{"bracket", 4}};
  o.machine.machining_time_s = 2.0;
  return o;
}

/// A pose in free space beside the robot: the arm lifted sideways from `home`, away from the
/// table in front (moves between home and it touch nothing at either station).
Eigen::VectorXd SidePose(const model::RobotModel& robot, double lift = 0.5);

/// Indices of the arm group (waist + arm joints) in the actuated order.
std::vector<int> ArmIndices(const model::RobotModel& robot);

/// A rest-to-rest quintic trajectory of the arm group from the current q to `q_goal` (arm part
/// of a full actuated vector), through optional via points, over `seconds`.
JointTrajectory ArmMove(const model::RobotModel& robot, const Eigen::VectorXd& q_now,
                        const std::vector<Eigen::VectorXd>& goals, double seconds);

/// Runs a trajectory to its end; returns its final progress.
ExecutionProgress Execute(RobotSim& sim, const JointTrajectory& t, ExecutionOptions options = {});

/// IK for the TCP at X_base_tcp (position within 0.5 mm, orientation within 0.01 rad) over the
/// arm group, starting from `seed`; nullopt when it does not converge.
std::optional<Eigen::VectorXd> SolveIk(const model::RobotModel& robot,
                                       const Eigen::Isometry3d& X_base_tcp,
                                       const Eigen::VectorXd& seed);

/// A trajectory of the arm along straight TCP lines through `X_base_tcp_waypoints` (each line
/// cut into steps of at most `step` m, IK at every step seeded by the previous one), taking
/// `seconds_per_line` per line. nullopt when a step has no IK.
std::optional<JointTrajectory> CartesianMove(const model::RobotModel& robot,
                                             const Eigen::VectorXd& q_now,
                                             const std::vector<Eigen::Isometry3d>& waypoints,
                                             double seconds_per_line, double step = 0.03);

}  // namespace cell::sim::testing
