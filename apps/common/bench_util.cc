#include "apps/common/bench_util.h"

#include "symfm6d/core/check.h"
#include "symfm6d/core/timer.h"

#include <algorithm>
#include <cstdio>
#include <ctime>
#include <fstream>
#include <thread>

#include "apps/common/app.h"

namespace symfm6d::apps {
namespace {

double Quantile(std::vector<double> sorted, double q) {
  std::sort(sorted.begin(), sorted.end());
  const double position = q * static_cast<double>(sorted.size() - 1);
  const size_t lo = static_cast<size_t>(position);
  const size_t hi = std::min(lo + 1, sorted.size() - 1);
  return sorted[lo] + (position - static_cast<double>(lo)) * (sorted[hi] - sorted[lo]);
}

}  // namespace

BenchResult TimeIt(const std::string& name, int warmup, int runs, const std::function<void()>& fn) {
  SYMFM6D_CHECK(runs >= 1 && warmup >= 0, "TimeIt: runs must be >= 1 and warmup >= 0");
  for (int i = 0; i < warmup; ++i) fn();
  std::vector<double> times;
  times.reserve(runs);
  for (int i = 0; i < runs; ++i) {
    core::Timer timer;
    fn();
    times.push_back(timer.ElapsedMilliseconds());
  }
  BenchResult result;
  result.name = name;
  result.runs = runs;
  result.median_ms = Quantile(times, 0.5);
  result.p10_ms = Quantile(times, 0.1);
  result.p90_ms = Quantile(times, 0.9);
  result.min_ms = *std::min_element(times.begin(), times.end());
  result.peak_rss_mib = PeakRssMiB();
  return result;
}

std::string FormatBenchTable(const std::vector<BenchResult>& results) {
  std::string out =
      "| benchmark | median ms | p10 ms | p90 ms | min ms | runs | peak RSS MiB | note |\n";
  out += "|---|---:|---:|---:|---:|---:|---:|---|\n";
  char line[512];
  for (const BenchResult& r : results) {
    std::snprintf(line, sizeof(line), "| %s | %.3f | %.3f | %.3f | %.3f | %d | %.0f | %s |\n",
                  r.name.c_str(), r.median_ms, r.p10_ms, r.p90_ms, r.min_ms, r.runs, r.peak_rss_mib,
                  r.note.c_str());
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

nlohmann::json BenchJson(const std::vector<BenchResult>& results) {
  nlohmann::json json;
  json["machine"] = MachineDescription();
  char date[32];
  const std::time_t now = std::time(nullptr);
  std::strftime(date, sizeof(date), "%Y-%m-%d %H:%M UTC", std::gmtime(&now));
  json["date"] = date;
  for (const BenchResult& r : results) {
    json["results"].push_back({{"name", r.name},
                               {"runs", r.runs},
                               {"median_ms", r.median_ms},
                               {"p10_ms", r.p10_ms},
                               {"p90_ms", r.p90_ms},
                               {"min_ms", r.min_ms},
                               {"peak_rss_mib", r.peak_rss_mib},
                               {"note", r.note}});
  }
  return json;
}

}  // namespace symfm6d::apps
