#pragma once
// Test fixture of the grasp service tests: the real motion service (the repo's humanoid and
// cell, MotionService behind a loopback CellServer on 127.0.0.1:0) and grasp services with the
// real GraspPlanner (the repo's part library, the humanoid's gripper, the model cache in a fresh
// temporary folder), each behind its own loopback server. Built once per test binary.
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "absl/strings/str_cat.h"
#include "cell/grasp/v1/grasp.grpc.pb.h"
#include "cell/motion/v1/motion.grpc.pb.h"
#include "gmock/gmock.h"
#include "prometheus/text_serializer.h"
#include "services/common/core/logging.h"
#include "services/common/grpc/client.h"
#include "services/common/grpc/server.h"
#include "services/common/model/shapes.h"
#include "services/grasp/grpc/grasp_service.h"
#include "services/grasp/grpc/test/convert_fixture.h"
#include "services/motion/grpc/motion_service.h"

namespace cell::grasp::test {

namespace mpb = ::cell::motion::v1;
using common::Call;
using ::testing::HasSubstr;

inline common::CallOptions Long() { return {std::chrono::milliseconds(300000)}; }

/// The value of the sample `name{labels}` (a line of its own, not a HELP or TYPE comment) in
/// Prometheus text, or -1 when absent.
inline double Sample(const std::string& text, const std::string& name_and_labels) {
  const std::string line = "\n" + name_and_labels + " ";
  const size_t at = text.find(line);
  if (at == std::string::npos) return -1;
  return std::strtod(text.c_str() + at + line.size(), nullptr);
}

/// A service behind a loopback server.
template <typename Service>
struct Served {
  std::shared_ptr<prometheus::Registry> registry = std::make_shared<prometheus::Registry>();
  common::ServerMetrics server_metrics{registry};
  common::ProcessInfo info;
  std::unique_ptr<Service> service;
  std::unique_ptr<common::CellServer> server;
  std::string error;

  template <typename Api>
  void Serve(const std::string& id) {
    info.service = id;
    auto started = common::CellServer::Start(
        "127.0.0.1:0", {common::Registered<Api>(service.get())}, &server_metrics, &info);
    if (!started.ok()) {
      error = started.status().ToString();
      return;
    }
    server = std::move(*started);
  }
  ~Served() {
    if (server != nullptr) server->Shutdown(std::chrono::system_clock::now());
  }
  std::string Scrape() const { return prometheus::TextSerializer().Serialize(registry->Collect()); }
};

/// Everything the tests share.
struct World {
  Served<motion::MotionService> motion;
  std::unique_ptr<mpb::MotionPlanner::Stub> motion_stub;
  Served<GraspService> grasp;  // reachability through `motion`
  std::unique_ptr<gpb::GraspPlanner::Stub> grasp_stub;
  Served<GraspService> orphan;  // its motion_address points nowhere
  std::unique_ptr<gpb::GraspPlanner::Stub> orphan_stub;
  std::string cache_dir;
  std::string error;

  static World& Get() {
    static World* world = [] {
      auto* w = new World;
      w->Build();
      return w;
    }();
    return *world;
  }

  static GraspServiceOptions Options(const std::string& motion_address) {
    GraspServiceOptions o;
    o.reachability.motion_address = motion_address;
    return o;
  }

  absl::StatusOr<std::unique_ptr<GraspPlanner>> Planner() const {
    const Models& m = Models::Get();
    GraspPlannerConfig config;
    config.parts_dir = Root() + "/sim/assets/parts";
    config.model_cache_dir = cache_dir;
    config.grippers = m.grippers;
    return GraspPlanner::Create(config, *m.cell);
  }

  void Build() {
    if (!common::SetupLogging("test", "warn", "text").ok()) error = "logging";
    const Models& m = Models::Get();
    if (!m.error.empty()) {
      error = m.error;
      return;
    }
    motion::MotionPlannerConfig mc;
    mc.urdf_path = Root() + "/sim/assets/robot/humanoid.urdf";
    mc.limits_path = Root() + "/sim/assets/robot/limits.yaml";
    mc.cell_path = Root() + "/sim/assets/cell/cell.yaml";
    mc.parts_path = Root() + "/sim/assets/parts";
    auto motion_planner = motion::MotionPlanner::Create(mc);
    if (!motion_planner.ok()) {
      error = motion_planner.status().ToString();
      return;
    }
    motion.service = std::make_unique<motion::MotionService>(*motion.registry);
    motion.service->Attach(std::move(*motion_planner));
    motion.Serve<mpb::MotionPlanner>("motion");
    if (!motion.error.empty()) {
      error = motion.error;
      return;
    }
    motion_stub = mpb::MotionPlanner::NewStub(common::MakeChannel(motion.server->address()));

    cache_dir =
        (std::filesystem::temp_directory_path() / absl::StrCat("cell-grasp-grpc-test-", getpid()))
            .string();
    std::filesystem::remove_all(cache_dir);
    std::filesystem::create_directories(cache_dir);
    for (auto [served, address] : {std::pair{&grasp, motion.server->address()},
                                   std::pair{&orphan, std::string("127.0.0.1:1")}}) {
      auto planner = Planner();
      if (!planner.ok()) {
        error = planner.status().ToString();
        return;
      }
      served->service = std::make_unique<GraspService>(*served->registry, Options(address));
      served->service->Attach(std::move(*planner),
                              std::make_unique<model::CellDescription>(*m.cell));
      served->template Serve<gpb::GraspPlanner>("grasp");
      if (!served->error.empty()) {
        error = served->error;
        return;
      }
    }
    grasp_stub = gpb::GraspPlanner::NewStub(common::MakeChannel(grasp.server->address()));
    orphan_stub = gpb::GraspPlanner::NewStub(common::MakeChannel(orphan.server->address()));
  }
};

/// The robot at the bin station: X_W_base of the station, the arm at "bin_view".
struct BinStation {
  Eigen::Isometry3d X_W_base = Eigen::Isometry3d::Identity();
  Eigen::Isometry3d X_B_bin = Eigen::Isometry3d::Identity();
  Eigen::VectorXd q;  ///< every actuated joint

