#pragma once
// A cell-bench suite: a CLI11 subcommand with its own options and a run function.

#include <functional>
#include <memory>
#include <string>

#include "CLI/CLI.hpp"
#include "tools/cell-bench/report.h"

namespace cell::bench {

struct CommonOptions {
  std::string json_path;  ///< --json FILE, "-" for stdout
  uint64_t seed = 1;      ///< --seed N
};

/// Runs the suite, filling `report`; returns the process exit code (0 ok, 2 bad input, 1 failed).
using SuiteRun = std::function<int(const CommonOptions&, Report&)>;

/// Adds the rpc suite's subcommand to `app`; returns its run function (filled at parse time).
SuiteRun AddRpcSuite(CLI::App& suite);
SuiteRun AddSimSuite(CLI::App& suite);
SuiteRun AddMbmSuite(CLI::App& suite);
SuiteRun AddMotionSuite(CLI::App& suite);
SuiteRun AddPoseSuite(CLI::App& suite);
SuiteRun AddPerceptionSuite(CLI::App& suite);
SuiteRun AddGraspSuite(CLI::App& suite);
SuiteRun AddCycleSuite(CLI::App& suite);

}  // namespace cell::bench
