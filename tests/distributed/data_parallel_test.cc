// Data-parallel training of the real network through engine::Train: two ranks (two threads of
// this process, joined through a TCPStore on 127.0.0.1 and Gloo, exactly as two processes would)
// against one process trained on the same global batches, and resuming with another number of
// processes. Deterministic CPU mode: one torch thread; no dropout (its masks are per process).
#include "symfm6d/core/check.h"
#include "symfm6d/distributed/launch.h"
#include "symfm6d/distributed/process_group.h"
#include "symfm6d/engine/trainer.h"

#include <gtest/gtest.h>

#include <exception>
#include <filesystem>
#include <functional>
#include <map>
#include <thread>

#include "tests/testing/training_fixtures.h"
#include "tests/testing/two_ranks.h"

namespace symfm6d::engine {
namespace {

namespace fs = std::filesystem;

using testing::SyntheticSource;

// The tiny network without dropout (its masks are per process); the same weights on every call
// (rank 1's would be broadcast from rank 0 anyway).
models::PoseNet Model() { return testing::TinyModel(/*dropout=*/false); }

// Random relief, a moving box, 2048 points per view (rounding-level agreement needs batch norm
// over enough values).
SyntheticSource Source() {
  testing::SyntheticSourceOptions options;
  options.points_per_view = 2048;
  options.relief = true;
  options.moving_box = true;
  options.seed = 11;
  return SyntheticSource(8, options);
}

TrainerOptions Options(const std::string& name, int batch_size, int64_t max_steps) {
  const std::string run_dir = testing::TestRunDir(name);
  TrainerOptions options;
  options.epochs = 1;
  options.batch_size = batch_size;
  // SGD: its update is linear in the gradient, so rounding stays rounding (Adam's first steps
  // are about lr·sign(g), which turns rounding in near-zero gradients into 2·lr).
  options.optimizer = TrainerOptions::Optimizer::kSgd;
  options.lr = 1e-3;
  options.momentum = 0.9;
  options.run_dir = run_dir;
  options.architecture = "symfm6d tiny";
  options.progress = false;
  options.max_steps = max_steps;
  options.clip_grad_norm = 10;  // As configs/train/main.yaml.
  options.sync_bn = true;       // Ignored by one process (its batch norm sees the whole batch).
  return options;
}

// Trains `options.max_steps` steps with two ranks of options.batch_size each; returns rank 0's
// model and the report of each rank.
models::PoseNet TrainOnTwoRanks(BatchSource& source,
                                const TrainerOptions& options,
                                std::array<TrainReport, 2>* reports) {
  std::array<models::PoseNet, 2> models{Model(), Model()};
  testing::OnTwoRanks(
      [&](std::shared_ptr<distributed::ProcessGroup> group) {
        const int rank = group->rank();
        TrainerOptions mine = options;
        mine.group = group;
        Train(models[static_cast<size_t>(rank)], source, mine, nullptr,
              &(*reports)[static_cast<size_t>(rank)]);
      },
      /*timeout_s=*/60);
  return models[0];
}

// max |a − b| over every parameter, and over every floating-point buffer relative to its size
// (|a − b| / max(1, |b|): running variances of raw pixel values reach ~900, where float32
// rounding alone is ~1e-4).
double MaxDifference(const models::PoseNet& a, const models::PoseNet& b) {
  double worst = 0;
  const auto bp = b->named_parameters();
  for (const auto& p : a->named_parameters()) {
    worst = std::max(worst, (p.value() - bp[p.key()]).abs().max().item<double>());
  }
  const auto bb = b->named_buffers();
  for (const auto& item : a->named_buffers()) {
    const torch::Tensor& other = bb[item.key()];
    if (!item.value().is_floating_point()) {
      EXPECT_TRUE(torch::equal(item.value(), other)) << item.key();
      continue;
    }
    const torch::Tensor relative = (item.value() - other).abs() / other.abs().clamp_min(1);
    worst = std::max(worst, relative.max().item<double>());
  }
  return worst;
}

// How far training moved the parameters (so that "equal within 1e-5" means something).
double MaxChange(const models::PoseNet& trained) {
  const models::PoseNet initial = Model();
  double change = 0;
  const auto ip = initial->named_parameters();
  for (const auto& p : trained->named_parameters()) {
    change = std::max(change, (p.value() - ip[p.key()]).abs().max().item<double>());
  }
  return change;
}

// Float32 rounding differs between the two runs (sums in other orders) and this network
// amplifies it step by step (measured with these samples: 1.5e-8 after one step, 4e-6 after two,
// 2e-5 after three, 7e-5 after four), so the runs are compared after two steps.
TEST(DataParallel, TwoRanksEndEqualToOneProcessOnTheSameGlobalBatches) {
  torch::set_num_threads(1);
  SyntheticSource source = Source();
  models::PoseNet single = Model();
  const int steps = 2;
  Train(single, source, Options("dp_single", 2, steps));

  std::array<TrainReport, 2> reports;
  const models::PoseNet rank0 = TrainOnTwoRanks(source, Options("dp_two", 1, steps), &reports);
  for (const TrainReport& r : reports) {
    EXPECT_EQ(r.world_size, 2);
    EXPECT_EQ(r.steps, steps);
    EXPECT_GT(r.sync_bn_layers, 0);
    EXPECT_EQ(r.replica_max_abs_diff, 0.0) << "the ranks' parameters differ";
  }
  const double change = MaxChange(single);
  const double diff = MaxDifference(single, rank0);
  std::printf("%d steps: parameters moved up to %.3g; two ranks vs one process: %.3g\n", steps,
              change, diff);
  EXPECT_GT(change, 1e-4);  // Ten times the tolerance below at least (about 5e-4 with these data).
  EXPECT_LE(diff, 1e-5);
}

// One step with one number of processes, a checkpoint, one more with the other: equal to two
// steps without interruption.
TEST(DataParallel, ResumingWithAnotherNumberOfProcessesContinuesTheSameRun) {
  torch::set_num_threads(1);
  SyntheticSource source = Source();
  models::PoseNet uninterrupted = Model();
  Train(uninterrupted, source, Options("dp_uninterrupted", 2, 2));

  std::array<TrainReport, 2> reports;
  {
    // Two processes, then one.
    const TrainerOptions first = Options("dp_two_then_one", 1, 1);
    TrainOnTwoRanks(source, first, &reports);
    TrainerOptions second = first;
    second.batch_size = 2;
    second.max_steps = 2;
    second.resume = true;
    models::PoseNet resumed = Model();
    TrainReport report;
    Train(resumed, source, second, nullptr, &report);
    EXPECT_EQ(report.steps, 1);
    const double diff = MaxDifference(uninterrupted, resumed);
    std::printf("2 + 1 processes vs uninterrupted: %.3g\n", diff);
    EXPECT_LE(diff, 1e-5);
  }
  {
    // One process, then two.
    TrainerOptions first = Options("dp_one_then_two", 2, 1);
    models::PoseNet model = Model();
    Train(model, source, first);
    TrainerOptions second = first;
    second.batch_size = 1;
    second.max_steps = 2;
    second.resume = true;
    const models::PoseNet resumed = TrainOnTwoRanks(source, second, &reports);
    EXPECT_EQ(reports[1].steps, 1);
    EXPECT_EQ(reports[1].replica_max_abs_diff, 0.0);
    const double diff = MaxDifference(uninterrupted, resumed);
    std::printf("1 + 2 processes vs uninterrupted: %.3g\n", diff);
    EXPECT_LE(diff, 1e-5);
  }
}

}  // namespace
}  // namespace symfm6d::engine
