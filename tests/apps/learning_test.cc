// The network learns: the main job's model (configs/train/main.yaml) on a tiny input overfits one
// generated 3-view scene of 80x64 pixels through the apps a user runs (symfm6d_generate,
// symfm6d_train, symfm6d_eval) in about two minutes, and the poses it estimates on that scene are
// accurate. A network whose keypoint offsets cannot learn fails here: the keypoint loss stays
// near its early value and the poses are off (checked with the keypoint head's output
// detached: keypoint loss 7.07 -> 6.59, no object within 2 cm; docs/training.md).
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "tests/apps/app_test_util.h"

namespace {

namespace fs = std::filesystem;
using symfm6d::apps::testing_util::FreshDir;
using symfm6d::apps::testing_util::ReadJson;
using symfm6d::apps::testing_util::RunApp;
using symfm6d::apps::testing_util::RunResult;

const std::string kSource = SYMFM6D_SOURCE_DIR;

struct StepLosses {
  std::vector<double> kp, ctr;
};

StepLosses ReadLosses(const fs::path& metrics) {
  std::ifstream file(metrics);
  StepLosses losses;
  for (std::string line; std::getline(file, line);) {
    const nlohmann::json j = nlohmann::json::parse(line);
    if (!j.contains("kp")) continue;
    losses.kp.push_back(j["kp"].get<double>());
    losses.ctr.push_back(j["ctr"].get<double>());
  }
  return losses;
}

double Mean(const std::vector<double>& v, size_t begin, size_t end) {
  double sum = 0;
  for (size_t i = begin; i < end; ++i) sum += v[i];
  return sum / static_cast<double>(end - begin);
}

TEST(Learning, ATinyNetworkOverfitsOneSceneAndFindsItsPoses) {
  const fs::path root = FreshDir("symfm6d_learning", true);
  const std::string data = (root / "data").string();
  // One scene of three objects: a box (non-symmetric), the bowl (continuous symmetry) and the
  // wood block (4-fold); the same scene in every split (the same seed).
  const std::string generate = "--config " + kSource +
                               "/configs/generate/main.yaml --objects 2,13,16 --objects-min 3 "
                               "--objects-max 3 --threads 1 --seed 3 --scenes 1 --width 80 "
                               "--height 64 --out " +
                               data;
  for (const char* split : {"train", "val", "test"}) {
    const RunResult run = RunApp("symfm6d_generate", generate + " --split " + split);
    ASSERT_EQ(run.exit_code, 0) << run.output;
  }
  // Ten training samples per epoch, all of that scene (each with its own point sampling).
  for (int i = 1; i < 10; ++i) {
    fs::create_directory_symlink("000000",
                                 fs::path(data) / "train" / ("00000" + std::to_string(i)));
  }
  const std::string run_dir = (root / "run").string();
  const std::string config =
      "--config " + kSource + "/configs/train/main.yaml --no-progress --set data.dataset=" + data +
      " data.augment=false data.points_per_view=512 data.min_points=50 train.epochs=12 "
      "train.warmup_steps=5 train.lr=0.002 train.precise_bn_samples=5 eval.min_object_points=5";
  const RunResult train = RunApp("symfm6d_train", config + " --run-dir " + run_dir);
  ASSERT_EQ(train.exit_code, 0) << train.output;

  const StepLosses losses = ReadLosses(fs::path(run_dir) / "metrics.jsonl");
  ASSERT_EQ(losses.kp.size(), 120u);
  // The losses fall well below their early values (steps 6-15, after the warm-up; measured on
  // 2026-12-18: keypoint 2.27 -> 0.73, centre 0.26 -> 0.055).
  const double kp_early = Mean(losses.kp, 5, 15), kp_late = Mean(losses.kp, 110, 120);
  const double ctr_early = Mean(losses.ctr, 5, 15), ctr_late = Mean(losses.ctr, 110, 120);
  EXPECT_LT(kp_late, 0.5 * kp_early) << "keypoint loss " << kp_early << " -> " << kp_late;
  EXPECT_LT(ctr_late, 0.4 * ctr_early) << "centre loss " << ctr_early << " -> " << ctr_late;

  // The poses of every object of the scene are right within 2 cm (ADD-S; the metrics' "below"
  // columns follow eval.accuracy_threshold_m). Per-class AUCs of a single instance are 100
  // whenever its error is below 10 cm (VOCap), so they are not asserted.
  const std::string eval_dir = (root / "eval").string();
  const RunResult eval =
      RunApp("symfm6d_eval", "--config " + run_dir + "/config.yaml --checkpoint " + run_dir +
                                 "/last.pt --out " + eval_dir +
                                 " --set eval.accuracy_threshold_m=0.02 eval.overlays=0");
  ASSERT_EQ(eval.exit_code, 0) << eval.output;
  const nlohmann::json metrics = ReadJson(fs::path(eval_dir) / "metrics.json");
  ASSERT_EQ(metrics["classes"].size(), 3u) << metrics.dump(2);
  for (const nlohmann::json& row : metrics["classes"]) {
    EXPECT_EQ(row["adds_below_2cm"].get<double>(), 100.0) << row.dump();
  }
  EXPECT_GT(metrics["all"]["adds_auc"].get<double>(), 85.0) << metrics.dump(2);
}

}  // namespace
