#include "symfm6d/engine/trainer.h"

#include "symfm6d/core/check.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "tests/testing/training_fixtures.h"

namespace symfm6d::engine {
namespace {

namespace fs = std::filesystem;

using testing::SyntheticSource;
using testing::SyntheticSourceOptions;
using testing::TinyModel;

TrainerOptions Options(const std::string& name) {
  const std::string run_dir = testing::TestRunDir(name);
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
