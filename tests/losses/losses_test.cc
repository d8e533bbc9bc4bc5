#include "symfm6d/losses/losses.h"

#include "symfm6d/core/check.h"

#include <gtest/gtest.h>

#include <cmath>

namespace symfm6d::losses {
namespace {

TEST(FocalLoss, GammaZeroIsCrossEntropyAndGammaTwoMatchesByHand) {
  const torch::Tensor logits =
      torch::tensor({2.0f, 0.0f, 0.5f, 1.0f}).view({1, 2, 2});  // [B=1, C=2, N=2]
  const torch::Tensor labels = torch::tensor({0, 1}, torch::kInt64).view({1, 2});
  // Point 0: logits (2, 0.5), label 0; point 1: logits (0, 1), label 1.
  const double p0 = std::exp(2.0) / (std::exp(2.0) + std::exp(0.5));
  const double p1 = std::exp(1.0) / (std::exp(0.0) + std::exp(1.0));
  EXPECT_NEAR(FocalLoss(logits, labels, 0.0).item<double>(), 0.5 * (-std::log(p0) - std::log(p1)),
              1e-6);
  const double expected =
      0.5 * (-(1 - p0) * (1 - p0) * std::log(p0) - (1 - p1) * (1 - p1) * std::log(p1));
  EXPECT_NEAR(FocalLoss(logits, labels, 2.0).item<double>(), expected, 1e-6);
}

TEST(OffsetL1Loss, NormalisedByForegroundPointsPerBatchAndSummedOverKeypoints) {
  // B = 1, N = 3 (two foreground), K = 2.
  torch::Tensor pred = torch::zeros({1, 3, 2, 3});
  const torch::Tensor target = torch::zeros({1, 3, 2, 3});
  pred[0][0][0][0] = 1.0;   // fg point 0, kp 0: |1|
  pred[0][1][1][2] = -2.0;  // fg point 1, kp 1: |−2|
  pred[0][2][0][1] = 5.0;   // background: ignored
  const torch::Tensor labels = torch::tensor({3, 3, 0}, torch::kInt64).view({1, 3});
  EXPECT_NEAR(OffsetL1Loss(pred, target, labels).item<double>(), 1.0 / 2.001 + 2.0 / 2.001, 1e-6);
}

// Two objects (classes 1 and 2) of two points each, K = 1, S = 3 hypotheses; class 2 has only two.
data::Targets SymTargets() {
  data::Targets t;
  t.labels = torch::tensor({1, 1, 2, 2, 0}, torch::kInt64).view({1, 5});
  t.instances = torch::tensor({0, 0, 1, 1, -1}, torch::kInt64).view({1, 5});
  t.sym_kp_offsets = torch::zeros({1, 5, 3, 1, 3});
  for (int s = 0; s < 3; ++s) {
    for (int i = 0; i < 4; ++i)
      t.sym_kp_offsets[0][i][s][0][0] = static_cast<float>(s);  // Hypothesis s: x = s.
  }
  t.sym_ctr_offsets = torch::zeros({1, 5, 3, 3});
  t.sym_valid = torch::zeros({1, 5, 3}, torch::kBool);
  t.sym_valid[0].slice(0, 0, 2).fill_(true);                 // Class 1: all 3 valid.
  t.sym_valid[0].slice(0, 2, 4).slice(1, 0, 2).fill_(true);  // Class 2: hypotheses 0, 1.
  t.sym_valid[0][4][0] = true;
  t.kp_offsets = t.sym_kp_offsets.select(2, 0);
  t.ctr_offsets = torch::zeros({1, 5, 1, 3});
  return t;
}

models::ModelOutput Output(float class1_x, float class2_x) {
  models::ModelOutput out;
  out.seg_logits = torch::zeros({1, 3, 5}, torch::requires_grad());
  torch::Tensor kp = torch::zeros({1, 1, 5, 3});
  kp[0][0][0][0] = class1_x;
  kp[0][0][1][0] = class1_x;
  kp[0][0][2][0] = class2_x;
  kp[0][0][3][0] = class2_x;
  out.kp_offsets = kp.requires_grad_();
  out.ctr_offsets = torch::zeros({1, 1, 5, 3}, torch::requires_grad());
  return out;
}

TEST(ComputeLoss, SymmetryAwareLossPicksTheClosestValidHypothesisPerObject) {
  const data::Targets targets = SymTargets();
  LossOptions options;
  // Class 1 predicts hypothesis 2 exactly; class 2 is closest to hypothesis 2, which it lacks.
  const LossTerms aware = ComputeLoss(Output(2.f, 2.f), targets, options);
  EXPECT_EQ(aware.chosen_hypothesis[0][0].item<int64_t>(), 2);
  EXPECT_EQ(aware.chosen_hypothesis[0][2].item<int64_t>(), 1);
  EXPECT_EQ(aware.chosen_hypothesis[0][4].item<int64_t>(), 0);
  // Remaining error: class 2's points are 1 away from hypothesis 1: (1 + 1) / (4 + 1e-3).
  EXPECT_NEAR(aware.kp.item<double>(), 2.0 / 4.001, 1e-6);
  options.symmetry_aware = false;
  const LossTerms plain = ComputeLoss(Output(2.f, 2.f), targets, options);
  EXPECT_EQ(plain.chosen_hypothesis.abs().sum().item<int64_t>(), 0);
  EXPECT_NEAR(plain.kp.item<double>(), 8.0 / 4.001, 1e-6);
}

// Two instances of one symmetric class in different poses: each instance's prediction matches
// another hypothesis, and each must get its own (one choice per class would give both the
// hypothesis of their summed scores).
TEST(ComputeLoss, TwoInstancesOfOneClassChooseTheirHypothesesApart) {
  data::Targets targets = SymTargets();
  targets.labels = torch::tensor({4, 4, 4, 4, 4, 4, 0}, torch::kInt64).view({1, 7});
  targets.instances = torch::tensor({0, 0, 0, 1, 1, 1, -1}, torch::kInt64).view({1, 7});
  // Hypothesis s: x = s for instance 0, x = 10 + s for instance 1 (its other pose).
  targets.sym_kp_offsets = torch::zeros({1, 7, 3, 1, 3});
  for (int s = 0; s < 3; ++s) {
    for (int i = 0; i < 6; ++i)
      targets.sym_kp_offsets[0][i][s][0][0] = static_cast<float>(i < 3 ? s : 10 + s);
  }
  targets.sym_ctr_offsets = torch::zeros({1, 7, 3, 3});
  targets.sym_valid = torch::ones({1, 7, 3}, torch::kBool);
  targets.kp_offsets = targets.sym_kp_offsets.select(2, 0);
  targets.ctr_offsets = torch::zeros({1, 7, 1, 3});
  models::ModelOutput out;
  out.seg_logits = torch::zeros({1, 5, 7});
  // Instance 0 predicts its hypothesis 2 exactly, instance 1 its hypothesis 0 (x = 10), except
  // for one point at 11.4: summed over the class, hypothesis 2 would win for both.
  const torch::Tensor kp =
      torch::tensor({2.f, 2.f, 2.f, 10.f, 10.f, 11.4f, 0.f}).view({1, 1, 7, 1});
  out.kp_offsets = torch::cat({kp, torch::zeros({1, 1, 7, 2})}, 3);
  out.ctr_offsets = torch::zeros({1, 1, 7, 3});
  const LossTerms terms = ComputeLoss(out, targets, LossOptions());
  for (int i = 0; i < 3; ++i) EXPECT_EQ(terms.chosen_hypothesis[0][i].item<int64_t>(), 2) << i;
  for (int i = 3; i < 6; ++i) EXPECT_EQ(terms.chosen_hypothesis[0][i].item<int64_t>(), 0) << i;
  EXPECT_EQ(terms.chosen_hypothesis[0][6].item<int64_t>(), 0);
  // Only point 5 is off its instance's chosen target: 1.4 / (6 + 1e-3).
  EXPECT_NEAR(terms.kp.item<double>(), 1.4 / 6.001, 1e-5);
  // Without instance indices the choice cannot be made per object: an error, not a guess.
  targets.instances = torch::Tensor();
  EXPECT_THROW(ComputeLoss(out, targets, LossOptions()), core::Error);
}

TEST(ComputeLoss, WeightsAndGradientsReachThePrediction) {
  const data::Targets targets = SymTargets();
  LossOptions options;
  options.seg_weight = 2.0;
  options.kp_weight = 0.5;
  const models::ModelOutput out = Output(0.5f, 0.f);
  const LossTerms terms = ComputeLoss(out, targets, options);
  EXPECT_NEAR(
      terms.total.item<double>(),
      2.0 * terms.seg.item<double>() + 0.5 * terms.kp.item<double>() + terms.ctr.item<double>(),
      1e-6);
  terms.total.backward();
  ASSERT_TRUE(out.kp_offsets.grad().defined());
  EXPECT_GT(out.kp_offsets.grad().abs().sum().item<double>(), 0.0);
  EXPECT_TRUE(out.seg_logits.grad().defined());
  LossOptions bad;
  bad.focal_gamma = -1;
  EXPECT_THROW(ComputeLoss(out, targets, bad), core::Error);
}

}  // namespace
}  // namespace symfm6d::losses
