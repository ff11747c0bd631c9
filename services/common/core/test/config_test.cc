#include "services/common/core/config.h"

#include <filesystem>

#include "gmock/gmock.h"
#include "gtest/gtest.h"

namespace cell::common {
namespace {

using ::testing::HasSubstr;

ConfigSchema TestSchema() {
  ConfigSchema s;
  s.Address("grpc_address", "127.0.0.1:50052", "listen address")
      .Address("metrics_address", "127.0.0.1:9102", "metrics", /*allow_empty=*/true)
      .Int("workers", 2, 1, 16, "threads")
      .Double("timeout_s", 1.5, 0.0, 60.0, "timeout")
      .Bool("verbose", false, "verbose")
      .Enum("log_level", "info", {"debug", "info", "warn"}, "level")
      .String("mqtt.url", "tcp://127.0.0.1:1883", "broker", /*allow_empty=*/false);
  return s;
}

TEST(ConfigTest, DefaultsApplyWithoutSources) {
  const ConfigSchema schema = TestSchema();
  auto config = LoadConfig(schema, {});
  ASSERT_TRUE(config.ok()) << config.status();
  EXPECT_EQ(config->GetString("grpc_address"), "127.0.0.1:50052");
  EXPECT_EQ(config->GetInt("workers"), 2);
  EXPECT_DOUBLE_EQ(config->GetDouble("timeout_s"), 1.5);
  EXPECT_FALSE(config->GetBool("verbose"));
  EXPECT_EQ(config->SourceOf("workers"), "default");
}

TEST(ConfigTest, FileThenEnvThenFlagsOverride) {
  const ConfigSchema schema = TestSchema();
  ConfigSources src;
  src.yaml_text = "workers: 4\ntimeout_s: 2.5\nmqtt:\n  url: tcp://broker:1883\n";
  src.env = {{"CELL_WORKERS", "8"}, {"CELL_UNRELATED", "x"}};
  src.flags = {{"timeout_s", "9"}};
  auto config = LoadConfig(schema, src);
  ASSERT_TRUE(config.ok()) << config.status();
  EXPECT_EQ(config->GetInt("workers"), 8);
  EXPECT_EQ(config->SourceOf("workers"), "env");
  EXPECT_DOUBLE_EQ(config->GetDouble("timeout_s"), 9.0);
  EXPECT_EQ(config->SourceOf("timeout_s"), "flag");
  EXPECT_EQ(config->GetString("mqtt.url"), "tcp://broker:1883");
  EXPECT_EQ(config->SourceOf("mqtt.url"), "file");
}

TEST(ConfigTest, UnknownFileKeyIsRejectedByName) {
  const ConfigSchema schema = TestSchema();
  ConfigSources src;
  src.yaml_text = "workers: 4\nwrokers: 5\n";
  src.yaml_origin = "perception.yaml";
  auto config = LoadConfig(schema, src);
  ASSERT_EQ(config.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_THAT(config.status().message(), HasSubstr("'wrokers'"));
  EXPECT_THAT(config.status().message(), HasSubstr("perception.yaml"));
}

TEST(ConfigTest, UnknownNestedKeyIsRejectedWithItsDottedName) {
  const ConfigSchema schema = TestSchema();
  ConfigSources src;
  src.yaml_text = "mqtt:\n  uri: tcp://x:1\n";
  auto config = LoadConfig(schema, src);
  ASSERT_EQ(config.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_THAT(config.status().message(), HasSubstr("'mqtt.uri'"));
}

struct BadValue {
  std::string yaml;
  std::string key;
  std::string why;
};

class ConfigBadValueTest : public ::testing::TestWithParam<BadValue> {};

TEST_P(ConfigBadValueTest, IsRejectedNamingKeyAndValue) {
  const ConfigSchema schema = TestSchema();
  ConfigSources src;
  src.yaml_text = GetParam().yaml;
  auto config = LoadConfig(schema, src);
  ASSERT_EQ(config.status().code(), absl::StatusCode::kInvalidArgument) << GetParam().yaml;
  EXPECT_THAT(config.status().message(), HasSubstr("'" + GetParam().key + "'"));
  EXPECT_THAT(config.status().message(), HasSubstr(GetParam().why));
}

INSTANTIATE_TEST_SUITE_P(
    Values, ConfigBadValueTest,
    ::testing::Values(BadValue{"workers: many", "workers", "not an integer"},
                      BadValue{"workers: 17", "workers", "outside [1, 16]"},
                      BadValue{"timeout_s: nan", "timeout_s", "finite"},
                      BadValue{"timeout_s: -1", "timeout_s", "outside"},
                      BadValue{"verbose: maybe", "verbose", "true or false"},
                      BadValue{"log_level: loud", "log_level", "one of: debug, info, warn"},
                      BadValue{"grpc_address: localhost", "grpc_address", "host:port"},
                      BadValue{"grpc_address: 127.0.0.1:70000", "grpc_address", "65535"},
                      BadValue{"grpc_address: ''", "grpc_address", "empty"},
                      BadValue{"mqtt:\n  url: ''", "mqtt.url", "empty"},
                      BadValue{"workers: [1, 2]", "workers", "scalar"}));

TEST(ConfigTest, BadEnvValueNamesTheVariable) {
  const ConfigSchema schema = TestSchema();
  ConfigSources src;
  src.env = {{"CELL_WORKERS", "0"}};
  auto config = LoadConfig(schema, src);
  ASSERT_EQ(config.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_THAT(config.status().message(), HasSubstr("CELL_WORKERS"));
}

TEST(ConfigTest, MalformedYamlIsInvalidArgument) {
  const ConfigSchema schema = TestSchema();
  ConfigSources src;
  src.yaml_text = "workers: [1,\n";
  EXPECT_EQ(LoadConfig(schema, src).status().code(), absl::StatusCode::kInvalidArgument);
  src.yaml_text = "- a\n- b\n";
  EXPECT_EQ(LoadConfig(schema, src).status().code(), absl::StatusCode::kInvalidArgument);
}

TEST(ConfigTest, EmptyFileAndEmptyMetricsAddressAreFine) {
  const ConfigSchema schema = TestSchema();
  ConfigSources src;
  src.yaml_text = "";
  ASSERT_TRUE(LoadConfig(schema, src).ok());
  src.yaml_text = "metrics_address: ''";
  auto config = LoadConfig(schema, src);
  ASSERT_TRUE(config.ok()) << config.status();
  EXPECT_EQ(config->GetString("metrics_address"), "");
}

TEST(ConfigTest, NamesOfFlagsAndEnvVars) {
  EXPECT_EQ(FlagNameOf("grpc_address"), "--grpc-address");
  EXPECT_EQ(FlagNameOf("mqtt.url"), "--mqtt-url");
  EXPECT_EQ(EnvNameOf("mqtt.url"), "CELL_MQTT_URL");
  EXPECT_EQ(EnvNameOf("log_level"), "CELL_LOG_LEVEL");
}

TEST(ConfigTest, AddressValidation) {
  EXPECT_TRUE(ValidateAddress("127.0.0.1:0").ok());
  EXPECT_TRUE(ValidateAddress("robot-sim:50060").ok());
  EXPECT_TRUE(ValidateAddress("[::1]:50051").ok());
  EXPECT_FALSE(ValidateAddress(":50051").ok());
  EXPECT_FALSE(ValidateAddress("host:port").ok());
  EXPECT_FALSE(ValidateAddress("ho st:1").ok());
  EXPECT_FALSE(ValidateAddress("[::1:1").ok());
}

TEST(ConfigTest, EffectiveConfigRoundTripsThroughYaml) {
  const ConfigSchema schema = TestSchema();
  ConfigSources src;
  src.flags = {{"workers", "3"}, {"mqtt.url", "tcp://b:1"}};
  auto config = LoadConfig(schema, src);
  ASSERT_TRUE(config.ok());
  ConfigSources again;
  again.yaml_text = config->ToYaml();
  auto reloaded = LoadConfig(schema, again);
  ASSERT_TRUE(reloaded.ok()) << reloaded.status() << "\n" << *again.yaml_text;
  EXPECT_EQ(reloaded->GetInt("workers"), 3);
  EXPECT_EQ(reloaded->GetString("mqtt.url"), "tcp://b:1");
  EXPECT_EQ(reloaded->GetString("grpc_address"), "127.0.0.1:50052");
}

}  // namespace
}  // namespace cell::common

namespace cell::common {
namespace {

TEST(ConfigPathTest, RelativeFileValuesResolveAgainstTheFileFolder) {
  const std::string dir = ::testing::TempDir();
  ConfigSchema schema;
  schema.Path("urdf", "", "robot").Path("log_dir", "", "logs", true, false);
  ConfigSources src;
  src.yaml_origin = dir + "/cfg/robot.yaml";
  src.yaml_text = "urdf: ../\nlog_dir: logs\n";
  auto config = LoadConfig(schema, src);
  ASSERT_TRUE(config.ok()) << config.status();
  EXPECT_EQ(config->GetString("log_dir"),
            std::filesystem::path(dir + "/cfg/logs").lexically_normal().string());
}

TEST(ConfigPathTest, MissingRequiredOrNonexistentPathsAreRejectedByName) {
  ConfigSchema schema;
  schema.Path("urdf", "", "robot");
  auto missing = LoadConfig(schema, {});
  ASSERT_EQ(missing.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_THAT(missing.status().message(), HasSubstr("'urdf' is required"));
  ConfigSources src;
  src.flags = {{"urdf", "/no/such/robot.urdf"}};
  auto absent = LoadConfig(schema, src);
  ASSERT_EQ(absent.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_THAT(absent.status().message(), HasSubstr("/no/such/robot.urdf"));
}

}  // namespace
}  // namespace cell::common
