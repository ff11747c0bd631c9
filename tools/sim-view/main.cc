// cell-sim-view: renders the simulated cell for a person to look at, in-process: the wrist
// camera's colour and depth images (with the sensor model: stains, holes, noise) and a
// perspective overview of the cell, as PNG files.
//   cell-sim-view --out DIR [--seed N] [--parts N] [--station bin|cnc] [--pose bin_view|home]
#include <filesystem>
#include <iostream>

#include "CLI/CLI.hpp"
#include "sim/core/robot_sim.h"

namespace {

Eigen::Isometry3d LookAt(const Eigen::Vector3d& eye, const Eigen::Vector3d& target) {
  // Optical frame: z forward, x right, y down; world z up.
  const Eigen::Vector3d z = (target - eye).normalized();
  const Eigen::Vector3d x = z.cross(Eigen::Vector3d::UnitZ()).normalized();
  const Eigen::Vector3d y = z.cross(x);
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.linear().col(0) = x;
  X.linear().col(1) = y;
  X.linear().col(2) = z;
  X.translation() = eye;
  return X;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app("cell-sim-view: PNG views of the simulated cell (wrist camera and overview)",
               "cell-sim-view");
  std::string root = ".", out = "sim-view", station = "bin", pose = "bin_view";
  uint64_t seed = 1;
  int parts = 20;
  bool no_randomization = false;
  app.add_option("--root", root, "repository root (assets, config)")->capture_default_str();
  app.add_option("--out", out, "output folder")->capture_default_str();
  app.add_option("--seed", seed, "episode seed")->capture_default_str();
  app.add_option("--parts", parts, "brackets in the bin")->capture_default_str();
  app.add_option("--station", station, "where the robot stands")->capture_default_str();
  app.add_option("--pose", pose, "named arm pose before the capture")->capture_default_str();
  app.add_flag("--no-randomization", no_randomization, "nominal lights, clean parts, no holes");
  CLI11_PARSE(app, argc, argv);

  cell::sim::RobotSimOptions o;
  o.urdf_path = root + "/sim/assets/robot/humanoid.urdf";
  o.limits_path = root + "/sim/assets/robot/limits.yaml";
  o.cell_path = root + "/sim/assets/cell/cell.yaml";
  o.parts_dir = root + "/sim/assets/parts";
  o.randomization_path = root + "/sim/config/randomization.yaml";
  o.start_thread = false;
  o.seed = seed;
  o.randomize = !no_randomization;
  o.start_station = station;
  o.default_parts = {{"bracket", parts}};
  auto sim = cell::sim::RobotSim::Create(o);
  if (!sim.ok()) {
    std::cerr << "cell-sim-view: " << sim.status().message() << "\n";
    return 2;
  }
  auto& s = **sim;
  const auto it = s.robot().named_poses().find(pose);
  if (it == s.robot().named_poses().end()) {
    std::cerr << "cell-sim-view: no named pose '" << pose << "'\n";
    return 2;
  }
  // A viewer: put the arm at the pose directly (a planned motion is the motion service's job).
  if (auto st = s.TeleportArm(it->second); !st.ok()) {
    std::cerr << "cell-sim-view: " << st.message() << "\n";
    return 2;
  }
  s.AdvanceForTest(0.5);
  std::filesystem::create_directories(out);
  auto frame = s.CaptureRgbd();
  if (!frame.ok()) {
    std::cerr << "cell-sim-view: " << frame.status().message() << "\n";
    return 1;
  }
  for (auto [status, path] :
       {std::pair{cell::sim::WriteColorPng(frame->image, out + "/wrist_color.png"),
                  out + "/wrist_color.png"},
        std::pair{cell::sim::WriteDepthPng(frame->image, out + "/wrist_depth.png"),
                  out + "/wrist_depth.png"}}) {
    if (!status.ok()) {
      std::cerr << "cell-sim-view: " << status.message() << "\n";
      return 1;
    }
    std::cout << "wrote " << path << "\n";
  }
  cell::sim::CameraModel view;
  view.width = 1280;
  view.height = 720;
  view.fx = view.fy = 700;
  view.cx = 639.5;
  view.cy = 359.5;
  view.max_depth = 30;
  const Eigen::Vector3d center = s.cell().bin.X_W_bin.translation();
  const Eigen::Vector3d eye = center + Eigen::Vector3d(-2.8, -2.6, 2.6);
  const cell::sim::RgbdImage overview = s.RenderView(view, LookAt(eye, center));
  if (auto st = cell::sim::WriteColorPng(overview, out + "/cell_overview.png"); !st.ok()) {
    std::cerr << "cell-sim-view: " << st.message() << "\n";
    return 1;
  }
  std::cout << "wrote " << out << "/cell_overview.png\n";
  const cell::sim::RgbdImage top =
      s.RenderView(view, LookAt(center + Eigen::Vector3d(0.01, 0, 6.0), center));
  if (auto st = cell::sim::WriteColorPng(top, out + "/cell_top.png"); !st.ok()) {
    std::cerr << "cell-sim-view: " << st.message() << "\n";
    return 1;
  }
  std::cout << "wrote " << out << "/cell_top.png\n";
  return 0;
}
