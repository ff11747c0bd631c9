#pragma once
// Shared pieces of the grasp adapter's tests: the repo's part library, cell description and the
// humanoid's gripper (read from its URDF), and valid PlanGrasps / PlanPlacement requests that
// each test then breaks in one place.
#include <cstdlib>
#include <cstring>
#include <limits>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "cell/grasp/v1/grasp.pb.h"
#include "gtest/gtest.h"
#include "services/common/model/cell_description.h"
#include "services/common/model/part_library.h"
#include "services/common/model/robot_model.h"
#include "services/grasp/core/gripper.h"
#include "services/grasp/grpc/convert.h"

namespace cell::grasp::test {

namespace cpb = ::cell::common::v1;
namespace gpb = ::cell::grasp::v1;
namespace ppb = ::cell::perception::v1;

inline constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

inline std::string Root() {
  const char* dir = std::getenv("CELL_SOURCE_DIR");
  return dir != nullptr ? dir : ".";
}

/// The models every conversion checks against, loaded once.
struct Models {
  std::unique_ptr<model::PartLibrary> parts;
  std::unique_ptr<model::CellDescription> cell;
  std::unique_ptr<model::RobotModel> robot;
  std::map<std::string, Gripper> grippers;
  std::string error;

  static const Models& Get() {
    static const Models* models = [] {
      auto* m = new Models;
      auto parts = model::PartLibrary::Load(Root() + "/sim/assets/parts");
      auto cell = model::LoadCellDescription(Root() + "/sim/assets/cell/cell.yaml");
      auto robot = model::RobotModel::Load(Root() + "/sim/assets/robot/humanoid.urdf",
                                           Root() + "/sim/assets/robot/limits.yaml");
      if (!parts.ok() || !cell.ok() || !robot.ok()) {
        m->error = parts.status().ToString() + cell.status().ToString() + robot.status().ToString();
        return m;
      }
      m->parts = std::make_unique<model::PartLibrary>(std::move(*parts));
      m->cell = std::make_unique<model::CellDescription>(std::move(*cell));
      m->robot = std::make_unique<model::RobotModel>(std::move(*robot));
      auto gripper = GripperFromRobot(*m->robot);
      if (!gripper.ok()) {
        m->error = gripper.status().ToString();
        return m;
      }
      m->grippers[gripper->name] = *gripper;
      return m;
    }();
    return *models;
  }

  ConvertContext Context() const { return {parts.get(), &grippers, cell.get()}; }
};

inline void SetPose(cpb::Pose* pose, double x, double y, double z) {
  pose->mutable_translation()->set_x(x);
  pose->mutable_translation()->set_y(y);
  pose->mutable_translation()->set_z(z);
  pose->mutable_rotation()->set_w(1);
}

/// Points packed as PointCloud.xyz.
inline std::string Floats(const std::vector<float>& v) {
  std::string s(4 * v.size(), '\0');
  std::memcpy(s.data(), v.data(), s.size());
  return s;
}

inline std::string Labels(const std::vector<uint32_t>& v) {
  std::string s(4 * v.size(), '\0');
  std::memcpy(s.data(), v.data(), s.size());
  return s;
}

inline ppb::PartInstance Part(const std::string& id, uint32_t label, double x) {
  ppb::PartInstance p;
  p.set_instance_id(id);
  p.set_cloud_label(label);
  p.set_part_type("bracket");
  SetPose(p.mutable_x_base_part(), x, 0.0, 0.02);
  p.set_pickability(0.8);
  p.set_rejection(ppb::INSTANCE_REJECTION_NONE);
  p.set_position_stddev(0.001);
  p.set_rotation_stddev(0.01);
  return p;
}

/// Two brackets in a bin in front of the robot, a three-point cloud, the configured gripper.
inline gpb::PlanGraspsRequest GoodGraspsRequest() {
  gpb::PlanGraspsRequest r;
  *r.add_parts() = Part("f1-i1", 1, 0.55);
  *r.add_parts() = Part("f1-i2", 2, 0.70);
  r.mutable_parts(1)->set_rejection(ppb::INSTANCE_REJECTION_OCCLUDED);
  r.add_target_instance_ids("f1-i1");
  cpb::PointCloud* cloud = r.mutable_scene_cloud();
  cloud->set_frame("base");
  cloud->set_num_points(3);
  cloud->set_xyz(Floats({0.55f, 0.0f, 0.03f, 0.7f, 0.0f, 0.03f, 0.6f, 0.1f, 0.0f}));
  cloud->set_labels(Labels({1, 2, 0}));
  r.mutable_gripper()->set_gripper_id("parallel_90");
  gpb::BinModel* bin = r.mutable_bin();
  SetPose(bin->mutable_x_base_bin(), 0.6, 0.0, 0.0);
  bin->mutable_inner_size()->set_x(0.4);
  bin->mutable_inner_size()->set_y(0.6);
  bin->mutable_inner_size()->set_z(0.2);
  bin->set_wall_thickness(0.004);
  bin->set_wall_clearance(0.003);
  r.set_station_id("bin");
  r.mutable_start()->add_names("waist_yaw");
  r.mutable_start()->add_positions(0.0);
  SetPose(r.mutable_scene()->mutable_x_world_base(), 1.6, 1.3, 0.0);
  gpb::GraspOptions* o = r.mutable_options();
  o->set_max_grasps(5);
  o->set_min_score(0.3);
  o->set_model_free_fallback(true);
  o->set_approach_distance(0.07);
  o->set_lift_height(0.1);
  o->set_max_rejected_reported(8);
  return r;
}

/// A held bracket into the cell's fixture.
inline gpb::PlanPlacementRequest GoodPlacementRequest() {
  gpb::PlanPlacementRequest r;
  r.set_part_type("bracket");
  SetPose(r.mutable_x_tcp_part(), 0.0, 0.0, 0.03);
  r.set_grasp_width(0.0435);
  r.mutable_fixture()->set_fixture_id("fixture");
  SetPose(r.mutable_fixture()->mutable_x_base_fixture(), 0.6, -0.2, 0.1);
  r.mutable_gripper()->set_gripper_id("parallel_90");
  SetPose(r.mutable_scene()->mutable_x_world_base(), 1.6, 1.3, 0.0);
  r.mutable_options()->set_approach_distance(0.05);
  r.mutable_options()->set_retreat_distance(0.07);
  r.mutable_options()->set_release_margin(0.008);
  return r;
}

/// The configured gripper as a full model.
inline gpb::GripperModel RobotGripperModel() {
  gpb::GripperModel m;
  GripperToProto(Models::Get().grippers.begin()->second, &m);
  return m;
}

}  // namespace cell::grasp::test
