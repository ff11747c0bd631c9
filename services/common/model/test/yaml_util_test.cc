#include "services/common/model/yaml_util.h"

#include <gtest/gtest.h>

#include <random>

namespace cell::model {
namespace {

TEST(YamlUtilTest, ReadsPosesWithUrdfRpy) {
  const YAML::Node n = YAML::Load("{xyz: [1, 2, 3], rpy: [0, 0, 1.5707963267948966]}");
  absl::StatusOr<Eigen::Isometry3d> X = ReadPose(n, "p");
  ASSERT_TRUE(X.ok()) << X.status();
  EXPECT_LT((X->translation() - Eigen::Vector3d(1, 2, 3)).norm(), 1e-12);
  EXPECT_LT((X->linear() * Eigen::Vector3d::UnitX() - Eigen::Vector3d::UnitY()).norm(), 1e-12);
  // R = Rz(yaw) Ry(pitch) Rx(roll): roll first about the fixed x axis.
  const Eigen::Matrix3d R = RpyToRotation(Eigen::Vector3d(M_PI / 2, 0, M_PI / 2));
  EXPECT_LT((R * Eigen::Vector3d::UnitY() - Eigen::Vector3d::UnitZ()).norm(), 1e-12);
  EXPECT_LT((R * Eigen::Vector3d::UnitX() - Eigen::Vector3d::UnitY()).norm(), 1e-12);
}

TEST(YamlUtilTest, RpyRoundTripIncludingGimbalLock) {
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> u(-M_PI, M_PI);
  for (int i = 0; i < 200; ++i) {
    const Eigen::Vector3d rpy(u(rng), u(rng) / 2, u(rng));
    const Eigen::Matrix3d R = RpyToRotation(rpy);
    EXPECT_LT((RpyToRotation(RotationToRpy(R)) - R).norm(), 1e-9);
  }
  for (double pitch : {M_PI / 2, -M_PI / 2}) {
    const Eigen::Matrix3d R = RpyToRotation(Eigen::Vector3d(0.3, pitch, -1.1));
    EXPECT_LT((RpyToRotation(RotationToRpy(R)) - R).norm(), 1e-9);
  }
}

TEST(YamlUtilTest, ErrorsNameTheKeyPathAndLine) {
  const YAML::Node n = YAML::Load("a:\n  b: [1, 2]\n  c: x\n");
  absl::Status s = ReadVector3(n["a"]["b"], "a.b").status();
  EXPECT_EQ(s.code(), absl::StatusCode::kInvalidArgument);
  EXPECT_NE(s.message().find("a.b: expected 3 numbers"), std::string::npos) << s;
  EXPECT_NE(s.message().find("line 2"), std::string::npos) << s;
  s = ReadDouble(n["a"]["c"], "a.c").status();
  EXPECT_NE(s.message().find("a.c: expected a number, got 'x'"), std::string::npos) << s;
  s = Required(n["a"], "a", "d").status();
  EXPECT_NE(s.message().find("a.d: missing"), std::string::npos) << s;
  s = CheckKeys(n["a"], "a", {"b"});
  EXPECT_NE(s.message().find("a.c: unknown key"), std::string::npos) << s;
  s = ReadPose(YAML::Load("{xyz: [0, 0, 0], rot: [1, 2, 3]}"), "pose").status();
  EXPECT_NE(s.message().find("pose.rot: unknown key"), std::string::npos) << s;
  s = ReadPositive(YAML::Load("-2"), "k").status();
  EXPECT_NE(s.message().find("k: must be > 0"), std::string::npos) << s;
  EXPECT_EQ(Index(Child("solids[3]", "shapes"), 0), "solids[3].shapes[0]");
}

TEST(YamlUtilTest, FileErrors) {
  EXPECT_EQ(LoadYamlFile("/nonexistent.yaml").status().code(), absl::StatusCode::kNotFound);
}

}  // namespace
}  // namespace cell::model
