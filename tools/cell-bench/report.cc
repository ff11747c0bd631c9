#include "tools/cell-bench/report.h"

#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <iostream>

#include "absl/strings/str_cat.h"

namespace cell::bench {

double Percentile(std::vector<double> values, double q) {
  if (values.empty()) return 0.0;
  std::sort(values.begin(), values.end());
  const double rank = std::ceil(q * static_cast<double>(values.size()));
  const size_t index = rank < 1 ? 0 : static_cast<size_t>(rank) - 1;
  return values[std::min(index, values.size() - 1)];
}

Report::Report(std::string suite) : suite_(std::move(suite)) { json_["suite"] = suite_; }

void Report::Set(const std::string& key, const nlohmann::json& value) {
  if (!json_.contains(key)) order_.push_back(key);
  json_[key] = value;
}

absl::Status Report::Emit(const std::string& json_path) const {
  FILE* table = json_path == "-" ? stderr : stdout;
  std::fprintf(table, "cell-bench %s\n", suite_.c_str());
  for (const auto& key : order_) {
    const nlohmann::json& v = json_.at(key);
    if (v.is_object() || v.is_array()) continue;
    std::fprintf(table, "  %-32s %s\n", key.c_str(),
                 v.is_string() ? v.get<std::string>().c_str() : v.dump().c_str());
  }
  std::fflush(table);
  if (json_path.empty()) return absl::OkStatus();
  if (json_path == "-") {
    std::cout << json_.dump(2) << std::endl;
    return absl::OkStatus();
  }
  std::ofstream out(json_path);
  out << json_.dump(2) << "\n";
  if (!out) return absl::UnavailableError(absl::StrCat("cannot write ", json_path));
  return absl::OkStatus();
}

void Progress(const std::string& suite, long done, long total) {
  if (!isatty(STDERR_FILENO) && done != total && done % std::max(1L, total / 10) != 0) return;
  std::fprintf(stderr, "\r%s %ld/%ld%s", suite.c_str(), done, total, done == total ? "\n" : "");
  std::fflush(stderr);
}

}  // namespace cell::bench
