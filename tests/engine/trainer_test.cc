#include "symfm6d/engine/trainer.h"

#include "symfm6d/core/check.h"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <optional>
#include <vector>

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
  for (std::string line; std::getline(metrics, line);) {
    ++lines;
    const nlohmann::json row = nlohmann::json::parse(line);
    if (!row.contains("kp")) continue;
    // Every step: the learning rate and the gradient norms of the heads and of the trunk.
    EXPECT_DOUBLE_EQ(row["lr"].get<double>(), options.lr) << line;
    for (const char* group : {"grad_seg_head", "grad_kp_head", "grad_ctr_head", "grad_trunk"}) {
      ASSERT_TRUE(row.contains(group)) << line;
      EXPECT_GT(row[group].get<double>(), 0.0) << group << ": " << line;
      EXPECT_TRUE(std::isfinite(row[group].get<double>())) << line;
    }
  }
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

// On a GPU: batches go to the model's device (from pinned host memory, without blocking), the
// forward pass runs under bfloat16 autocast, and the checkpoint written from the GPU loads into a
// CPU model with the same values. Skips itself without a GPU (scripts/gpu_check.sh runs it).
TEST(Train, OnCudaWithAutocastWritesACheckpointThatLoadsOnTheCpu_CUDA) {
  if (!torch::cuda::is_available()) GTEST_SKIP() << "no CUDA device";
  models::PoseNet model = TinyModel();
  model->to(torch::kCUDA);
  SyntheticSource source(2);
  TrainerOptions options = Options(::testing::TempDir() + "/train_cuda");
  options.epochs = 1;
  options.amp = true;
  const std::vector<EpochSummary> summaries = Train(model, source, options);
  ASSERT_EQ(summaries.size(), 1u);
  EXPECT_TRUE(std::isfinite(summaries[0].train_loss));
  const auto on_gpu = model->named_parameters();
  for (const auto& item : on_gpu) EXPECT_TRUE(item.value().is_cuda()) << item.key();
  models::PoseNet on_cpu = TinyModel();
  LoadCheckpoint(options.run_dir + "/last.pt", *on_cpu, nullptr, nullptr, options.architecture);
  for (const auto& item : on_cpu->named_parameters()) {
    ASSERT_TRUE(on_gpu.contains(item.key())) << item.key();
    EXPECT_FALSE(item.value().is_cuda());
    EXPECT_TRUE(torch::equal(item.value(), on_gpu[item.key()].cpu())) << item.key();
  }
}

// Sample i of `inner` as sample i - offset.
class ShiftedSource : public BatchSource {
 public:
  ShiftedSource(BatchSource& inner, int64_t offset) : inner_(inner), offset_(offset) {}
  int64_t size() const override { return inner_.size() - offset_; }
  std::optional<data::Batch> Get(int64_t epoch, int64_t index) override {
    return inner_.Get(epoch, index + offset_);
  }

 private:
  BatchSource& inner_;
  int64_t offset_;
};

// The running statistics of every batch norm, in module order.
std::vector<torch::Tensor> RunningStatistics(models::PoseNet& model) {
  std::vector<torch::Tensor> stats;
  for (const auto& m : model->modules()) {
    if (auto* bn = dynamic_cast<torch::nn::BatchNorm1dImpl*>(m.get())) {
      stats.push_back(bn->running_mean.clone());
      stats.push_back(bn->running_var.clone());
    }
    if (auto* bn = dynamic_cast<torch::nn::BatchNorm2dImpl*>(m.get())) {
      stats.push_back(bn->running_mean.clone());
      stats.push_back(bn->running_var.clone());
    }
  }
  return stats;
}

// Precise BN: the statistics become those of the samples together (the mean of their means; the
// mean of their variances plus the variance of their means), whatever they were before; the
// momenta are kept.
TEST(RecomputeBatchNormStatistics, GivesTheStatisticsOfTheSamplesTogether) {
  models::PoseNet model = TinyModel(/*dropout=*/false);
  SyntheticSourceOptions relief;
  relief.relief = true;
  SyntheticSource source(3, relief);
  ShiftedSource second(source, 1);
  EXPECT_EQ(RecomputeBatchNormStatistics(model, source, 0, 1), 1);
  const std::vector<torch::Tensor> first_only = RunningStatistics(model);
  EXPECT_EQ(RecomputeBatchNormStatistics(model, second, 0, 1), 1);
  const std::vector<torch::Tensor> second_only = RunningStatistics(model);
  for (const torch::Tensor& buffer : model->buffers()) {
    if (buffer.is_floating_point()) buffer.fill_(3.0);  // Garbage statistics.
  }
  EXPECT_EQ(RecomputeBatchNormStatistics(model, source, 0, 2), 2);
  EXPECT_TRUE(model->is_training());
  const std::vector<torch::Tensor> both = RunningStatistics(model);
  ASSERT_GT(both.size(), 20u);
  ASSERT_EQ(both.size(), first_only.size());
  double largest_change = 0;
  for (size_t i = 0; i < both.size(); ++i) {
    // Pairs of (mean, variance): the mean of the means; the mean of the variances plus the
    // variance of the two means, ((m1 − m2) / 2)².
    torch::Tensor expected = 0.5 * (first_only[i] + second_only[i]);
    if (i % 2 == 1) {
      const torch::Tensor half = 0.5 * (first_only[i - 1] - second_only[i - 1]);
      expected = expected + half * half;
    }
    EXPECT_TRUE(torch::allclose(both[i], expected, 1e-4, 1e-6)) << "statistic " << i;
    largest_change =
        std::max(largest_change, (first_only[i] - second_only[i]).abs().max().item<double>());
  }
  EXPECT_GT(largest_change, 1e-3);  // The two samples differ: the average is not trivial.
  EXPECT_EQ(RecomputeBatchNormStatistics(model, source, 0, 10), 3);  // The source has three.
  int64_t momenta = 0;
  for (const auto& m : model->modules()) {
    if (auto* bn = dynamic_cast<torch::nn::BatchNorm1dImpl*>(m.get())) {
      ASSERT_TRUE(bn->options.momentum().has_value());
      ++momenta;
    }
  }
  EXPECT_GT(momenta, 0);
}

// A run stopped by max_steps in the middle of an epoch ends with precise statistics, as one that
// ends with its epoch: its last checkpoint is what an experiment evaluates.
TEST(Train, StoppingAtMaxStepsMidEpochEndsWithPreciseStatistics) {
  torch::set_num_threads(1);
  models::PoseNet model = TinyModel(/*dropout=*/false);
  SyntheticSourceOptions relief;
  relief.relief = true;
  SyntheticSource source(4, relief);
  TrainerOptions options = Options(::testing::TempDir() + "/train_precise_stop");
  options.max_steps = 1;  // 1 of the epoch's 2 steps.
  options.precise_bn_samples = 2;
  Train(model, source, options);
  const std::vector<torch::Tensor> trained = RunningStatistics(model);
  EXPECT_EQ(RecomputeBatchNormStatistics(model, source, 0, 2), 2);
  const std::vector<torch::Tensor> recomputed = RunningStatistics(model);
  ASSERT_EQ(trained.size(), recomputed.size());
  ASSERT_GT(trained.size(), 20u);
  for (size_t i = 0; i < trained.size(); ++i) {
    EXPECT_TRUE(torch::allclose(trained[i], recomputed[i], 1e-4, 1e-6)) << "statistic " << i;
  }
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
