// symfm6d_bench at its smallest settings: the JSON table holds every stage with sane figures, and
// the cost-curve mode writes its CSV, JSON and plots.
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "tests/apps/app_test_util.h"

namespace symfm6d::apps {
namespace {

namespace fs = std::filesystem;
using testing_util::FreshDir;
using testing_util::ReadJson;
using testing_util::RunApp;
using testing_util::RunResult;

/// The results whose name starts with `prefix`.
std::vector<nlohmann::json> WithPrefix(const nlohmann::json& results, const std::string& prefix) {
  std::vector<nlohmann::json> found;
  for (const auto& r : results) {
    if (r["name"].get<std::string>().rfind(prefix, 0) == 0) found.push_back(r);
  }
  return found;
}

TEST(Bench, SmallestRunWritesEveryStageWithMemoryAndFlops) {
  const fs::path dir = FreshDir("symfm6d_bench_small", true);
  const fs::path json_path = dir / "bench.json", work = dir / "work";
  const RunResult run = RunApp(
      "symfm6d_bench",
      "--runs 2 --warmup 0 --points 300 --exact-points 100 --model-points 200 --width 160 "
      "--height 120 --points-per-view 1024 --scene-runs 1 --gen-width 160 --gen-height 120 "
      "--load-runs 1 --network-runs 1 --network-warmup 0 --train-runs 1 --ceiling-matmul 128 "
      "--ceiling-channels 8 --ceiling-height 16 --ceiling-width 16 --ceiling-runs 1 --skip-paper "
      "--small-width 64 --small-height 48 --small-points 512 --threads 1 "
      "--work-dir " +
          work.string() + " --json " + json_path.string());
  ASSERT_EQ(run.exit_code, 0) << run.output;
  EXPECT_FALSE(fs::exists(work)) << "the generated dataset is left behind";
  const nlohmann::json json = ReadJson(json_path);
  EXPECT_FALSE(json["date"].get<std::string>().empty());
  EXPECT_FALSE(json["machine"]["cpu"].get<std::string>().empty());
  EXPECT_GE(json["machine"]["cores"].get<int>(), 1);
  EXPECT_EQ(json["machine"]["threads"].get<int>(), 1);
  EXPECT_EQ(json["machine"]["load_average"].size(), 3u);

  const nlohmann::json& results = json["results"];
  const std::vector<std::string> stages = {
      "pose stage per object",
      "ADD-S, 200 points",
      "preprocess, 1 view(s)",
      "preprocess, 3 view(s)",
      "scene generation per view, 160x120",
      "load + preprocess per sample from disk, 1 view(s)",
      "load + preprocess per sample from disk, 3 view(s)",
      "ceiling: float32 matmul 128x128",
      "ceiling: 3x3 convolution 8->8 channels",
      "forward cpu_small, 1 view(s)",
      "forward cpu_small, 3 view(s)",
      "forward cpu_small, 5 view(s)",
      "training step cpu_small, 1 view",
  };
  for (const std::string& stage : stages) {
    const std::vector<nlohmann::json> found = WithPrefix(results, stage);
    ASSERT_FALSE(found.empty()) << "no result '" << stage << "...' in\n" << results.dump(1);
    for (const nlohmann::json& r : found) {
      const double median = r["median_ms"].get<double>();
      EXPECT_GT(median, 0.0) << r.dump();
      EXPECT_LE(r["p10_ms"].get<double>(), median) << r.dump();
      EXPECT_GE(r["p90_ms"].get<double>(), median) << r.dump();
      EXPECT_GE(r["runs"].get<int>(), 1) << r.dump();
      // The stage's own peak: at least its start, far below the machine.
      EXPECT_GT(r["peak_rss_mib"].get<double>(), 10.0) << r.dump();
      EXPECT_GE(r["peak_rss_mib"].get<double>(), r["start_rss_mib"].get<double>() - 1.0)
          << r.dump();
      EXPECT_LT(r["peak_rss_mib"].get<double>(), 16384.0) << r.dump();
    }
  }
  // Three forward variants per view count and two training-step variants.
  EXPECT_EQ(WithPrefix(results, "forward cpu_small, 5 view(s)").size(), 3u);
  EXPECT_EQ(WithPrefix(results, "training step cpu_small").size(), 2u);
  EXPECT_NE(WithPrefix(results, "scene generation")[0]["note"].get<std::string>().find("views/s"),
            std::string::npos);

  // FLOPs: the image stream dominates, so 3 views cost about 3x one view; the training step
  // (forward, input and weight gradients) costs 2-3x the forward pass.
  const nlohmann::json& flops = json["flops"]["cpu_small"];
  const double one = flops["1_views"]["gflop"].get<double>();
  const double three = flops["3_views"]["gflop"].get<double>();
  EXPECT_GT(one, 1.0);
  EXPECT_NEAR(three / one, 3.0, 0.3);
  EXPECT_NEAR(flops["3_views"]["gflop_per_view"].get<double>(), three / 3, 1e-9);
  const double train = flops["train_step_1_view"]["gflop"].get<double>();
  EXPECT_GT(train, 2.0 * one);
  EXPECT_LT(train, 3.2 * one);
  EXPECT_GT(json["ceiling"]["matmul_gflops"].get<double>(), 0.0);
  EXPECT_GT(json["ceiling"]["conv_gflops"].get<double>(), 0.0);
}

TEST(Bench, CurvesWriteCsvJsonAndPlots) {
  const fs::path dir = FreshDir("symfm6d_bench_curves", true);
  const fs::path out = dir / "curves";
  const RunResult run = RunApp(
      "symfm6d_bench",
      "--curves " + out.string() +
          " --curves-cpu-config --curve-views 1,2 --curve-points 1024,2048 --width 160 --height "
          "120 --points-per-view 1024 --curve-runs 1 --network-runs 1 --threads 1 --work-dir " +
          (dir / "work").string());
  ASSERT_EQ(run.exit_code, 0) << run.output;
  std::ifstream csv(out / "curves.csv");
  std::string line;
  int rows = 0;
  std::getline(csv, line);
  EXPECT_EQ(line.rfind("sweep,stage,views,points_per_view", 0), 0u) << line;
  while (std::getline(csv, line)) ++rows;
  EXPECT_EQ(rows, 2 * 2 * 3);  // (2 view counts + 2 point counts) × 3 stages.
  const nlohmann::json summary = ReadJson(out / "curves.json");
  for (const char* sweep : {"views", "points"}) {
    for (const char* stage : {"preprocess", "forward", "pose"}) {
      ASSERT_TRUE(summary["fits"][sweep].contains(stage)) << summary.dump(1);
      EXPECT_TRUE(summary["fits"][sweep][stage]["time_exponent"].is_number())
          << sweep << " " << stage;
    }
  }
  for (const char* png : {"curves_views.png", "curves_points.png"}) {
    // PNG signature, then the IHDR chunk: width and height big-endian at bytes 16 and 20.
    std::ifstream file(out / png, std::ios::binary);
    std::vector<unsigned char> head(24);
    ASSERT_TRUE(file.read(reinterpret_cast<char*>(head.data()), 24)) << png;
    EXPECT_EQ(std::string(head.begin() + 1, head.begin() + 4), "PNG") << png;
    const auto be32 = [&](int at) {
      return (head[at] << 24) | (head[at + 1] << 16) | (head[at + 2] << 8) | head[at + 3];
    };
    EXPECT_EQ(be32(16), 1600) << png;  // Two 800 × 500 panels side by side.
    EXPECT_EQ(be32(20), 500) << png;
  }
}

}  // namespace
}  // namespace symfm6d::apps
