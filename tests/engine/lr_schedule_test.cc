#include "symfm6d/engine/lr_schedule.h"

#include "symfm6d/core/check.h"

#include <gtest/gtest.h>

namespace symfm6d::engine {
namespace {

TEST(CyclicLr, TriangularUpAndDown) {
  CyclicLr lr;
  lr.base_lr = 1e-5;
  lr.max_lr = 1e-3;
  lr.step_size_up = 10;
  lr.step_size_down = 10;
  EXPECT_DOUBLE_EQ(lr.At(0), 1e-5);
  EXPECT_DOUBLE_EQ(lr.At(5), 1e-5 + 0.5 * (1e-3 - 1e-5));
  EXPECT_DOUBLE_EQ(lr.At(10), 1e-3);
  EXPECT_DOUBLE_EQ(lr.At(15), 1e-5 + 0.5 * (1e-3 - 1e-5));
  EXPECT_DOUBLE_EQ(lr.At(20), 1e-5);  // Next cycle.
  lr.max_lr = 1e-6;
  EXPECT_THROW(lr.At(0), core::Error);
}

TEST(WarmupCosineLr, WarmsUpLinearlyThenEndsAtItsLowestRate) {
  WarmupCosineLr lr;
  lr.peak_lr = 1e-3;
  lr.min_lr = 1e-5;
  lr.warmup_steps = 4;
  lr.total_steps = 25;  // Decay over iterations 4..24.
  EXPECT_DOUBLE_EQ(lr.At(0), 0.2e-3);
  EXPECT_DOUBLE_EQ(lr.At(3), 0.8e-3);
  EXPECT_DOUBLE_EQ(lr.At(4), 1e-3);
  EXPECT_NEAR(lr.At(14), 0.5 * (1e-3 + 1e-5), 1e-12);  // Half-way down the cosine.
  EXPECT_DOUBLE_EQ(lr.At(24), 1e-5);                   // The last step: the lowest rate.
  EXPECT_DOUBLE_EQ(lr.At(100), 1e-5);
  for (int64_t i = 5; i < 25; ++i) EXPECT_LT(lr.At(i), lr.At(i - 1)) << i;
  lr.warmup_steps = 30;  // All warm-up.
  EXPECT_DOUBLE_EQ(lr.At(40), 1e-3);
  lr.min_lr = 2e-3;
  EXPECT_THROW(lr.At(0), core::Error);
}

TEST(ReduceOnPlateau, HalvesAfterPatienceEpochsWithoutImprovement) {
  ReduceOnPlateau::Options options;
  options.initial_lr = 1e-4;
  options.patience = 2;
  ReduceOnPlateau schedule(options);
  EXPECT_DOUBLE_EQ(schedule.Update(1.0), 1e-4);
  EXPECT_DOUBLE_EQ(schedule.Update(0.9), 1e-4);   // Better.
  EXPECT_DOUBLE_EQ(schedule.Update(0.95), 1e-4);  // Bad 1.
  EXPECT_DOUBLE_EQ(schedule.Update(0.9), 1e-4);   // Bad 2 (not a relative improvement).
  EXPECT_DOUBLE_EQ(schedule.Update(0.91), 5e-5);  // Bad 3 > patience: halve.
  ReduceOnPlateau restored(options);
  restored.FromJson(schedule.ToJson());
  EXPECT_DOUBLE_EQ(restored.lr(), 5e-5);
  EXPECT_DOUBLE_EQ(restored.Update(0.5), 5e-5);
  EXPECT_THROW(schedule.Update(NAN), core::Error);
  EXPECT_THROW(restored.FromJson("{"), core::Error);
}

TEST(SetLearningRate, ChangesEveryGroup) {
  torch::nn::Linear linear(2, 2);
  torch::optim::Adam adam(linear->parameters(), torch::optim::AdamOptions(1e-3));
  SetLearningRate(adam, 3e-4);
  EXPECT_DOUBLE_EQ(static_cast<torch::optim::AdamOptions&>(adam.param_groups()[0].options()).lr(),
                   3e-4);
}

}  // namespace
}  // namespace symfm6d::engine
