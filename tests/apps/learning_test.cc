// The network learns: the main job's model (configs/train/main.yaml) on a tiny input overfits one
// generated 3-view scene of 80x64 pixels through the apps a user runs (symfm6d_generate,
// symfm6d_train, symfm6d_eval) in about two minutes, and the poses it estimates on that scene are
// accurate. A network whose keypoint offsets cannot learn fails here: the keypoint loss stays
// near its early value and the poses are off (checked with the keypoint head's output
// detached, 2026-12-24: keypoint loss 6.74 -> 7.01, ADD-S 5.3, 18.0 and 19.7 cm; docs/training.md).
#include "symfm6d/eval/instances.h"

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
      " data.augment=false data.min_points=50 train.epochs=12 "
      "train.warmup_steps=5 train.lr=0.002 train.precise_bn_samples=5 eval.min_object_points=5";
  const RunResult train = RunApp("symfm6d_train", config + " --run-dir " + run_dir);
  ASSERT_EQ(train.exit_code, 0) << train.output;

  const StepLosses losses = ReadLosses(fs::path(run_dir) / "metrics.jsonl");
  ASSERT_EQ(losses.kp.size(), 120u);
  // The losses fall well below their early values (steps 6-15, after the warm-up; measured on
  // 2026-12-24 at 1,024 points per view: keypoint 1.89 -> 0.75, centre 0.21 -> 0.050).
  const double kp_early = Mean(losses.kp, 5, 15), kp_late = Mean(losses.kp, 110, 120);
  const double ctr_early = Mean(losses.ctr, 5, 15), ctr_late = Mean(losses.ctr, 110, 120);
  EXPECT_LT(kp_late, 0.5 * kp_early) << "keypoint loss " << kp_early << " -> " << kp_late;
  EXPECT_LT(ctr_late, 0.4 * ctr_early) << "centre loss " << ctr_early << " -> " << ctr_late;

  // The poses of the scene's objects: mean ADD-S below 2 cm and every object below 2.5 cm
  // (instances.csv). Measured on 2026-12-24 (LibTorch 2.11, AMD Zen 5): 1.48, 1.79 and 1.92 cm;
  // the same run at 512 points per view gave 1.58-2.19 cm, so a single 2 cm bound per object
  // sits inside what another CPU's kernels change. Per-class AUCs of a single instance are 100
  // whenever its error is below 10 cm (VOCap), so they are not asserted.
  const std::string eval_dir = (root / "eval").string();
  const RunResult eval =
      RunApp("symfm6d_eval", "--config " + run_dir + "/config.yaml --checkpoint " + run_dir +
                                 "/last.pt --out " + eval_dir + " --set eval.overlays=0");
  ASSERT_EQ(eval.exit_code, 0) << eval.output;
  const nlohmann::json metrics = ReadJson(fs::path(eval_dir) / "metrics.json");
  ASSERT_EQ(metrics["classes"].size(), 3u) << metrics.dump(2);
  std::vector<double> adds_m;
  for (const symfm6d::eval::InstanceRecord& r :
       symfm6d::eval::ReadInstancesCsv((fs::path(eval_dir) / "instances.csv").string())) {
    adds_m.push_back(r.adds_m);
  }
  ASSERT_EQ(adds_m.size(), 3u);
  for (const double e : adds_m) EXPECT_LT(e, 0.025) << "ADD-S " << e << " m";
  EXPECT_LT(Mean(adds_m, 0, adds_m.size()), 0.02);
  EXPECT_GT(metrics["all"]["adds_auc"].get<double>(), 85.0) << metrics.dump(2);
}

}  // namespace
