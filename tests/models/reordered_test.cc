// The reordered PSP pooling and up-sampling (PoseNetImpl::set_reordered_upsampling) against the
// reference order of operations: outputs and every parameter gradient in training mode, and the
// folded inference path.
#include "symfm6d/models/layers.h"
#include "symfm6d/models/network.h"

#include <gtest/gtest.h>
#include <torch/torch.h>

#include <algorithm>
#include <string>

namespace symfm6d::models {
namespace {

ModelOptions NoDropoutOptions() {
  return ModelOptions()
      .n_classes(4)
      .n_keypoints(2)
      .resnet_depth(18)
      .randla_widths({8, 8, 16, 16})
      .head_width(16)
      .psp_dropout(0)
      .up_dropout(0);
}

/// max|got − ref| / max(1e-6, max|ref|).
double RelativeDiff(const torch::Tensor& got, const torch::Tensor& ref) {
  return (got - ref).abs().max().item<double>() / std::max(1e-6, ref.abs().max().item<double>());
}

void CopyParameters(PoseNet& from, PoseNet& to) {
  torch::NoGradGuard no_grad;
  const auto params = from->named_parameters();
  for (auto& item : to->named_parameters()) item.value().copy_(params[item.key()]);
}

TEST(ReorderedUpsampling, PspBlocksMatchTheReferenceOrder) {
  torch::manual_seed(3);
  // 1024 → 256 (reordered) and 64 → 64 (in == out: the plain path) up-sampling blocks.
  for (const auto& [in, out] : {std::pair<int64_t, int64_t>{1024, 256}, {64, 64}}) {
    PspUpsample block(in, out);
    block->eval();
    const torch::Tensor x = torch::randn({2, in, 5, 7});
    torch::NoGradGuard no_grad;
    block->set_reordered(false);
    const torch::Tensor reference = block->forward(x);
    block->set_reordered(true);
    const torch::Tensor reordered = block->forward(x);
    ASSERT_EQ(reordered.sizes(), (std::vector<int64_t>{2, out, 10, 14}));
    EXPECT_LT(RelativeDiff(reordered, reference), 1e-5) << in << " -> " << out;
  }
  PspModule psp(32, 48, std::vector<int64_t>{1, 2, 3, 6});
  const torch::Tensor x = torch::randn({2, 32, 9, 11});
  torch::NoGradGuard no_grad;
  psp->set_reordered(false);
  const torch::Tensor reference = psp->forward(x);
  psp->set_reordered(true);
  EXPECT_LT(RelativeDiff(psp->forward(x), reference), 1e-5);
}

TEST(ReorderedUpsampling, TrainingOutputsAndGradientsMatchTheReferenceOrder) {
  torch::manual_seed(5);
  PoseNet reordered = CreateModel("symfm6d", NoDropoutOptions());
  PoseNet reference = CreateModel("symfm6d", NoDropoutOptions());
  CopyParameters(reordered, reference);
  reference->set_reordered_upsampling(false);
  reordered->train();
  reference->train();
  // In double precision: the two orders are equal in exact arithmetic, and float32 rounding,
  // amplified by training-mode batch norm over few points, differs between BLAS builds by more
  // than any tolerance that would still detect a wrong order.
  reordered->to(torch::kDouble);
  reference->to(torch::kDouble);
  ModelInput input = RandomModelInput(1, 2, 64, 80, 512, 16, 9);
  input.rgb = input.rgb.to(torch::kDouble);
  input.cld_rgb_nrm = input.cld_rgb_nrm.to(torch::kDouble);
  for (torch::Tensor& xyz : input.cld_xyz) xyz = xyz.to(torch::kDouble);
  const ModelOutput a = reordered->forward(input), b = reference->forward(input);
  EXPECT_LT(RelativeDiff(a.seg_logits, b.seg_logits), 1e-9);
  EXPECT_LT(RelativeDiff(a.kp_offsets, b.kp_offsets), 1e-9);
  EXPECT_LT(RelativeDiff(a.ctr_offsets, b.ctr_offsets), 1e-9);
  // A loss that weighs every output differently.
  const torch::Tensor w_seg = torch::randn(a.seg_logits.sizes());
  const torch::Tensor w_kp = torch::randn(a.kp_offsets.sizes());
  const torch::Tensor w_ctr = torch::randn(a.ctr_offsets.sizes());
  ((a.seg_logits * w_seg).sum() + (a.kp_offsets * w_kp).sum() + (a.ctr_offsets * w_ctr).sum())
      .backward();
  ((b.seg_logits * w_seg).sum() + (b.kp_offsets * w_kp).sum() + (b.ctr_offsets * w_ctr).sum())
      .backward();
  // Gradients relative to the largest one of the model: the biases of convolutions followed by a
  // training-mode batch norm have a gradient that is zero but for rounding (the norm removes the
  // mean), so a per-tensor relative error would compare noise with noise.
  const auto reference_params = reference->named_parameters();
  double scale = 0;
  for (const auto& item : reference_params) {
    if (item.value().grad().defined()) {
      scale = std::max(scale, item.value().grad().abs().max().item<double>());
    }
  }
  ASSERT_GT(scale, 0.0);
  int compared = 0;
  for (const auto& item : reordered->named_parameters()) {
    const torch::Tensor& g = item.value().grad();
    const torch::Tensor& g_ref = reference_params[item.key()].grad();
    ASSERT_EQ(g.defined(), g_ref.defined()) << item.key();
    if (!g.defined()) continue;
    EXPECT_LT((g - g_ref).abs().max().item<double>(), 1e-8 * scale)
        << item.key() << ": max|g| " << g_ref.abs().max().item<double>() << ", largest " << scale;
    ++compared;
  }
  EXPECT_GT(compared, 100);
  // The PSP and up-sampling parameters are among them, with non-zero gradients.
  for (const std::string key :
       {"cnn_ds_stages.3.0.bottleneck.weight", "cnn_ds_stages.3.0.stages.2.1.weight",
        "cnn_up_stages.0.0.conv.1.weight", "cnn_up_stages.1.0.conv.1.bias"}) {
    ASSERT_TRUE(reordered->named_parameters().contains(key)) << key;
    EXPECT_GT(reordered->named_parameters()[key].grad().abs().max().item<double>(), 0.0) << key;
  }
}

TEST(ReorderedUpsampling, FoldedInferenceMatchesThePlainReferenceOrder) {
  torch::manual_seed(7);
  PoseNet net = CreateModel("symfm6d", NoDropoutOptions());
  // Non-trivial running statistics: a few training-mode passes.
  const ModelInput input = RandomModelInput(1, 1, 64, 80, 512, 16, 9);
  {
    torch::NoGradGuard no_grad;
    net->train();
    for (int i = 0; i < 3; ++i) net->forward(input);
  }
  net->eval();
  net->set_reordered_upsampling(false);
  PoseNet folded = FoldedForInference(net);  // Reordered (the default of a new model).
  torch::NoGradGuard no_grad;
  const ModelOutput a = folded->forward(input), b = net->forward(input);
  EXPECT_LT(RelativeDiff(a.seg_logits, b.seg_logits), 1e-4);
  EXPECT_LT(RelativeDiff(a.kp_offsets, b.kp_offsets), 1e-4);
  EXPECT_LT(RelativeDiff(a.ctr_offsets, b.ctr_offsets), 1e-4);
}

}  // namespace
}  // namespace symfm6d::models
