// Runs the apps as processes and checks their exit codes, messages and files.
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>

#include "tests/apps/app_test_util.h"
#include <sys/wait.h>

namespace {

namespace fs = std::filesystem;
using symfm6d::apps::testing_util::FreshDir;
using symfm6d::apps::testing_util::ReadJson;
using symfm6d::apps::testing_util::RunApp;
using symfm6d::apps::testing_util::RunResult;

TEST(PoseDemo, WritesReportMetricsAndPoses) {
  const fs::path out = FreshDir("symfm6d_pose_demo");
  const RunResult run =
      RunApp("symfm6d_pose_demo", "--frames 4 --objects-per-frame 3 --out " + out.string());
  ASSERT_EQ(run.exit_code, 0) << run.output;
  EXPECT_NE(run.output.find("All (pooled)"), std::string::npos) << run.output;
  const nlohmann::json metrics = ReadJson(out / "metrics.json");
  EXPECT_EQ(metrics["instances"].get<int>(), 12);
  EXPECT_EQ(metrics["all"]["instances"].get<int>(), 12);
  const double auc = metrics["all"]["adds_auc"].get<double>();
  EXPECT_GT(auc, 50.0);  // Simulated votes of a few mm noise give accurate poses.
  EXPECT_LE(auc, 100.0);
  EXPECT_EQ(ReadJson(out / "poses.json").size(), 12u);
  EXPECT_TRUE(fs::exists(out / "report.md"));
  EXPECT_FALSE(fs::exists(out / "report.md.tmp"));
}

TEST(PoseDemo, SameSeedSameNumbers) {
  const fs::path a = FreshDir("symfm6d_pose_demo_a"), b = FreshDir("symfm6d_pose_demo_b");
  ASSERT_EQ(RunApp("symfm6d_pose_demo", "--frames 2 --seed 5 --out " + a.string()).exit_code, 0);
  ASSERT_EQ(RunApp("symfm6d_pose_demo", "--frames 2 --seed 5 --out " + b.string()).exit_code, 0);
  EXPECT_EQ(ReadJson(a / "poses.json"), ReadJson(b / "poses.json"));
}

TEST(PoseDemo, BadFlagsFailCleanlyWithoutOutput) {
  const fs::path out = FreshDir("symfm6d_pose_demo_bad");
  const RunResult zero = RunApp("symfm6d_pose_demo", "--frames 0 --out " + out.string());
  EXPECT_EQ(zero.exit_code, 1);
  EXPECT_NE(zero.output.find("error: --frames must be >= 1, got 0"), std::string::npos)
      << zero.output;
  EXPECT_FALSE(fs::exists(out));
  const RunResult unknown = RunApp("symfm6d_pose_demo", "--frame 3");
  EXPECT_NE(unknown.exit_code, 0);
  EXPECT_NE(unknown.output.find("--frame"), std::string::npos) << unknown.output;
}

TEST(Apps, CudaWithoutGpuIsAClearError) {
  const RunResult run = RunApp(
      "symfm6d_pose_demo", "--frames 1 --device cuda --out " + FreshDir("symfm6d_cuda").string());
  if (run.exit_code == 0) GTEST_SKIP() << "this machine has CUDA";
  EXPECT_EQ(run.exit_code, 1);
  EXPECT_NE(run.output.find("CUDA is not available"), std::string::npos) << run.output;
}

TEST(Bench, PrintsTableAndWritesJson) {
  const fs::path json = FreshDir("symfm6d_bench") / "bench.json";
  const RunResult run = RunApp(
      "symfm6d_bench",
      "--runs 2 --warmup 0 --points 500 --exact-points 100 --skip-paper --skip-network "
      "--skip-train --skip-generation --ceiling-matmul 128 --ceiling-channels 8 --ceiling-height "
      "16 --ceiling-width 16 --ceiling-runs 1 --json " +
          json.string());
  ASSERT_EQ(run.exit_code, 0) << run.output;
  EXPECT_NE(run.output.find("| pose stage per object, 500 points"), std::string::npos)
      << run.output;
  const nlohmann::json results = ReadJson(json)["results"];
  ASSERT_GE(results.size(), 6u);
  for (const auto& r : results) {
    EXPECT_GT(r["median_ms"].get<double>(), 0.0) << r.dump();
    EXPECT_EQ(r["runs"].get<int>() >= 1, true);
  }
}

}  // namespace
