#pragma once
// Command line of every service binary: --help, --version, --config FILE and one flag per
// declared configuration key (see config.h), parsed with CLI11.
//
// Thread safety: call once from main().

#include <string>

#include "services/common/core/config.h"

namespace cell::common {

struct ServiceCommandLine {
  /// >= 0: the process should exit now with this code (0 after --help/--version, 2 on error;
  /// the message has been printed). -1: carry on with `sources`.
  int exit_code = -1;
  ConfigSources sources;
  std::string config_path;  ///< "" when no --config was given
};

/// Parses argv and reads the --config file. `environ_vars` is the process environment
/// (NAME=value strings, null-terminated), of which CELL_* names are kept.
ServiceCommandLine ParseServiceCommandLine(int argc, const char* const* argv,
                                           const std::string& program,
                                           const std::string& description,
                                           const ConfigSchema& schema,
                                           const char* const* environ_vars);

}  // namespace cell::common
