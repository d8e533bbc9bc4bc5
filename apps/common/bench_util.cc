#include "apps/common/bench_util.h"

#include "symfm6d/core/check.h"
#include "symfm6d/core/timer.h"

#include <algorithm>
#include <cstdio>
#include <cstring>
#include <ctime>
#include <fstream>
#include <sstream>
#include <thread>

#include "apps/common/app.h"
#include <malloc.h>

namespace symfm6d::apps {
namespace {

double Quantile(const std::vector<double>& sorted, double q) {
  const double position = q * static_cast<double>(sorted.size() - 1);
  const size_t lo = static_cast<size_t>(position);
  const size_t hi = std::min(lo + 1, sorted.size() - 1);
  return sorted[lo] + (position - static_cast<double>(lo)) * (sorted[hi] - sorted[lo]);
}

/// A "VmXXX:  1234 kB" field of /proc/self/status in MiB (0 when absent).
double StatusFieldMiB(const char* field) {
  std::ifstream status("/proc/self/status");
  std::string line;
  const size_t length = std::strlen(field);
  while (std::getline(status, line)) {
    if (line.compare(0, length, field) == 0 && line.size() > length && line[length] == ':') {
      return std::stod(line.substr(length + 1)) / 1024.0;
    }
  }
  return 0;
}

bool ResetPeakRss() {
  std::ofstream clear_refs("/proc/self/clear_refs");
  if (!clear_refs) return false;
  clear_refs << "5";
  return static_cast<bool>(clear_refs.flush());
}

}  // namespace

double CurrentRssMiB() { return StatusFieldMiB("VmRSS"); }

double StagePeakRssMiB() {
  const double hwm = StatusFieldMiB("VmHWM");
  return hwm > 0 ? hwm : PeakRssMiB();
}

bool PeakRssResetWorks() {
  static const bool works = [] {
    // 64 MiB touched and freed (the apps keep freed memory: trim it), then reset.
    {
      std::vector<char> block(size_t{64} << 20, 1);
      std::fill(block.begin(), block.end(), 2);
    }
    malloc_trim(0);
    if (!ResetPeakRss()) return false;
    return StatusFieldMiB("VmHWM") < CurrentRssMiB() + 32;
  }();
  return works;
}

double BeginStageMemory() {
  malloc_trim(0);
  if (PeakRssResetWorks()) ResetPeakRss();
  return CurrentRssMiB();
}

void SetTimeStatistics(std::vector<double> times_ms, BenchResult* result) {
  SYMFM6D_CHECK(!times_ms.empty(), "SetTimeStatistics: no times");
  std::sort(times_ms.begin(), times_ms.end());
  result->runs = static_cast<int>(times_ms.size());
  result->median_ms = Quantile(times_ms, 0.5);
  result->p10_ms = Quantile(times_ms, 0.1);
  result->p90_ms = Quantile(times_ms, 0.9);
  result->min_ms = times_ms.front();
}

BenchResult TimeIt(const std::string& name, int warmup, int runs, const std::function<void()>& fn) {
  SYMFM6D_CHECK(runs >= 1 && warmup >= 0, "TimeIt: runs must be >= 1 and warmup >= 0");
  BenchResult result;
  result.name = name;
  result.start_rss_mib = BeginStageMemory();
  for (int i = 0; i < warmup; ++i) fn();
  std::vector<double> times;
  times.reserve(runs);
  for (int i = 0; i < runs; ++i) {
    core::Timer timer;
    fn();
    times.push_back(timer.ElapsedMilliseconds());
  }
  SetTimeStatistics(times, &result);
  result.peak_rss_mib = StagePeakRssMiB();
  return result;
}

std::string FormatBenchTable(const std::vector<BenchResult>& results) {
  std::string out =
      "| benchmark | median ms | p10 ms | p90 ms | min ms | runs | peak RSS MiB | above start "
      "MiB | note |\n";
  out += "|---|---:|---:|---:|---:|---:|---:|---:|---|\n";
  char line[1024];
  for (const BenchResult& r : results) {
    std::snprintf(line, sizeof(line),
                  "| %s | %.3f | %.3f | %.3f | %.3f | %d | %.0f | %.0f | %s |\n", r.name.c_str(),
                  r.median_ms, r.p10_ms, r.p90_ms, r.min_ms, r.runs, r.peak_rss_mib,
                  r.peak_above_start_mib(), r.note.c_str());
    out += line;
  }
  return out;
}

std::string MachineDescription() {
  std::ifstream cpuinfo("/proc/cpuinfo");
  std::string line, model = "unknown CPU";
  while (std::getline(cpuinfo, line)) {
    if (line.rfind("model name", 0) == 0) {
      model = line.substr(line.find(':') + 2);
      break;
    }
  }
  return model + ", " + std::to_string(std::thread::hardware_concurrency()) + " cores";
}

std::string LoadAverage() {
  std::ifstream loadavg("/proc/loadavg");
  std::string a, b, c;
  if (!(loadavg >> a >> b >> c)) return "";
  return a + " " + b + " " + c;
}

nlohmann::json MachineJson(int threads) {
  nlohmann::json machine;
  const std::string description = MachineDescription();
  machine["description"] = description;
  machine["cpu"] = description.substr(0, description.rfind(", "));
  machine["cores"] = std::thread::hardware_concurrency();
  machine["threads"] = threads;
  std::istringstream load(LoadAverage());
  machine["load_average"] = nlohmann::json::array();
  double value = 0;
  while (load >> value) machine["load_average"].push_back(value);
  return machine;
}

nlohmann::json BenchJson(const std::vector<BenchResult>& results,
                         int threads,
                         const nlohmann::json& extra) {
  nlohmann::json json;
  json["machine"] = MachineJson(threads);
  char date[32];
  const std::time_t now = std::time(nullptr);
  std::strftime(date, sizeof(date), "%Y-%m-%d %H:%M UTC", std::gmtime(&now));
  json["date"] = date;
  json["peak_rss_per_stage"] = PeakRssResetWorks();
  json["results"] = nlohmann::json::array();
  for (const BenchResult& r : results) {
    json["results"].push_back({{"name", r.name},
                               {"runs", r.runs},
                               {"median_ms", r.median_ms},
                               {"p10_ms", r.p10_ms},
                               {"p90_ms", r.p90_ms},
                               {"min_ms", r.min_ms},
                               {"peak_rss_mib", r.peak_rss_mib},
                               {"start_rss_mib", r.start_rss_mib},
                               {"peak_above_start_mib", r.peak_above_start_mib()},
                               {"note", r.note}});
  }
  for (const auto& item : extra.items()) json[item.key()] = item.value();
  return json;
}

}  // namespace symfm6d::apps
