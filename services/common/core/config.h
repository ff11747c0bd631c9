#pragma once
// Service configuration: a declared schema, filled from defaults, a YAML file, CELL_* environment
// variables and command-line flags (in that order of precedence, later wins).
//
// Every key is declared in a ConfigSchema with its type, default and validation. Keys are flat
// or dotted ("mqtt.url" is `mqtt: {url: ...}` in YAML, flag --mqtt-url, env CELL_MQTT_URL).
// An unknown key in the file or a bad value anywhere is an INVALID_ARGUMENT naming the key and
// the value; the service then exits with code 2 before it listens (see services/common/grpc).
//
// Thread safety: ConfigSchema and Config are immutable after construction and safe to share.

#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "absl/status/statusor.h"

namespace cell::common {

enum class OptionType { kString, kInt, kDouble, kBool, kEnum, kAddress, kPath };

/// One declared configuration key.
struct OptionSpec {
  std::string key;  ///< "grpc_address" or "mqtt.url"
  OptionType type = OptionType::kString;
  std::string default_value;  ///< textual default, already valid
  std::string help;
  double min = 0;  ///< kInt/kDouble: inclusive range
  double max = 0;
  std::vector<std::string> choices;  ///< kEnum
  bool allow_empty = true;           ///< kString/kAddress/kPath: may the value be ""?
  bool must_exist = false;           ///< kPath: the file or folder must exist
};

class ConfigSchema {
 public:
  ConfigSchema& String(std::string key, std::string default_value, std::string help,
                       bool allow_empty = true);
  ConfigSchema& Int(std::string key, int64_t default_value, int64_t min, int64_t max,
                    std::string help);
  ConfigSchema& Double(std::string key, double default_value, double min, double max,
                       std::string help);
  ConfigSchema& Bool(std::string key, bool default_value, std::string help);
  ConfigSchema& Enum(std::string key, std::string default_value, std::vector<std::string> choices,
                     std::string help);
  /// A file or folder. A relative value from the config file is resolved against the file's
  /// folder; from a flag or env var, against the working directory. With `must_exist` the
  /// path must exist (a clear error names it otherwise); "" only when allow_empty.
  ConfigSchema& Path(std::string key, std::string default_value, std::string help,
                     bool allow_empty = false, bool must_exist = true);
  /// host:port with port in [0, 65535]; "" allowed when allow_empty (e.g. metrics off).
  ConfigSchema& Address(std::string key, std::string default_value, std::string help,
                        bool allow_empty = false);

  const std::vector<OptionSpec>& options() const { return options_; }
  const OptionSpec* Find(const std::string& key) const;

 private:
  ConfigSchema& Add(OptionSpec spec);
  std::vector<OptionSpec> options_;
};

/// Where values come from. Each map is key -> textual value; `env` holds the process
/// environment (only CELL_* names that match a declared key are used).
struct ConfigSources {
  std::optional<std::string> yaml_text;  ///< contents of the --config file, if any
  std::string yaml_origin;               ///< file name for messages
  std::map<std::string, std::string> env;
  std::map<std::string, std::string> flags;
};

class Config {
 public:
  /// Values must exist in the schema: asking for an undeclared key is a programmer error.
  const std::string& GetString(const std::string& key) const;
  int64_t GetInt(const std::string& key) const;
  double GetDouble(const std::string& key) const;
  bool GetBool(const std::string& key) const;

  /// Where the value of `key` came from: "default", "file", "env" or "flag".
  const std::string& SourceOf(const std::string& key) const;

  /// The effective configuration as YAML (nested by dots), for Admin.GetInfo and logs.
  std::string ToYaml() const;

 private:
  friend absl::StatusOr<Config> LoadConfig(const ConfigSchema&, const ConfigSources&);
  std::vector<OptionSpec> options_;
  std::map<std::string, std::string> values_;
  std::map<std::string, std::string> sources_;
};

/// Builds the effective configuration. INVALID_ARGUMENT names the key, the value and where it
/// came from when a key is unknown, a value has the wrong type or is out of range, or the YAML
/// is malformed.
absl::StatusOr<Config> LoadConfig(const ConfigSchema& schema, const ConfigSources& sources);

/// "mqtt.url" -> "--mqtt-url"; "grpc_address" -> "--grpc-address".
std::string FlagNameOf(const std::string& key);
/// "mqtt.url" -> "CELL_MQTT_URL".
std::string EnvNameOf(const std::string& key);

/// Parses "host:port" (IPv4, hostname or [IPv6]); INVALID_ARGUMENT otherwise.
absl::Status ValidateAddress(const std::string& value);

}  // namespace cell::common
