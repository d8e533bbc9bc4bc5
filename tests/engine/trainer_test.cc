#include "symfm6d/engine/trainer.h"

#include "symfm6d/core/check.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "tests/testing/synthetic_source.h"
#include <unistd.h>

namespace symfm6d::engine {
namespace {

namespace fs = std::filesystem;

using testing::SyntheticSource;
using testing::SyntheticSourceOptions;

models::PoseNet TinyModel() {
  torch::manual_seed(0);
  models::ModelOptions options;
  options.resnet_depth(18).randla_widths({8, 16, 32, 64}).head_width(16);
  return models::CreateModel("symfm6d", options);
}

// Every run directory of these tests is removed when the test binary exits (checkpoints of the
// tiny network with its Adam state are about 250 MB each).
struct RunDirs {
  std::vector<std::string> dirs;
  ~RunDirs() {
    for (const std::string& d : dirs) fs::remove_all(d);
  }
};
RunDirs g_run_dirs;

// `name` with this process's id, so that concurrent runs of the suite (a Release and a sanitizer
// build, say) never share a run directory.
TrainerOptions Options(const std::string& name) {
  const std::string run_dir = name + "." + std::to_string(::getpid());
  g_run_dirs.dirs.push_back(run_dir);
  TrainerOptions options;
  options.epochs = 2;
  options.batch_size = 2;
  options.lr = 1e-3;
  options.run_dir = run_dir;
  options.architecture = "symfm6d tiny";
  options.progress = false;
  options.clip_grad_norm = 10.0;
  fs::remove_all(run_dir);
  return options;
}

TEST(Train, RunsEpochsWritesCheckpointsAndMetrics) {
  torch::set_num_threads(1);
  models::PoseNet model = TinyModel();
  SyntheticSource source(4);
  const TrainerOptions options = Options(::testing::TempDir() + "/train_basic");
  int validations = 0;
  const std::vector<EpochSummary> summaries = Train(model, source, options, [&](models::PoseNet&) {
    ++validations;
    return std::make_pair(1.0 / validations, 10.0 * validations);
  });
  ASSERT_EQ(summaries.size(), 2u);
  EXPECT_EQ(validations, 2);
  EXPECT_GT(summaries[0].train_loss, 0.0);
  EXPECT_TRUE(IsValidCheckpoint(options.run_dir + "/last.pt"));
  EXPECT_TRUE(IsValidCheckpoint(options.run_dir + "/best.pt"));
  std::ifstream metrics(options.run_dir + "/metrics.jsonl");
  int lines = 0;
  for (std::string line; std::getline(metrics, line);) ++lines;
  EXPECT_EQ(lines, 4 + 2);  // 4 steps, 2 validations.
}

TEST(Train, ResumingAnInterruptedRunGivesTheSameParameters) {
  torch::set_num_threads(1);
  SyntheticSource source(4);
  models::PoseNet uninterrupted = TinyModel();
  Train(uninterrupted, source, Options(::testing::TempDir() + "/train_full"));

  TrainerOptions options = Options(::testing::TempDir() + "/train_resumed");
  models::PoseNet first = TinyModel();
  options.max_steps = 1;  // Stops in the middle of epoch 1.
  Train(first, source, options);
  options.max_steps = -1;
  options.resume = true;
  models::PoseNet resumed = TinyModel();
  Train(resumed, source, options);
  for (const auto& p : uninterrupted->named_parameters()) {
    ASSERT_TRUE(torch::equal(p.value(), resumed->named_parameters()[p.key()])) << p.key();
  }
}

TEST(Train, UnusableSamplesAreSkippedAndCounted) {
  models::PoseNet model = TinyModel();
  SyntheticSourceOptions with_bad;
  with_bad.bad_index = 3;
  SyntheticSource source(4, with_bad);
  TrainerOptions options = Options(::testing::TempDir() + "/train_skip");
  options.epochs = 1;
  const std::vector<EpochSummary> summaries = Train(model, source, options);
  EXPECT_EQ(summaries[0].skipped, 1);
}

TEST(Train, ANanLossStopsWithAMessageAndKeepsTheLastCheckpoint) {
  models::PoseNet model = TinyModel();
  SyntheticSourceOptions nan_targets;
  nan_targets.nan_targets = true;
  SyntheticSource good(2), bad(2, nan_targets);
  TrainerOptions options = Options(::testing::TempDir() + "/train_nan");
  options.epochs = 1;
  Train(model, good, options);
  const auto before = fs::last_write_time(options.run_dir + "/last.pt");
  options.epochs = 2;
  options.resume = true;
  try {
    Train(model, bad, options);
    FAIL() << "no throw";
  } catch (const core::Error& e) {
    EXPECT_NE(std::string(e.what()).find("the loss is nan"), std::string::npos) << e.what();
  }
  EXPECT_EQ(fs::last_write_time(options.run_dir + "/last.pt"), before);
  EXPECT_TRUE(IsValidCheckpoint(options.run_dir + "/last.pt"));
}

TEST(TrainerOptions, InvalidValuesNameTheKey) {
  TrainerOptions options;
  options.run_dir = "x";
  options.epochs = 0;
  try {
    options.Check();
    FAIL();
  } catch (const core::Error& e) {
    EXPECT_NE(std::string(e.what()).find("train.epochs"), std::string::npos);
  }
}

}  // namespace
}  // namespace symfm6d::engine
