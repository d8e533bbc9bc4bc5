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
  /// Peak RSS of this benchmark alone (its runs and warm-ups): the kernel's high-water mark,
  /// reset at its start (BeginStageMemory), MiB. With no reset available: the process peak.
  double peak_rss_mib = 0;
  double start_rss_mib = 0;  ///< RSS when the benchmark started, MiB.
  std::string note;          ///< Extra figures (for example an accuracy check).
  /// The peak above the RSS at the start: what the stage itself needed.
  double peak_above_start_mib() const { return peak_rss_mib - start_rss_mib; }
};

/// Prepares a per-stage memory measurement: returns freed heap memory to the system
/// (malloc_trim), then resets the kernel's peak-RSS counter of this process (VmHWM) to the
/// current RSS by writing "5" to /proc/self/clear_refs (Linux >= 4.0). Returns the RSS now,
/// MiB. `StagePeakRssMiB` afterwards reads the peak since this call.
double BeginStageMemory();
/// VmHWM of this process (/proc/self/status), MiB: the peak since the last BeginStageMemory
/// (or since the start when the reset is not supported).
double StagePeakRssMiB();
/// VmRSS of this process, MiB.
double CurrentRssMiB();
/// Whether BeginStageMemory can reset the peak here (checked once: allocate, reset, compare).
bool PeakRssResetWorks();

/// Calls `fn` `warmup` times untimed, then `runs` times timed (runs >= 1); the memory figures
/// cover the warm-ups and the runs.
BenchResult TimeIt(const std::string& name, int warmup, int runs, const std::function<void()>& fn);

/// Median, p10, p90 and min of `times_ms` (not empty) into `result`.
void SetTimeStatistics(std::vector<double> times_ms, BenchResult* result);

/// Markdown table of the results.
std::string FormatBenchTable(const std::vector<BenchResult>& results);

/// The machine: {"cpu": model name, "cores": logical cores, "threads": `threads` (the torch
/// threads of the network benchmarks), "load_average": [1, 5, 15 min], "description": ...}.
nlohmann::json MachineJson(int threads);

/// {"machine": MachineJson(threads), "date": ..., "results": [...]} plus the keys of `extra`.
nlohmann::json BenchJson(const std::vector<BenchResult>& results,
                         int threads,
                         const nlohmann::json& extra = nlohmann::json::object());

/// "Intel(R) Xeon(R) ... , 2 cores" from /proc/cpuinfo.
std::string MachineDescription();

/// "1.23 0.98 0.50": /proc/loadavg's first three fields ("" when unreadable).
std::string LoadAverage();

}  // namespace symfm6d::apps
