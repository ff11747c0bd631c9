#include "services/common/core/command_line.h"

#include <fstream>
#include <iostream>
#include <map>
#include <sstream>

#include "CLI/CLI.hpp"
#include "absl/strings/match.h"
#include "absl/strings/str_cat.h"

namespace cell::common {

ServiceCommandLine ParseServiceCommandLine(int argc, const char* const* argv,
                                           const std::string& program,
                                           const std::string& description,
                                           const ConfigSchema& schema,
                                           const char* const* environ_vars) {
  ServiceCommandLine result;
  CLI::App app(description, program);
  app.set_version_flag("--version", std::string(CELL_VERSION));
  app.add_option("--config", result.config_path,
                 "YAML configuration file (keys as below; flags and CELL_* env vars override it)")
      ->check(CLI::ExistingFile);
  std::map<std::string, std::string> values;
  std::map<std::string, CLI::Option*> options;
  for (const auto& o : schema.options()) {
    std::string help = absl::StrCat(o.help, " [env ", EnvNameOf(o.key), "]");
    CLI::Option* opt = app.add_option(FlagNameOf(o.key), values[o.key], help);
    if (!o.default_value.empty()) opt->default_str(o.default_value);
    if (o.type == OptionType::kEnum) {
      std::string list;
      for (const auto& c : o.choices) list += (list.empty() ? "" : "|") + c;
      opt->type_name(list);
    }
    options[o.key] = opt;
  }
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    result.exit_code = app.exit(e) == 0 ? 0 : 2;
    return result;
  }
  for (const auto& [key, opt] : options) {
    if (opt->count() > 0) result.sources.flags[key] = values[key];
  }
  if (!result.config_path.empty()) {
    std::ifstream in(result.config_path);
    if (!in) {
      std::cerr << program << ": cannot read config file " << result.config_path << "\n";
      result.exit_code = 2;
      return result;
    }
    std::stringstream text;
    text << in.rdbuf();
    result.sources.yaml_text = text.str();
    result.sources.yaml_origin = result.config_path;
  }
  for (const char* const* e = environ_vars; e != nullptr && *e != nullptr; ++e) {
    const std::string entry(*e);
    const size_t eq = entry.find('=');
    if (eq == std::string::npos || !absl::StartsWith(entry, "CELL_")) continue;
    result.sources.env[entry.substr(0, eq)] = entry.substr(eq + 1);
  }
  return result;
}

}  // namespace cell::common
