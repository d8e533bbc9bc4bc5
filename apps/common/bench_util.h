// Timing helpers for benchmark apps: warm-up, repeated runs, medians and spread, a table.
#pragma once

#include <nlohmann/json.hpp>

#include <functional>
#include <string>
#include <vector>

namespace symfm6d::apps {

struct BenchResult {
  std::string name;
  int runs = 0;
  double median_ms = 0, p10_ms = 0, p90_ms = 0, min_ms = 0;
  double peak_rss_mib = 0;  ///< Process peak RSS after this benchmark.
  std::string note;         ///< Extra figures (for example an accuracy check).
};

/// Calls `fn` `warmup` times untimed, then `runs` times timed (runs >= 1).
BenchResult TimeIt(const std::string& name, int warmup, int runs, const std::function<void()>& fn);

/// Markdown table of the results.
std::string FormatBenchTable(const std::vector<BenchResult>& results);

/// {"machine": {...}, "date": ..., "results": [...]}.
nlohmann::json BenchJson(const std::vector<BenchResult>& results);

/// "Intel(R) Xeon(R) ... , 2 cores" from /proc/cpuinfo.
std::string MachineDescription();

}  // namespace symfm6d::apps
