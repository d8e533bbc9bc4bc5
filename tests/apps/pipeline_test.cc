// The whole pipeline as a user runs it: symfm6d_generate → symfm6d_train (and --resume) →
// symfm6d_eval (a model, then its own BOP results file) → symfm6d_infer, on a tiny generated
// dataset with the CPU configuration; and the errors users meet on the way.
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <csignal>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <map>
#include <string>

#include "tests/apps/app_test_util.h"
#include <sys/wait.h>
#include <unistd.h>

namespace {

namespace fs = std::filesystem;
using symfm6d::apps::testing_util::FreshDir;
using symfm6d::apps::testing_util::ReadJson;
using symfm6d::apps::testing_util::RunApp;
using symfm6d::apps::testing_util::RunResult;

size_t CountLines(const fs::path& path) {
  std::ifstream file(path);
  size_t lines = 0;
  for (std::string line; std::getline(file, line);) lines += !line.empty();
  return lines;
}

const std::string kSource = SYMFM6D_SOURCE_DIR;
// A tiny CPU configuration: 128 points per view, two optimiser steps.
const std::string kTiny = "--config " + kSource +
                          "/configs/train/main.yaml --no-progress --set data.points_per_view=512 "
                          "data.min_points=50 train.threads=1 eval.min_object_points=5 ";

TEST(Pipeline, GenerateTrainResumeEvaluateInfer) {
  const fs::path root = FreshDir("symfm6d_pipeline", true);
  const std::string data = (root / "data").string();
  const std::string generate = "--config " + kSource +
                               "/configs/generate/main.yaml --objects 2,13,19 --objects-min 2 "
                               "--objects-max 3 --threads 1 --out " +
                               data;
  ASSERT_EQ(RunApp("symfm6d_generate", generate + " --scenes 2 --split train").exit_code, 0);
  ASSERT_EQ(RunApp("symfm6d_generate", generate + " --scenes 1 --split val --seed 9").exit_code, 0);
  ASSERT_EQ(RunApp("symfm6d_generate", generate + " --scenes 1 --split test --seed 7").exit_code,
            0);

  // The dataset checks out; a pose moved by 20 cm is found and named.
  const RunResult check = RunApp("symfm6d_dataset", "check " + data);
  ASSERT_EQ(check.exit_code, 0) << check.output;
  EXPECT_NE(check.output.find("4 scenes, 12 frames"), std::string::npos) << check.output;
  EXPECT_NE(check.output.find("no problems found"), std::string::npos) << check.output;
  EXPECT_EQ(check.output.find("n/a"), std::string::npos) << check.output;  // scene_gt_info.json.
  const fs::path broken = root / "broken";
  fs::copy(data, broken, fs::copy_options::recursive);
  size_t moved = 0;  // The most visible object of image 1.
  {
    const nlohmann::json info = ReadJson(broken / "train" / "000000" / "scene_gt_info.json");
    for (size_t g = 0; g < info["1"].size(); ++g) {
      if (info["1"][g]["px_count_visib"].get<int>() > info["1"][moved]["px_count_visib"].get<int>())
        moved = g;
    }
    const fs::path gt_path = broken / "train" / "000000" / "scene_gt.json";
    nlohmann::json gt = ReadJson(gt_path);
    gt["1"][moved]["cam_t_m2c"][0] = gt["1"][moved]["cam_t_m2c"][0].get<double>() + 200.0;
    std::ofstream(gt_path) << gt.dump();
  }
  const RunResult bad = RunApp("symfm6d_dataset", "check " + broken.string() + " --split train");
  EXPECT_EQ(bad.exit_code, 1) << bad.output;
  EXPECT_NE(bad.output.find("1 problem(s)"), std::string::npos) << bad.output;
  const std::string named =
      "000001_00000" + std::to_string(moved) + ".png: gt " + std::to_string(moved);
  EXPECT_NE(bad.output.find(named), std::string::npos) << bad.output;
  const fs::path shown = root / "sample.png";
  const RunResult show =
      RunApp("symfm6d_dataset", "show " + data + " --points-per-view 512 --out " + shown.string());
  ASSERT_EQ(show.exit_code, 0) << show.output;
  EXPECT_GT(fs::file_size(shown), 1000u);

  // Train two steps with validation at the end of the epoch.
  const std::string run = (root / "run").string();
  const std::string train = kTiny + "--set data.dataset=" + data + " --run-dir " + run;
  const RunResult first = RunApp("symfm6d_train", train + " --set train.epochs=1");
  ASSERT_EQ(first.exit_code, 0) << first.output;
  for (const char* file : {"config.yaml", "train.log", "metrics.jsonl", "last.pt", "best.pt",
                           "curves.png", "summary.json", "val_groups.json"}) {
    EXPECT_TRUE(fs::exists(fs::path(run) / file)) << file << "\n" << first.output;
  }
  const nlohmann::json summary = ReadJson(fs::path(run) / "summary.json");
  EXPECT_EQ(summary["train_samples"].get<int>(), 2);  // 2 scenes of 3 views, groups of 3.
  EXPECT_EQ(summary["epochs"].size(), 1u);
  const size_t lines_after_first = CountLines(fs::path(run) / "metrics.jsonl");
  EXPECT_EQ(lines_after_first, 3u);  // 2 steps and 1 validation.

  // A second run into the same directory without --resume is refused; --resume continues.
  const RunResult again = RunApp("symfm6d_train", train);
  EXPECT_EQ(again.exit_code, 1);
  EXPECT_NE(again.output.find("already holds a run"), std::string::npos) << again.output;
  const RunResult resumed = RunApp("symfm6d_train", train + " --resume --set train.epochs=2");
  ASSERT_EQ(resumed.exit_code, 0) << resumed.output;
  EXPECT_NE(resumed.output.find("resumed"), std::string::npos) << resumed.output;
  EXPECT_EQ(CountLines(fs::path(run) / "metrics.jsonl"), lines_after_first + 3);

  // Seeded runs on one thread are bit-for-bit identical: the same losses at every step.
  const std::string again_a = (root / "det_a").string(), again_b = (root / "det_b").string();
  const std::string det = kTiny + "--set data.dataset=" + data + " train.max_steps=2 --seed 4";
  ASSERT_EQ(RunApp("symfm6d_train", det + " --run-dir " + again_a).exit_code, 0);
  ASSERT_EQ(RunApp("symfm6d_train", det + " --run-dir " + again_b).exit_code, 0);
  auto losses = [](const fs::path& metrics) {
    std::ifstream file(metrics);
    std::vector<double> values;
    for (std::string line; std::getline(file, line);) {
      const nlohmann::json j = nlohmann::json::parse(line);
      if (j.contains("loss")) values.push_back(j["loss"].get<double>());
    }
    return values;
  };
  const std::vector<double> losses_a = losses(fs::path(again_a) / "metrics.jsonl");
  EXPECT_EQ(losses_a.size(), 2u);
  EXPECT_EQ(losses_a, losses(fs::path(again_b) / "metrics.jsonl"));

  // A single-view FFB6D run's weights start a multi-view SyMFM6D run.
  const std::string single = (root / "single").string(), multi = (root / "multi").string();
  const RunResult one_view =
      RunApp("symfm6d_train", kTiny + "--set data.dataset=" + data +
                                  " model.model=ffb6d data.num_views=1 data.points_per_view=1024 "
                                  "train.max_steps=1 --run-dir " +
                                  single);
  ASSERT_EQ(one_view.exit_code, 0) << one_view.output;
  const RunResult from_single = RunApp(
      "symfm6d_train", kTiny + "--set data.dataset=" + data + " train.max_steps=1 " +
                           "train.init_checkpoint=" + single + "/last.pt --run-dir " + multi);
  ASSERT_EQ(from_single.exit_code, 0) << from_single.output;
  EXPECT_NE(from_single.output.find("initialised from"), std::string::npos) << from_single.output;

  // Evaluate the model on the test split.
  const std::string eval_out = (root / "eval").string();
  const std::string config = "--config " + run + "/config.yaml --no-progress ";
  const RunResult eval =
      RunApp("symfm6d_eval", config + "--checkpoint " + run + "/last.pt --out " + eval_out);
  ASSERT_EQ(eval.exit_code, 0) << eval.output;
  EXPECT_NE(eval.output.find("All (pooled)"), std::string::npos) << eval.output;
  for (const char* file : {"metrics.md", "metrics.csv", "metrics.json", "auc.png", "results.csv",
                           "groups.json", "overlays/000000_000000.png"}) {
    EXPECT_TRUE(fs::exists(fs::path(eval_out) / file)) << file;
  }
  const nlohmann::json metrics = ReadJson(fs::path(eval_out) / "metrics.json");
  // With ICP refinement the same evaluation runs through (its effect is measured by
  // scripts/ablations.sh; RefinePoseIcp has its own tests).
  const RunResult icp = RunApp("symfm6d_eval", config + "--set eval.icp=true --checkpoint " + run +
                                                   "/last.pt --out " + (root / "icp").string());
  ASSERT_EQ(icp.exit_code, 0) << icp.output;
  EXPECT_TRUE(fs::exists(root / "icp" / "metrics.md"));
  EXPECT_EQ(metrics["run"]["groups"].get<int>(), 1);
  EXPECT_GE(metrics["run"]["per_group_forward_s"].get<double>(), 0.0);

  // The same groups seen by view 0 alone, scored on the 3-view evaluation's list of objects (a
  // miss is an infinite error), and the paired comparison of the two.
  const std::string listed = "eval.instances_file=" + eval_out + "/instances.csv ";
  const std::string one_view_out = (root / "eval_1view").string();
  const RunResult one_view_eval =
      RunApp("symfm6d_eval",
             config + "--checkpoint " + run + "/last.pt --out " + one_view_out +
                 " --set data.num_views=1 data.points_per_view=1536 data.groups_file=" + eval_out +
                 "/groups.json " + listed);
  ASSERT_EQ(one_view_eval.exit_code, 0) << one_view_eval.output;
  const size_t listed_objects = CountLines(fs::path(eval_out) / "instances.csv");
  EXPECT_GT(listed_objects, 1u);
  EXPECT_EQ(CountLines(fs::path(one_view_out) / "instances.csv"), listed_objects);
  const std::string compare_out = (root / "compare").string();
  const RunResult compared = RunApp(
      "symfm6d_compare", "--a " + eval_out + "/instances.csv --b " + one_view_out +
                             "/instances.csv --label-a '3 views' --label-b '1 view' --resamples "
                             "200 --out " +
                             compare_out);
  ASSERT_EQ(compared.exit_code, 0) << compared.output;
  EXPECT_NE(compared.output.find("Decision rule"), std::string::npos) << compared.output;
  for (const char* file : {"compare.md", "compare.json", "compare.png"}) {
    EXPECT_TRUE(fs::exists(fs::path(compare_out) / file)) << file;
  }
  // A list of objects from other groups names the first one it cannot find.
  const std::string other_list = (root / "other_instances.csv").string();
  {
    std::ifstream in(fs::path(eval_out) / "instances.csv");
    std::string header;
    std::getline(in, header);
    std::ofstream(other_list) << header << "\n77,0,2,0,0,0.1,0.1,nan,nan\n";
  }
  const RunResult other_groups =
      RunApp("symfm6d_eval", config + "--checkpoint " + run + "/last.pt --out " +
                                 (root / "eval_other_list").string() +
                                 " --set eval.instances_file=" + other_list);
  EXPECT_EQ(other_groups.exit_code, 1) << other_groups.output;
  EXPECT_NE(other_groups.output.find("listed objects are not among the evaluated"),
            std::string::npos)
      << other_groups.output;
  EXPECT_NE(other_groups.output.find("scene 77 image 0 class 2"), std::string::npos)
      << other_groups.output;

  EXPECT_EQ(metrics["run"]["matching"].get<std::string>(), "bop");  // auto on BOP data.
  // ADD / ADD-S over the vertices of the models_eval meshes the generator wrote.
  EXPECT_EQ(metrics["run"]["eval_points"].get<std::string>().rfind("models_eval vertices (", 0), 0u)
      << metrics["run"].dump();
  // Scoring the results file it wrote gives a table as well (the same objects where the model
  // found them; objects it missed count as misses in both).
  const RunResult scored =
      RunApp("symfm6d_eval", "--results " + eval_out + "/results.csv --dataset " + data +
                                 " --out " + (root / "results_eval").string() + " --min-visib 0");
  if (CountLines(fs::path(eval_out) / "results.csv") > 1) {
    ASSERT_EQ(scored.exit_code, 0) << scored.output;
  } else {
    // An untrained model may detect nothing: then no result names an image, a clear error.
    EXPECT_EQ(scored.exit_code, 1) << scored.output;
    EXPECT_NE(scored.output.find("no result refers to an image"), std::string::npos)
        << scored.output;
  }

  // A results file with two estimates per object of test image 0: the exact pose with score 0.5
  // and one 0.5 m away with score 0.9. Matching by score (bop) takes the far one (every object
  // missed: AUC 0), the optimistic matching the exact one (AUC 100).
  const std::string two_per_object = (root / "two_per_object.csv").string();
  {
    const nlohmann::json gt = ReadJson(fs::path(data) / "test/000000/scene_gt.json");
    std::ofstream csv(two_per_object);
    csv << "scene_id,im_id,obj_id,score,R,t,time\n";
    for (const auto& record : gt["0"]) {
      std::string R;
      for (const auto& x : record["cam_R_m2c"]) R += (R.empty() ? "" : " ") + x.dump();
      const auto& t = record["cam_t_m2c"];
      const int obj = record["obj_id"].get<int>();
      csv << "0,0," << obj << ",0.5," << R << "," << t[0].dump() << " " << t[1].dump() << " "
          << t[2].dump() << ",-1\n";
      csv << "0,0," << obj << ",0.9," << R << "," << t[0].get<double>() + 500 << " " << t[1].dump()
          << " " << t[2].dump() << ",-1\n";
    }
  }
  const std::string by_score = (root / "by_score").string();
  const RunResult bop = RunApp("symfm6d_eval", "--results " + two_per_object + " --dataset " +
                                                   data + " --out " + by_score + " --min-visib 0");
  ASSERT_EQ(bop.exit_code, 0) << bop.output;
  EXPECT_NE(bop.output.find("Matching of estimates to ground truth: bop"), std::string::npos)
      << bop.output;
  const nlohmann::json bop_metrics = ReadJson(fs::path(by_score) / "metrics.json");
  EXPECT_GT(bop_metrics["all"]["instances"].get<int>(), 1);
  EXPECT_EQ(bop_metrics["all"]["adds_auc"].get<double>(), 0.0);
  EXPECT_EQ(bop_metrics["run"]["matching"].get<std::string>(), "bop");
  // The generator writes exact rotations: none was projected.
  EXPECT_GT(bop_metrics["run"]["gt_rotations_read"].get<int>(), 0);
  EXPECT_EQ(bop_metrics["run"]["gt_rotations_projected"].get<int>(), 0);
  const std::string by_error = (root / "by_error").string();
  const RunResult optimistic =
      RunApp("symfm6d_eval", "--results " + two_per_object + " --dataset " + data + " --out " +
                                 by_error + " --min-visib 0 --matching optimistic-lowest-error");
  ASSERT_EQ(optimistic.exit_code, 0) << optimistic.output;
  const nlohmann::json optimistic_metrics = ReadJson(fs::path(by_error) / "metrics.json");
  EXPECT_NEAR(optimistic_metrics["all"]["adds_auc"].get<double>(), 100.0, 1e-6);
  EXPECT_EQ(optimistic_metrics["run"]["matching"].get<std::string>(), "optimistic-lowest-error");

  // Inference on one BOP scene writes poses and an overlay per view.
  const std::string infer_out = (root / "infer").string();
  const RunResult infer = RunApp(
      "symfm6d_infer", config + "--checkpoint " + run + "/last.pt --dataset " + data +
                           " --split test --scene 0 --images 0,1,2 --ply --out " + infer_out);
  ASSERT_EQ(infer.exit_code, 0) << infer.output;
  const nlohmann::json poses = ReadJson(fs::path(infer_out) / "poses.json");
  EXPECT_EQ(poses["views"].get<int>(), 3);
  EXPECT_TRUE(poses["objects"].is_array());
  for (const char* file : {"overlay_0.png", "overlay_1.png", "overlay_2.png", "scene.ply"}) {
    EXPECT_TRUE(fs::exists(fs::path(infer_out) / file)) << file;
  }

  // A checkpoint of another architecture: an error that lists the mismatched tensors.
  const RunResult other =
      RunApp("symfm6d_eval", config + "--set model.head_width=32 --checkpoint " + run +
                                 "/last.pt --out " + (root / "other").string());
  EXPECT_EQ(other.exit_code, 1);
  EXPECT_NE(other.output.find("last.pt"), std::string::npos) << other.output;
  EXPECT_NE(other.output.find("head_width=32"), std::string::npos) << other.output;
  EXPECT_FALSE(fs::exists(root / "other" / "metrics.md"));

  // A truncated checkpoint is refused by name.
  fs::copy_file(fs::path(run) / "last.pt", root / "cut.pt");
  fs::resize_file(root / "cut.pt", fs::file_size(root / "cut.pt") / 2);
  const RunResult cut =
      RunApp("symfm6d_eval", config + "--checkpoint " + (root / "cut.pt").string() + " --out " +
                                 (root / "cut").string());
  EXPECT_EQ(cut.exit_code, 1);
  EXPECT_NE(cut.output.find("cut.pt"), std::string::npos) << cut.output;
}

TEST(Pipeline, ConfigTyposNameTheNearestKey) {
  const fs::path run = FreshDir("symfm6d_typo", true);
  const RunResult typo =
      RunApp("symfm6d_train", kTiny + "--set train.epoch=3 --run-dir " + (run / "r").string());
  EXPECT_EQ(typo.exit_code, 1);
  EXPECT_NE(typo.output.find("did you mean 'train.epochs'"), std::string::npos) << typo.output;
  EXPECT_FALSE(fs::exists(run / "r"));
}

TEST(Pipeline, CheckConfigRefusesWhatCannotWorkBeforeAnythingIsMade) {
  // scripts/main.sh runs this before it generates data.
  const std::string main = "--config " + kSource + "/configs/train/main.yaml --check-config";
  const RunResult valid = RunApp("symfm6d_train", main);
  EXPECT_EQ(valid.exit_code, 0) << valid.output;
  EXPECT_NE(valid.output.find("the configuration is valid"), std::string::npos) << valid.output;
  const RunResult bad = RunApp("symfm6d_train", main + " --set data.points_per_view=1000");
  EXPECT_EQ(bad.exit_code, 1) << bad.output;
  EXPECT_NE(bad.output.find("use --set data.points_per_view=1024"), std::string::npos)
      << bad.output;
  const RunResult ffb = RunApp("symfm6d_train", main + " --set model.model=ffb6d");
  EXPECT_EQ(ffb.exit_code, 1) << ffb.output;
  EXPECT_NE(ffb.output.find("model: ffb6d takes one view"), std::string::npos) << ffb.output;
}

TEST(Pipeline, AMissingDatasetIsNamed) {
  const fs::path run = FreshDir("symfm6d_missing", true);
  const RunResult missing =
      RunApp("symfm6d_train", kTiny + "--set data.dataset=" + (run / "nowhere").string() +
                                  " --run-dir " + (run / "r").string());
  EXPECT_EQ(missing.exit_code, 1);
  EXPECT_NE(missing.output.find("nowhere"), std::string::npos) << missing.output;
  EXPECT_FALSE(fs::exists(run / "r" / "last.pt"));
}

// SIGKILL at a random step, then --resume: the run ends exactly where an uninterrupted one does
// (deterministic CPU mode: one thread, fixed seed), and no checkpoint is ever half-written.
TEST(Pipeline, KilledTrainingResumesToTheSameResult) {
  const fs::path root = FreshDir("symfm6d_sigkill", true);
  const std::string data = (root / "data").string();
  ASSERT_EQ(RunApp("symfm6d_generate", "--config " + kSource +
                                           "/configs/generate/main.yaml --objects 2,13 "
                                           "--objects-min 2 --objects-max 2 --threads 1 "
                                           "--scenes 3 --out " +
                                           data)
                .exit_code,
            0);
  const std::string train = kTiny + "--set data.dataset=" + data +
                            " data.workers=0 train.epochs=3 data.val_split=none --seed 2";
  const std::string whole = (root / "whole").string(), killed = (root / "killed").string();
  ASSERT_EQ(RunApp("symfm6d_train", train + " --run-dir " + whole).exit_code, 0);

  // Start the same run in the background and kill it once it is past its first checkpoint,
  // somewhere in a later epoch (3 steps per epoch).
  const std::string command = std::string(SYMFM6D_APPS_DIR) + "/symfm6d_train " + train +
                              " --run-dir " + killed + " > " + (root / "log").string() +
                              " 2>&1 & echo $!";
  FILE* pipe = popen(command.c_str(), "r");
  ASSERT_NE(pipe, nullptr);
  int pid = 0;
  ASSERT_EQ(fscanf(pipe, "%d", &pid), 1);
  pclose(pipe);
  const fs::path metrics = fs::path(killed) / "metrics.jsonl";
  // Up to 10 min (a sanitizer build trains ~5x slower); a Release build gets there in seconds.
  for (int i = 0; i < 6000; ++i) {
    if (fs::exists(fs::path(killed) / "last.pt") && CountLines(metrics) >= 4) break;
    usleep(100 * 1000);
  }
  ASSERT_EQ(kill(pid, SIGKILL), 0);
  waitpid(pid, nullptr, 0);
  usleep(200 * 1000);
  const size_t lines_at_kill = CountLines(metrics);
  EXPECT_GE(lines_at_kill, 4u);
  EXPECT_LT(lines_at_kill, CountLines(fs::path(whole) / "metrics.jsonl"));  // Killed mid-run.
  const RunResult resumed = RunApp("symfm6d_train", train + " --run-dir " + killed + " --resume");
  ASSERT_EQ(resumed.exit_code, 0) << resumed.output;
  // The last epoch's losses of both runs are identical.
  auto last_losses = [](const fs::path& path, size_t n) {
    std::ifstream file(path);
    std::vector<double> values;
    for (std::string line; std::getline(file, line);) {
      const nlohmann::json j = nlohmann::json::parse(line);
      if (j.contains("loss")) values.push_back(j["loss"].get<double>());
    }
    return std::vector<double>(
        values.end() - static_cast<std::ptrdiff_t>(std::min(n, values.size())), values.end());
  };
  const std::vector<double> expected = last_losses(fs::path(whole) / "metrics.jsonl", 3);
  ASSERT_EQ(expected.size(), 3u);
  EXPECT_EQ(last_losses(metrics, 3), expected);
}

// Every file below `dir` (relative path → bytes).
std::map<std::string, std::string> FilesBelow(const fs::path& dir) {
  std::map<std::string, std::string> files;
  for (const auto& entry : fs::recursive_directory_iterator(dir)) {
    if (!entry.is_regular_file()) continue;
    std::ifstream file(entry.path(), std::ios::binary);
    files[fs::relative(entry.path(), dir).string()] =
        std::string((std::istreambuf_iterator<char>(file)), std::istreambuf_iterator<char>());
  }
  return files;
}

// SIGKILL the scene generator while it writes a scene: the half-written scene stays hidden in its
// temporary folder, every visible scene folder is complete, and a re-run with the same arguments
// completes the set with exactly the bytes of an uninterrupted run.
TEST(Pipeline, KilledGeneratorLeavesNoHalfSceneAndTheRerunCompletesTheSet) {
  const fs::path root = FreshDir("symfm6d_generate_kill", true);
  const std::string args = "--config " + kSource +
                           "/configs/generate/main.yaml --objects 2,13,19 --objects-min 3 "
                           "--objects-max 3 --width 640 --height 480 --threads 1 --scenes 6 "
                           "--seed 3 --out ";
  const fs::path whole = root / "whole", killed = root / "killed";
  const RunResult uninterrupted = RunApp("symfm6d_generate", args + whole.string());
  ASSERT_EQ(uninterrupted.exit_code, 0) << uninterrupted.output;

  const std::string command = std::string(SYMFM6D_APPS_DIR) + "/symfm6d_generate " + args +
                              killed.string() + " > " + (root / "log").string() + " 2>&1 & echo $!";
  FILE* pipe = popen(command.c_str(), "r");
  ASSERT_NE(pipe, nullptr);
  int pid = 0;
  ASSERT_EQ(fscanf(pipe, "%d", &pid), 1);
  pclose(pipe);
  // Kill once scene 0 is complete and a later scene is half-way through being written: its
  // temporary folder holds some of its images.
  const fs::path train = killed / "train";
  auto half_written = [&] {
    std::error_code error;
    if (!fs::is_directory(train / "000000", error)) return false;
    for (const auto& entry : fs::directory_iterator(train, error)) {
      const std::string name = entry.path().filename().string();
      if (name.size() > 4 && name[0] == '.' && name.substr(name.size() - 4) == ".tmp" &&
          !fs::is_empty(entry.path() / "rgb", error))
        return true;
    }
    return false;
  };
  bool caught = false;
  for (int i = 0; i < 60000 && !caught; ++i) {  // Up to 60 s.
    caught = half_written();
    if (!caught) usleep(1000);
  }
  ASSERT_EQ(kill(pid, SIGKILL), 0);
  waitpid(pid, nullptr, 0);
  ASSERT_TRUE(caught) << "the generator finished before a scene was caught half-written";

  // Visible scene folders are complete (byte-identical to the uninterrupted run's); the scene
  // being written is only in a hidden temporary.
  const std::map<std::string, std::string> expected = FilesBelow(whole / "train");
  int visible = 0, hidden = 0;
  for (const auto& entry : fs::directory_iterator(train)) {
    const std::string name = entry.path().filename().string();
    if (name[0] == '.') {
      ++hidden;
      continue;
    }
    ++visible;
    const std::map<std::string, std::string> got = FilesBelow(entry.path());
    size_t expected_files = 0;
    for (const auto& [path, bytes] : expected) {
      if (path.rfind(name + "/", 0) != 0) continue;
      ++expected_files;
      const auto it = got.find(path.substr(name.size() + 1));
      ASSERT_TRUE(it != got.end()) << "scene " << name << " lacks " << path;
      EXPECT_TRUE(it->second == bytes) << path << " differs from the uninterrupted run's";
    }
    EXPECT_EQ(got.size(), expected_files) << "scene " << name;
  }
  EXPECT_GE(visible, 1);
  EXPECT_LT(visible, 6) << "killed after the last scene";
  EXPECT_EQ(hidden, 1);

  // The re-run removes the temporary, writes the missing scenes and ends with the same set.
  const RunResult rerun = RunApp("symfm6d_generate", args + killed.string());
  ASSERT_EQ(rerun.exit_code, 0) << rerun.output;
  EXPECT_NE(rerun.output.find("removed 1 half-written scene"), std::string::npos) << rerun.output;
  EXPECT_NE(rerun.output.find(std::to_string(visible) + " of 6 scenes already written"),
            std::string::npos)
      << rerun.output;
  const std::map<std::string, std::string> completed = FilesBelow(train);
  ASSERT_EQ(completed.size(), expected.size());
  for (const auto& [path, bytes] : expected) {
    const auto it = completed.find(path);
    ASSERT_TRUE(it != completed.end()) << path;
    EXPECT_TRUE(it->second == bytes) << path << " differs from the uninterrupted run's";
  }
  auto bytes_of = [](const fs::path& path) {
    std::ifstream file(path, std::ios::binary);
    return std::string((std::istreambuf_iterator<char>(file)), std::istreambuf_iterator<char>());
  };
  for (const char* file : {"models/models_info.json", "models/obj_000002.ply", "camera.json"}) {
    EXPECT_FALSE(bytes_of(killed / file).empty()) << file;
    EXPECT_TRUE(bytes_of(killed / file) == bytes_of(whole / file)) << file;
  }
}

}  // namespace
