// The grippers file of the configuration: a valid gripper loads with every value, typos and
// invalid geometry are refused naming the key path.
#include "services/grasp/grpc/gripper_file.h"

#include <unistd.h>

#include <filesystem>
#include <fstream>

#include "absl/strings/str_cat.h"
#include "gmock/gmock.h"
#include "gtest/gtest.h"

namespace cell::grasp::test {
namespace {

using ::testing::HasSubstr;

constexpr const char* kGripper = R"(grippers:
  - name: parallel_85
    width_min: 0.002
    width_max: 0.085
    force_max: 100
    speed_max: 0.1
    x_flange_tcp: {xyz: [0, 0, 0.15]}
    palm: [{type: box, size: [0.06, 0.12, 0.06], pose: {xyz: [0, 0, -0.08]}}]
    finger: [{type: box, size: [0.02, 0.01, 0.05], pose: {xyz: [0, 0.005, -0.01]}}]
    pad_length: 0.05
    pad_width: 0.02
)";

std::string Write(const std::string& name, const std::string& text) {
  const std::filesystem::path path = std::filesystem::temp_directory_path() /
                                     absl::StrCat("cell-grasp-", name, "-", getpid(), ".yaml");
  std::ofstream(path) << text;
  return path.string();
}

TEST(GripperFileTest, AGripperLoadsWithEveryValue) {
  const std::string path = Write("grippers-ok", kGripper);
  auto grippers = LoadGrippersFile(path);
  std::filesystem::remove(path);
  ASSERT_TRUE(grippers.ok()) << grippers.status();
  ASSERT_EQ(grippers->size(), 1u);
  const Gripper& g = grippers->front();
  EXPECT_EQ(g.name, "parallel_85");
  EXPECT_DOUBLE_EQ(g.width_min, 0.002);
  EXPECT_DOUBLE_EQ(g.width_max, 0.085);
  EXPECT_DOUBLE_EQ(g.force_max, 100);
  EXPECT_DOUBLE_EQ(g.speed_max, 0.1);
  EXPECT_DOUBLE_EQ(g.X_flange_tcp.translation().z(), 0.15);
  ASSERT_EQ(g.palm.size(), 1u);
  ASSERT_EQ(g.finger.size(), 1u);
  EXPECT_DOUBLE_EQ(g.finger[0].shape.size.z(), 0.05);
  EXPECT_DOUBLE_EQ(g.pad_length, 0.05);
  EXPECT_DOUBLE_EQ(g.pad_center_z, -0.01);  // the first finger shape's centre
  EXPECT_DOUBLE_EQ(g.friction_coefficient, 0);
}

TEST(GripperFileTest, MistakesNameTheKey) {
  const std::string base = kGripper;
  const std::pair<std::string, std::string> cases[] = {
      {base + "    pad_centre_z: 0.1\n", "grippers[0]"},                      // typo
      {absl::StrCat(base, base.substr(base.find("  - "))), "defined twice"},  // same name
      {std::string("grippers: {}\n"), "expected a list"},
  };
  int i = 0;
  for (const auto& [text, fragment] : cases) {
    const std::string path = Write(absl::StrCat("grippers-bad", i++), text);
    auto grippers = LoadGrippersFile(path);
    std::filesystem::remove(path);
    ASSERT_FALSE(grippers.ok()) << text;
    EXPECT_EQ(grippers.status().code(), absl::StatusCode::kInvalidArgument) << grippers.status();
    EXPECT_THAT(std::string(grippers.status().message()), HasSubstr(fragment));
  }
  std::string stroke = base;
  stroke.replace(stroke.find("width_max: 0.085"), 16, "width_max: 0.001");
  const std::string path = Write("grippers-stroke", stroke);
  auto grippers = LoadGrippersFile(path);
  std::filesystem::remove(path);
  ASSERT_FALSE(grippers.ok());
  EXPECT_THAT(std::string(grippers.status().message()), HasSubstr("grippers[0].width_max"));
  EXPECT_EQ(LoadGrippersFile("/nonexistent/grippers.yaml").status().code(),
            absl::StatusCode::kNotFound);
}

}  // namespace
}  // namespace cell::grasp::test
