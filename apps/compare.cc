// symfm6d_compare: the paired comparison of two arms of an experiment (eval/paired.h).
//
//   symfm6d_compare --a A_SEED1/instances.csv,A_SEED2/...,... --b B_SEED1/instances.csv,...
//       --label-a "symmetry-aware loss" --label-b "plain loss" --out DIR
//       [--resamples 2000] [--confidence 0.95] [--title TEXT]
//
// The files are symfm6d_eval's instances.csv, one per seed, paired by position (seed s of A with
// seed s of B); every file must list the same objects. Writes DIR/compare.md (per subset and
// metric: both arms' AUC, the paired difference B − A with its bootstrap interval, the per-seed
// differences and the decision), DIR/compare.json and DIR/compare.png (the differences with
// their intervals), and prints the table.
#include "symfm6d/core/check.h"
#include "symfm6d/core/file_io.h"
#include "symfm6d/core/logging.h"
#include "symfm6d/core/text.h"
#include "symfm6d/eval/instances.h"
#include "symfm6d/eval/paired.h"
#include "symfm6d/io/plot.h"

#include <nlohmann/json.hpp>

#include <cmath>
#include <cstdio>
#include <filesystem>

#include "apps/common/app.h"

namespace symfm6d::apps {
namespace {

struct CompareFlags {
  std::string a, b, label_a = "A", label_b = "B", out, title;
  int resamples = 2000;
  double confidence = 0.95;
};

std::string Fixed(double x, int digits = 2) {
  char text[32];
  std::snprintf(text, sizeof(text), "%+.*f", digits, x);
  return text;
}

// Mean keypoint errors of the matched symmetric objects of an arm (all seeds), in cm.
std::pair<double, double> KeypointErrors(
    const std::vector<std::vector<eval::InstanceRecord>>& arm) {
  double annotated = 0, nearest = 0;
  int64_t n = 0;
  for (const auto& seed : arm) {
    for (const eval::InstanceRecord& r : seed) {
      if (!r.symmetric || !std::isfinite(r.kp_err_m) || !std::isfinite(r.kp_err_nearest_hyp_m))
        continue;
      annotated += r.kp_err_m;
      nearest += r.kp_err_nearest_hyp_m;
      ++n;
    }
  }
  if (n == 0) return {NAN, NAN};
  return {100 * annotated / static_cast<double>(n), 100 * nearest / static_cast<double>(n)};
}

void Run(const CompareFlags& flags) {
  auto read_arm = [](const std::string& list, const char* name) {
    std::vector<std::vector<eval::InstanceRecord>> arm;
    for (const std::string& path : core::SplitList(list))
      arm.push_back(eval::ReadInstancesCsv(path));
    SYMFM6D_CHECK(!arm.empty(), "--", name, " names no instances.csv");
    return arm;
  };
  const auto a = read_arm(flags.a, "a");
  const auto b = read_arm(flags.b, "b");
  eval::PairedOptions options;
  options.resamples = flags.resamples;
  options.confidence = flags.confidence;
  const std::vector<eval::PairedDifference> rows = eval::ComparePaired(a, b, options);

  const int percent = static_cast<int>(std::lround(100 * flags.confidence));
  std::string md =
      "# " + (flags.title.empty() ? flags.label_b + " against " + flags.label_a : flags.title) +
      "\n\nA: " + flags.label_a + ". B: " + flags.label_b + ". " + std::to_string(a.size()) +
      " paired seed(s), " + std::to_string(rows.empty() ? 0 : rows[0].instances) +
      " objects on one common list (a miss is an infinite error); " +
      std::to_string(flags.resamples) + " bootstrap resamples of the objects.\n\n";
  md += "| objects | metric | n | A | B | B − A | " + std::to_string(percent) +
        " % interval | per seed | decision |\n|:--|:--|--:|--:|--:|--:|:--|:--|:--|\n";
  nlohmann::json json = {{"label_a", flags.label_a},
                         {"label_b", flags.label_b},
                         {"seeds", a.size()},
                         {"resamples", flags.resamples},
                         {"confidence", flags.confidence},
                         {"rule", eval::PairedDecisionRule()},
                         {"rows", nlohmann::json::array()}};
  io::LinePlot plot;
  plot.title = "B - A (" + flags.label_b + " - " + flags.label_a + "), " + std::to_string(percent) +
               " % intervals";
  plot.x_label = "comparison (see compare.md)";
  plot.y_label = "AUC difference (points)";
  plot.width = 900;
  io::PlotSeries zero;
  zero.x = {0.5, static_cast<double>(rows.size()) + 0.5};
  zero.y = {0, 0};
  zero.colour_bgr = {160, 160, 160};
  plot.series.push_back(zero);
  for (size_t i = 0; i < rows.size(); ++i) {
    const eval::PairedDifference& d = rows[i];
    std::string per_seed;
    for (double x : d.difference_per_seed) per_seed += (per_seed.empty() ? "" : ", ") + Fixed(x, 1);
    const char* decision =
        d.significant ? (d.difference > 0 ? "B better" : "B worse") : "no effect claimed";
    char line[512];
    std::snprintf(line, sizeof(line),
                  "| %s | %s | %lld | %.2f | %.2f | %s | [%s, %s] | %s | %s |\n", d.subset.c_str(),
                  d.metric.c_str(), static_cast<long long>(d.instances), d.a_mean, d.b_mean,
                  Fixed(d.difference).c_str(), Fixed(d.ci_low).c_str(), Fixed(d.ci_high).c_str(),
                  per_seed.c_str(), decision);
    md += line;
    json["rows"].push_back({{"subset", d.subset},
                            {"metric", d.metric},
                            {"instances", d.instances},
                            {"a_per_seed", d.a_per_seed},
                            {"b_per_seed", d.b_per_seed},
                            {"difference_per_seed", d.difference_per_seed},
                            {"a_mean", d.a_mean},
                            {"b_mean", d.b_mean},
                            {"difference", d.difference},
                            {"ci_low", d.ci_low},
                            {"ci_high", d.ci_high},
                            {"seed_sd", d.seed_sd},
                            {"significant", d.significant}});
    io::PlotSeries bar;
    bar.name = std::to_string(i + 1) + ": " + d.subset + ", " + d.metric;
    const double x = static_cast<double>(i + 1);
    bar.x = {x, x, NAN, x - 0.1, x + 0.1, NAN, x - 0.1, x + 0.1};
    bar.y = {d.ci_low, d.ci_high, NAN, d.ci_low, d.ci_low, NAN, d.ci_high, d.ci_high};
    plot.series.push_back(bar);
    io::PlotSeries mean;
    mean.x = {x};
    mean.y = {d.difference};
    mean.colour_bgr = {0, 0, 0};
    plot.series.push_back(mean);
  }
  md += std::string("\nDecision rule: ") + eval::PairedDecisionRule() + ".\n";
  const auto [a_annotated, a_nearest] = KeypointErrors(a);
  const auto [b_annotated, b_nearest] = KeypointErrors(b);
  if (std::isfinite(a_annotated) || std::isfinite(b_annotated)) {
    char line[400];
    std::snprintf(line, sizeof(line),
                  "\nKeypoint error of the symmetric objects (mean over matched objects and seeds, "
                  "cm): A %.2f to the annotated pose, %.2f to the nearest symmetry hypothesis; B "
                  "%.2f and %.2f. Keypoints that collapse (averaged over symmetric poses) stay far "
                  "from every hypothesis.\n",
                  a_annotated, a_nearest, b_annotated, b_nearest);
    md += line;
    json["keypoint_error_symmetric_cm"] = {{"a_annotated", a_annotated},
                                           {"a_nearest_hypothesis", a_nearest},
                                           {"b_annotated", b_annotated},
                                           {"b_nearest_hypothesis", b_nearest}};
  }
  std::filesystem::create_directories(flags.out);
  io::WritePlotPng(flags.out + "/compare.png", plot);
  core::WriteFileAtomic(flags.out + "/compare.json", json.dump(2) + "\n");
  core::WriteFileAtomic(flags.out + "/compare.md", md);
  std::printf("%s", md.c_str());
  SYMFM6D_LOG_INFO("wrote {}/compare.md, compare.json, compare.png", flags.out);
}

}  // namespace
}  // namespace symfm6d::apps

int main(int argc, char** argv) {
  using namespace symfm6d::apps;
  CLI::App app("symfm6d_compare: paired comparison of two arms from symfm6d_eval's instances.csv");
  CommonFlags common;
  CompareFlags flags;
  common.Add(&app);
  app.add_option("--a", flags.a, "arm A (baseline): instances.csv per seed, comma-separated")
      ->required();
  app.add_option("--b", flags.b, "arm B: instances.csv per seed, in the same seed order")
      ->required();
  app.add_option("--label-a", flags.label_a, "name of arm A")->capture_default_str();
  app.add_option("--label-b", flags.label_b, "name of arm B")->capture_default_str();
  app.add_option("--title", flags.title, "heading of compare.md");
  app.add_option("--out", flags.out, "output folder")->required();
  app.add_option("--resamples", flags.resamples, "bootstrap resamples")->capture_default_str();
  app.add_option("--confidence", flags.confidence, "interval level")->capture_default_str();
  return RunApp(&app, argc, argv, [&] {
    symfm6d::core::SetLogLevel(symfm6d::core::ParseLogLevel(common.log_level));
    Run(flags);
  });
}
