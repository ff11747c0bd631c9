#include "services/common/core/config.h"

#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <functional>

#include "absl/strings/ascii.h"
#include "absl/strings/numbers.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_join.h"
#include "absl/strings/str_replace.h"
#include "absl/strings/str_split.h"
#include "services/common/core/status_macros.h"
#include "yaml-cpp/yaml.h"

namespace cell::common {
namespace {

// Checks `value` against `spec` and returns its canonical text form.
absl::StatusOr<std::string> Normalize(const OptionSpec& spec, const std::string& value,
                                      const std::string& origin) {
  auto bad = [&](const std::string& why) {
    return absl::InvalidArgumentError(
        absl::StrCat("config key '", spec.key, "' (", origin, "): value '", value, "' ", why));
  };
  switch (spec.type) {
    case OptionType::kString:
      if (value.empty() && !spec.allow_empty) return bad("must not be empty");
      return value;
    case OptionType::kInt: {
      int64_t v = 0;
      if (!absl::SimpleAtoi(value, &v)) return bad("is not an integer");
      if (v < spec.min || v > spec.max) {
        return bad(absl::StrCat("is outside [", static_cast<int64_t>(spec.min), ", ",
                                static_cast<int64_t>(spec.max), "]"));
      }
      return absl::StrCat(v);
    }
    case OptionType::kDouble: {
      double v = 0;
      if (!absl::SimpleAtod(value, &v) || !std::isfinite(v)) return bad("is not a finite number");
      if (v < spec.min || v > spec.max) {
        return bad(absl::StrCat("is outside [", spec.min, ", ", spec.max, "]"));
      }
      return value;
    }
    case OptionType::kBool: {
      const std::string low = absl::AsciiStrToLower(value);
      if (low == "true" || low == "1" || low == "yes" || low == "on") return std::string("true");
      if (low == "false" || low == "0" || low == "no" || low == "off") return std::string("false");
      return bad("is not true or false");
    }
    case OptionType::kEnum:
      for (const auto& c : spec.choices) {
        if (c == value) return value;
      }
      return bad(absl::StrCat("is not one of: ", absl::StrJoin(spec.choices, ", ")));
    case OptionType::kPath: {
      if (value.empty()) {
        if (spec.allow_empty) return value;
        return bad("must not be empty");
      }
      std::filesystem::path path(value);
      if (path.is_relative()) {
        // origin is "<file>" for file values, "flag ..." / "env ..." otherwise.
        const bool from_file =
            origin.rfind("flag ", 0) != 0 && origin.rfind("env ", 0) != 0 && origin != "default";
        const std::filesystem::path base = from_file ? std::filesystem::path(origin).parent_path()
                                                     : std::filesystem::current_path();
        path = base / path;
      }
      path = path.lexically_normal();
      std::error_code ec;
      if (spec.must_exist && !std::filesystem::exists(path, ec)) {
        return absl::InvalidArgumentError(absl::StrCat("config key '", spec.key, "' (", origin,
                                                       "): path '", path.string(),
                                                       "' does not exist"));
      }
      return path.string();
    }
    case OptionType::kAddress: {
      if (value.empty()) {
        if (spec.allow_empty) return value;
        return bad("must not be empty");
      }
      const absl::Status s = ValidateAddress(value);
      if (!s.ok()) return bad(std::string(s.message()));
      return value;
    }
  }
  return bad("has an unknown type");
}

// Flattens a YAML map into dotted keys. Only maps and scalars are configuration.
absl::Status Flatten(const YAML::Node& node, const std::string& prefix, const std::string& origin,
                     std::map<std::string, std::string>& out) {
  for (const auto& kv : node) {
    const std::string name = kv.first.as<std::string>();
    const std::string key = prefix.empty() ? name : absl::StrCat(prefix, ".", name);
    const YAML::Node& value = kv.second;
    if (value.IsMap()) {
      CELL_RETURN_IF_ERROR(Flatten(value, key, origin, out));
    } else if (value.IsScalar()) {
      out[key] = value.Scalar();
    } else if (value.IsNull()) {
      out[key] = "";
    } else {
      return absl::InvalidArgumentError(
          absl::StrCat("config key '", key, "' (", origin, "): expected a scalar value"));
    }
  }
  return absl::OkStatus();
}

}  // namespace

ConfigSchema& ConfigSchema::Add(OptionSpec spec) {
  CELL_DEMAND(Find(spec.key) == nullptr);
  options_.push_back(std::move(spec));
  return *this;
}

namespace {
OptionSpec Spec(std::string key, OptionType type, std::string default_value, std::string help) {
  OptionSpec spec;
  spec.key = std::move(key);
  spec.type = type;
  spec.default_value = std::move(default_value);
  spec.help = std::move(help);
  return spec;
}
}  // namespace

ConfigSchema& ConfigSchema::String(std::string key, std::string default_value, std::string help,
                                   bool allow_empty) {
  OptionSpec spec =
      Spec(std::move(key), OptionType::kString, std::move(default_value), std::move(help));
  spec.allow_empty = allow_empty;
  return Add(std::move(spec));
}

ConfigSchema& ConfigSchema::Int(std::string key, int64_t default_value, int64_t min, int64_t max,
                                std::string help) {
  OptionSpec spec =
      Spec(std::move(key), OptionType::kInt, absl::StrCat(default_value), std::move(help));
  spec.min = static_cast<double>(min);
  spec.max = static_cast<double>(max);
  return Add(std::move(spec));
}

ConfigSchema& ConfigSchema::Double(std::string key, double default_value, double min, double max,
                                   std::string help) {
  OptionSpec spec =
      Spec(std::move(key), OptionType::kDouble, absl::StrCat(default_value), std::move(help));
  spec.min = min;
  spec.max = max;
  return Add(std::move(spec));
}

ConfigSchema& ConfigSchema::Bool(std::string key, bool default_value, std::string help) {
  return Add(
      Spec(std::move(key), OptionType::kBool, default_value ? "true" : "false", std::move(help)));
}

ConfigSchema& ConfigSchema::Enum(std::string key, std::string default_value,
                                 std::vector<std::string> choices, std::string help) {
  OptionSpec spec =
      Spec(std::move(key), OptionType::kEnum, std::move(default_value), std::move(help));
  spec.choices = std::move(choices);
  return Add(std::move(spec));
}

ConfigSchema& ConfigSchema::Path(std::string key, std::string default_value, std::string help,
                                 bool allow_empty, bool must_exist) {
  OptionSpec spec =
      Spec(std::move(key), OptionType::kPath, std::move(default_value), std::move(help));
  spec.allow_empty = allow_empty;
  spec.must_exist = must_exist;
  return Add(std::move(spec));
}

ConfigSchema& ConfigSchema::Address(std::string key, std::string default_value, std::string help,
                                    bool allow_empty) {
  OptionSpec spec =
      Spec(std::move(key), OptionType::kAddress, std::move(default_value), std::move(help));
  spec.allow_empty = allow_empty;
  return Add(std::move(spec));
}

const OptionSpec* ConfigSchema::Find(const std::string& key) const {
  for (const auto& o : options_) {
    if (o.key == key) return &o;
  }
  return nullptr;
}

std::string FlagNameOf(const std::string& key) {
  return absl::StrCat("--", absl::StrReplaceAll(key, {{"_", "-"}, {".", "-"}}));
}

std::string EnvNameOf(const std::string& key) {
  return absl::StrCat("CELL_", absl::AsciiStrToUpper(absl::StrReplaceAll(key, {{".", "_"}})));
}

absl::Status ValidateAddress(const std::string& value) {
  const size_t colon = value.rfind(':');
  if (colon == std::string::npos || colon == 0) {
    return absl::InvalidArgumentError("is not host:port");
  }
  const std::string host = value.substr(0, colon);
  const std::string port = value.substr(colon + 1);
  int p = -1;
  if (!absl::SimpleAtoi(port, &p) || p < 0 || p > 65535) {
    return absl::InvalidArgumentError("has no port in [0, 65535]");
  }
  if (host.front() == '[') {
    if (host.back() != ']' || host.size() < 3) {
      return absl::InvalidArgumentError("has a malformed [IPv6] host");
    }
    return absl::OkStatus();
  }
  for (char c : host) {
    if (!(absl::ascii_isalnum(c) || c == '.' || c == '-' || c == '_')) {
      return absl::InvalidArgumentError(
          absl::StrCat("has a bad character '", std::string(1, c), "' in its host"));
    }
  }
  return absl::OkStatus();
}

absl::StatusOr<Config> LoadConfig(const ConfigSchema& schema, const ConfigSources& sources) {
  Config config;
  config.options_ = schema.options();
  for (const auto& o : schema.options()) {
    config.values_[o.key] = o.default_value;
    config.sources_[o.key] = "default";
  }
  auto check_required = [&]() -> absl::Status {
    for (const auto& o : schema.options()) {
      if (o.type == OptionType::kPath && !o.allow_empty && config.values_[o.key].empty()) {
        return absl::InvalidArgumentError(
            absl::StrCat("config key '", o.key,
                         "' is required (a path; set it in the config "
                         "file, ",
                         FlagNameOf(o.key), " or ", EnvNameOf(o.key), ")"));
      }
    }
    return absl::OkStatus();
  };
  auto apply = [&](const std::string& key, const std::string& value, const std::string& source,
                   const std::string& origin) -> absl::Status {
    const OptionSpec* spec = schema.Find(key);
    if (spec == nullptr) {
      std::vector<std::string> known;
      for (const auto& o : schema.options()) known.push_back(o.key);
      return absl::InvalidArgumentError(
          absl::StrCat("config key '", key, "' (", origin,
                       ") is not known; known keys: ", absl::StrJoin(known, ", ")));
    }
    CELL_ASSIGN_OR_RETURN(config.values_[key], Normalize(*spec, value, origin));
    config.sources_[key] = source;
    return absl::OkStatus();
  };

  if (sources.yaml_text.has_value()) {
    const std::string origin =
        sources.yaml_origin.empty() ? std::string("config file") : sources.yaml_origin;
    YAML::Node root;
    try {
      root = YAML::Load(*sources.yaml_text);
    } catch (const YAML::Exception& e) {
      return absl::InvalidArgumentError(absl::StrCat(origin, ": malformed YAML: ", e.what()));
    }
    if (!root.IsNull() && !root.IsMap()) {
      return absl::InvalidArgumentError(
          absl::StrCat(origin, ": the top level must be a map of keys to values"));
    }
    std::map<std::string, std::string> flat;
    if (root.IsMap()) CELL_RETURN_IF_ERROR(Flatten(root, "", origin, flat));
    // Unknown keys first: a misspelt key is the likelier mistake, and its message should not
    // hide behind a value error of another key.
    for (const auto& [key, value] : flat) {
      if (schema.Find(key) == nullptr) CELL_RETURN_IF_ERROR(apply(key, value, "file", origin));
    }
    for (const auto& [key, value] : flat) {
      CELL_RETURN_IF_ERROR(apply(key, value, "file", origin));
    }
  }
  for (const auto& o : schema.options()) {
    const std::string env_name = EnvNameOf(o.key);
    auto it = sources.env.find(env_name);
    if (it != sources.env.end()) {
      CELL_RETURN_IF_ERROR(apply(o.key, it->second, "env", absl::StrCat("env ", env_name)));
    }
  }
  for (const auto& [key, value] : sources.flags) {
    CELL_RETURN_IF_ERROR(apply(key, value, "flag", absl::StrCat("flag ", FlagNameOf(key))));
  }
  CELL_RETURN_IF_ERROR(check_required());
  return config;
}

const std::string& Config::GetString(const std::string& key) const {
  auto it = values_.find(key);
  CELL_DEMAND(it != values_.end());
  return it->second;
}

int64_t Config::GetInt(const std::string& key) const {
  int64_t v = 0;
  CELL_DEMAND(absl::SimpleAtoi(GetString(key), &v));
  return v;
}

double Config::GetDouble(const std::string& key) const {
  double v = 0;
  CELL_DEMAND(absl::SimpleAtod(GetString(key), &v));
  return v;
}

bool Config::GetBool(const std::string& key) const { return GetString(key) == "true"; }

const std::string& Config::SourceOf(const std::string& key) const {
  auto it = sources_.find(key);
  CELL_DEMAND(it != sources_.end());
  return it->second;
}

std::string Config::ToYaml() const {
  YAML::Node root(YAML::NodeType::Map);
  for (const auto& o : options_) {
    const std::vector<std::string> parts = absl::StrSplit(o.key, '.');
    // yaml-cpp nodes are handles; walk down creating maps.
    std::vector<YAML::Node> path{root};
    for (size_t i = 0; i + 1 < parts.size(); ++i) path.push_back(path.back()[parts[i]]);
    const std::string& v = values_.at(o.key);
    if (o.type == OptionType::kInt || o.type == OptionType::kDouble ||
        o.type == OptionType::kBool) {
      path.back()[parts.back()] = YAML::Load(v);
    } else {
      path.back()[parts.back()] = v;
    }
  }
  YAML::Emitter out;
  out << root;
  return out.c_str();
}

}  // namespace cell::common
