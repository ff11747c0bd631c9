// Suite `perception` while the perception libraries it runs are not in the build yet
// (perception_suite.cmake): it refuses to run, naming them, instead of measuring a stub.
#include <cstdio>

#include "tools/cell-bench/suite.h"

namespace cell::bench {

SuiteRun AddPerceptionSuite(CLI::App& /*suite*/) {
  return [](const CommonOptions&, Report&) {
    std::fprintf(stderr, "cell-bench perception: not built: missing %s (issue 5)\n",
                 CELL_BENCH_PERCEPTION_MISSING);
    return 1;
  };
}

}  // namespace cell::bench
