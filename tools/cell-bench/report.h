#pragma once
// The output side of every cell-bench suite (../shared/docs/bench.md): one JSON object with the
// suite's keys, written to a file or stdout, and a readable table on stdout (or stderr when the
// JSON goes to stdout, so `--json -` stays machine-readable).

#include <string>
#include <vector>

#include "absl/status/status.h"
#include "nlohmann/json.hpp"

namespace cell::bench {

/// Nearest-rank percentile of `values` (q in [0, 1]); 0 for an empty set.
double Percentile(std::vector<double> values, double q);

class Report {
 public:
  explicit Report(std::string suite);

  /// Sets a key of the JSON object; also shown in the table.
  void Set(const std::string& key, const nlohmann::json& value);
  nlohmann::json& json() { return json_; }

  /// Writes the table (to `table_to_stderr` ? stderr : stdout) and, when `json_path` is not
  /// empty, the JSON ("-" for stdout). UNAVAILABLE when the file cannot be written.
  absl::Status Emit(const std::string& json_path) const;

 private:
  std::string suite_;
  nlohmann::json json_ = nlohmann::json::object();
  std::vector<std::string> order_;
};

/// A progress line on stderr that rewrites itself ("rpc 1200/2000"), for long runs.
void Progress(const std::string& suite, long done, long total);

}  // namespace cell::bench
