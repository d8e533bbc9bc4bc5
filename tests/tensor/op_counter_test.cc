#include "symfm6d/tensor/op_counter.h"

#include "symfm6d/core/check.h"

#include <gtest/gtest.h>
#include <torch/torch.h>

#include <optional>

namespace symfm6d::tensor {
namespace {

namespace nn = torch::nn;

// The entry of `name`, by value (Stats() returns a fresh vector).
std::optional<OpStats> Find(const std::vector<OpStats>& stats, const std::string& name) {
  for (const OpStats& s : stats) {
    if (s.name == name) return s;
  }
  return std::nullopt;
}

TEST(OpRecorder, OneConvLayerCountsCinCoutK2HW) {
  torch::NoGradGuard no_grad;
  nn::Conv2d conv(nn::Conv2dOptions(3, 8, 3).padding(1));
  const torch::Tensor x = torch::randn({2, 3, 10, 12});
  OpRecorder recorder;
  conv->forward(x);
  // N · C_in · C_out · k² · H · W (padding 1 keeps 10×12).
  EXPECT_EQ(recorder.macs(), 2 * 3 * 8 * 9 * 10 * 12);
  const std::optional<OpStats> stats = Find(recorder.Stats(), "aten::convolution");
  ASSERT_TRUE(stats.has_value());
  EXPECT_EQ(stats->calls, 1);
  EXPECT_EQ(stats->macs, recorder.macs());
}

TEST(OpRecorder, StrideGroupsAndOneByOneConvolutions) {
  torch::NoGradGuard no_grad;
  {
    // No padding, stride 2: outputs floor((10 - 3) / 2) + 1 = 4 by floor((12 - 3) / 2) + 1 = 5.
    nn::Conv2d conv(nn::Conv2dOptions(4, 6, 3).stride(2));
    OpRecorder recorder;
    conv->forward(torch::randn({1, 4, 10, 12}));
    EXPECT_EQ(recorder.macs(), 4 * 6 * 9 * 4 * 5);
  }
  {
    // Two groups: each output channel sees half of the input channels.
    nn::Conv2d conv(nn::Conv2dOptions(4, 6, 1).groups(2));
    OpRecorder recorder;
    conv->forward(torch::randn({1, 4, 5, 5}));
    EXPECT_EQ(recorder.macs(), (4 / 2) * 6 * 25);
  }
  {
    // Conv1d (the point-stream MLPs): C_in · C_out · N.
    nn::Conv1d conv(nn::Conv1dOptions(9, 16, 1));
    OpRecorder recorder;
    conv->forward(torch::randn({3, 9, 100}));
    EXPECT_EQ(recorder.macs(), 3 * 9 * 16 * 100);
  }
}

TEST(OpRecorder, MatrixProductsCountOnceThroughMatmulAndLinear) {
  torch::NoGradGuard no_grad;
  OpRecorder recorder;
  nn::Linear linear(5, 7);
  linear->forward(torch::randn({4, 5}));
  EXPECT_EQ(recorder.macs(), 4 * 5 * 7);
  recorder.Reset();
  EXPECT_EQ(recorder.macs(), 0);
  // A batched matmul goes matmul → bmm (or mm on a reshaped view): counted once.
  torch::matmul(torch::randn({3, 4, 6}), torch::randn({3, 6, 2}));
  EXPECT_EQ(recorder.macs(), 3 * 4 * 6 * 2);
  recorder.Reset();
  torch::mm(torch::randn({8, 2}), torch::randn({2, 9}));
  EXPECT_EQ(recorder.macs(), 8 * 2 * 9);
  recorder.Reset();
  // Element-wise work is not counted.
  (void)(torch::relu(torch::randn({100})) + 1);
  EXPECT_EQ(recorder.macs(), 0);
}

TEST(OpRecorder, BackwardCountsEachComputedGradient) {
  nn::Conv2d conv(nn::Conv2dOptions(3, 5, 3).padding(1).bias(false));
  const int64_t forward_macs = 2 * 3 * 5 * 9 * 6 * 7;
  {
    // Weight gradient only (the input needs none): forward + one backward product.
    const torch::Tensor x = torch::randn({2, 3, 6, 7});
    OpRecorder recorder;
    conv->forward(x).sum().backward();
    EXPECT_EQ(recorder.macs(), 2 * forward_macs);
  }
  {
    // Input and weight gradients.
    const torch::Tensor x = torch::randn({2, 3, 6, 7}, torch::requires_grad());
    OpRecorder recorder;
    conv->forward(x).sum().backward();
    EXPECT_EQ(recorder.macs(), 3 * forward_macs);
  }
}

TEST(OpRecorder, TimesOpsAndRefusesASecondRecorder) {
  torch::NoGradGuard no_grad;
  OpRecorder recorder(/*time_ops=*/true);
  EXPECT_THROW(OpRecorder second, core::Error);
  const torch::Tensor a = torch::randn({256, 256});
  for (int i = 0; i < 3; ++i) torch::mm(a, a);
  const std::optional<OpStats> mm = Find(recorder.Stats(), "aten::mm");
  ASSERT_TRUE(mm.has_value());
  EXPECT_EQ(mm->calls, 3);
  EXPECT_GT(mm->total_ms, 0.0);
  EXPECT_LE(mm->self_ms, mm->total_ms + 1e-9);
  EXPECT_EQ(mm->macs, 3 * 256 * 256 * 256);
}

TEST(ConvolutionMacs, TransposedAndErrors) {
  // Transposed: every input position spreads C_out/groups · k² products per input channel.
  EXPECT_EQ(ConvolutionMacs({1, 4, 5, 5}, {4, 2, 3, 3}, {2, 2}, {1, 1}, {1, 1}, true, {1, 1}, 1),
            25 * 4 * 2 * 9);
  // Dilation 2 enlarges a 3×3 kernel to 5×5: 9×9 → 5×5 outputs.
  EXPECT_EQ(ConvolutionMacs({1, 1, 9, 9}, {1, 1, 3, 3}, {1}, {0}, {2}, false, {}, 1), 25 * 9);
  EXPECT_THROW(ConvolutionMacs({1, 1, 2, 2}, {1, 1, 3, 3}, {1}, {0}, {1}, false, {}, 1),
               core::Error);
  EXPECT_THROW(ConvolutionMacs({1, 1, 2}, {1, 1, 3, 3}, {1}, {0}, {1}, false, {}, 1), core::Error);
}

}  // namespace
}  // namespace symfm6d::tensor