  static BinStation Get() {
    const Models& m = Models::Get();
    BinStation s;
    s.X_W_base = m.cell->FindStation("bin")->X_W_base;
    s.X_B_bin = s.X_W_base.inverse() * m.cell->bin.X_W_bin;
    s.q = m.robot->named_poses().at("bin_view");
    return s;
  }

  cpb::JointState Start() const {
    cpb::JointState state;
    const auto& names = Models::Get().robot->actuated_joints();
    for (size_t i = 0; i < names.size(); ++i) {
      state.add_names(names[i]);
      state.add_positions(q[static_cast<int>(i)]);
    }
    return state;
  }

  mpb::PlanningScene Scene() const {
    mpb::PlanningScene scene;
    PoseToProto(X_W_base, scene.mutable_x_world_base());
    return scene;
  }
};

/// A bracket lying flat at (x, y) of the bin (turned by yaw), its upward mesh vertices
/// (label 1) and a 1 cm grid of the bin floor (label 0) as the scene cloud; gripper, bin,
/// start state and scene of the bin station.
inline gpb::PlanGraspsRequest BracketInBin(double x, double y, double yaw, double sink = 0.0) {
  const Models& m = Models::Get();
  const BinStation station = BinStation::Get();
  const model::CellDescription& cell = *m.cell;
  gpb::PlanGraspsRequest r;
  const Eigen::Isometry3d X_B_P = station.X_B_bin * Eigen::Translation3d(x, y, -sink) *
                                  Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ());
  ppb::PartInstance* part = r.add_parts();
  part->set_instance_id("f1-i1");
  part->set_cloud_label(1);
  part->set_part_type("bracket");
  PoseToProto(X_B_P, part->mutable_x_base_part());
  part->set_pickability(0.9);
  part->set_rejection(ppb::INSTANCE_REJECTION_NONE);
  part->set_position_stddev(0.0005);
  part->set_rotation_stddev(0.005);

  SceneCloud cloud;
  auto mesh = model::LoadMesh(m.parts->Find("bracket")->mesh_ply);
  if (mesh.ok()) {
    for (size_t i = 0; i < mesh->vertices.size(); ++i) {
      if (!mesh->normals.empty() && mesh->normals[i].z() < 0.3f) continue;
      const Eigen::Vector3d p = X_B_P * mesh->vertices[i].cast<double>();
      if ((station.X_B_bin.inverse() * p).z() < 0) continue;
      cloud.points.push_back(p.cast<float>());
      cloud.labels.push_back(1);
    }
  }
  const Eigen::Vector3d& size = cell.bin.inner_size;
  for (double bx = -size.x() / 2 + 0.01; bx < size.x() / 2; bx += 0.01) {
    for (double by = -size.y() / 2 + 0.01; by < size.y() / 2; by += 0.01) {
      const Eigen::Vector3d p_P = X_B_P.inverse() * (station.X_B_bin * Eigen::Vector3d(bx, by, 0));
      if (std::abs(p_P.x()) < 0.1 && std::abs(p_P.y()) < 0.04) continue;  // under the part
      cloud.points.push_back((station.X_B_bin * Eigen::Vector3d(bx, by, 0)).cast<float>());
      cloud.labels.push_back(0);
    }
  }
  SceneCloudToProto(cloud, r.mutable_scene_cloud());
  r.mutable_gripper()->set_gripper_id("parallel_90");
  Bin bin;
  bin.X_B_bin = station.X_B_bin;
  bin.inner_size = size;
  bin.wall_thickness = cell.bin.wall_thickness;
  bin.wall_clearance = 0.002;
  BinToProto(bin, r.mutable_bin());
  r.set_station_id("bin");
  *r.mutable_start() = station.Start();
  *r.mutable_scene() = station.Scene();
  r.mutable_options()->set_max_grasps(5);
  r.mutable_options()->set_max_rejected_reported(50);
  return r;
}

inline Eigen::Isometry3d FromProto(const cpb::Pose& pose) {
  auto X = PoseFromProto(pose, "pose");
  EXPECT_TRUE(X.ok()) << X.status();
  return X.value_or(Eigen::Isometry3d::Identity());
}

}  // namespace cell::grasp::test
