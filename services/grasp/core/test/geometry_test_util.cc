// Fixtures of the geometry module's tests (geometry_test_util.h).
#include "services/grasp/core/test/geometry_test_util.h"

#include <gtest/gtest.h>

#include <cstdlib>

#include "services/grasp/core/gripper.h"

namespace cell::grasp::testing {

std::string SourceDir() {
  const char* r = std::getenv("CELL_SOURCE_DIR");
  return r ? r : ".";
}

std::unique_ptr<model::RobotModel> LoadRobot() {
  absl::StatusOr<model::RobotModel> robot =
      model::RobotModel::Load(SourceDir() + "/sim/assets/robot/humanoid.urdf",
                              SourceDir() + "/sim/assets/robot/limits.yaml");
  EXPECT_TRUE(robot.ok()) << robot.status();
  if (!robot.ok()) return nullptr;
  return std::make_unique<model::RobotModel>(*std::move(robot));
}

Gripper RobotGripper() {
  static const Gripper* gripper = [] {
    std::unique_ptr<model::RobotModel> robot = LoadRobot();
    if (robot == nullptr) return new Gripper();
    absl::StatusOr<Gripper> g = GripperFromRobot(*robot);
    EXPECT_TRUE(g.ok()) << g.status();
    return new Gripper(g.ok() ? *g : Gripper());
  }();
  return *gripper;
}

const model::PartLibrary& Parts() {
  static const model::PartLibrary* parts = [] {
    absl::StatusOr<model::PartLibrary> lib =
        model::PartLibrary::Load(SourceDir() + "/sim/assets/parts");
    EXPECT_TRUE(lib.ok()) << lib.status();
    return new model::PartLibrary(lib.ok() ? *std::move(lib) : model::PartLibrary());
  }();
  return *parts;
}

const model::PartType& Bracket() {
  static const model::PartType empty;
  const model::PartType* bracket = Parts().Find("bracket");
  EXPECT_NE(bracket, nullptr);
  return bracket ? *bracket : empty;
}

const model::TriangleMesh& BracketMesh() {
  static const model::TriangleMesh* mesh = [] {
    absl::StatusOr<model::TriangleMesh> m = model::LoadMesh(Bracket().mesh_ply);
    EXPECT_TRUE(m.ok()) << m.status();
    return new model::TriangleMesh(m.ok() ? *std::move(m) : model::TriangleMesh());
  }();
  return *mesh;
}

model::TriangleMesh BoxMesh(const Eigen::Vector3d& size) {
  model::Shape box;
  box.type = model::ShapeType::kBox;
  box.size = size;
  absl::StatusOr<model::TriangleMesh> mesh = model::Tessellate(box);
  EXPECT_TRUE(mesh.ok()) << mesh.status();
  return mesh.ok() ? *std::move(mesh) : model::TriangleMesh();
}

Eigen::Isometry3d TcpPose(const Eigen::Vector3d& p, const Eigen::Vector3d& approach,
                          const Eigen::Vector3d& closing) {
  const Eigen::Vector3d z = approach.normalized();
  const Eigen::Vector3d y = (closing - closing.dot(z) * z).normalized();
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.linear() << y.cross(z), y, z;
  X.translation() = p;
  return X;
}

Eigen::Matrix3d Rz(double angle) {
  return Eigen::AngleAxisd(angle, Eigen::Vector3d::UnitZ()).toRotationMatrix();
}

}  // namespace cell::grasp::testing
