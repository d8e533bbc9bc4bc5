// Building blocks of the FFB6D / SyMFM6D network: 1×1 conv+BN+activation, the ResNet BasicBlock,
// the PSPNet pyramid pooling and up-sampling blocks, the RandLA-Net dilated residual block, and
// the index gathers that move features between points and pixels.
//
// Sub-module names equal the reference state-dict names (see symfm6d/models/network.h).
#pragma once

#include "symfm6d/models/options.h"
#include "symfm6d/models/sync_batch_norm.h"

#include <torch/torch.h>

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

namespace symfm6d::models {

// ---------------------------------------------------------------------------------------------
// Chain

/// Sub-modules named "0", "1", … applied in order. Unlike torch::nn::Sequential it may contain
/// Sequentials, other Chains, and one module shared by several chains (the PSPNet `final`).
class ChainImpl : public torch::nn::Module {
 public:
  ChainImpl() = default;
  /// Registers `module` (any holder whose forward maps one tensor to one tensor) as the next
  /// step.
  template <typename Holder>
  void push_back(const Holder& module) {
    auto impl = module.ptr();
    register_module(std::to_string(steps_.size()), impl);
    steps_.push_back([impl](const torch::Tensor& x) -> torch::Tensor { return impl->forward(x); });
  }
  /// Applies every step in order.
  torch::Tensor forward(const torch::Tensor& x);

 private:
  std::vector<std::function<torch::Tensor(const torch::Tensor&)>> steps_;
};
TORCH_MODULE(Chain);

/// Builds a Chain from holders.
template <typename... Holders>
Chain MakeChain(const Holders&... modules) {
  Chain chain;
  (chain->push_back(modules), ...);
  return chain;
}

// ---------------------------------------------------------------------------------------------
// ConvBnAct

/// 1×1 convolution → optional batch norm → activation. State dict: `conv.weight` (plus
/// `conv.bias` without batch norm) and `<norm_name>.bn.{weight,bias,running_mean,running_var}`.
class ConvBnActImpl : public torch::nn::Module {
 public:
  explicit ConvBnActImpl(const ConvBnActOptions& options);
  /// dim 1: [B, C_in, N] → [B, C_out, N]; dim 2: [B, C_in, N, K] → [B, C_out, N, K].
  torch::Tensor forward(const torch::Tensor& x);
  void pretty_print(std::ostream& stream) const override;
  /// Inference only (uses the running statistics): folds the batch norm into the convolution,
  /// which then has a bias; the `<norm_name>` child becomes an empty module and
  /// `options.batch_norm()` false. No-op without batch norm.
  void FuseBatchNorm();

  ConvBnActOptions options;

 private:
  torch::nn::Conv1d conv1d_{nullptr};
  torch::nn::Conv2d conv2d_{nullptr};
  SyncBatchNorm1d bn1d_{nullptr};
  SyncBatchNorm2d bn2d_{nullptr};
};
TORCH_MODULE(ConvBnAct);

// ---------------------------------------------------------------------------------------------
// Batch-norm folding (inference)

/// A new convolution (same options, with bias, same device and dtype) computing
/// bn(conv(x)) with the batch norm's running statistics: W' = W·γ/√(σ²+ε) per output channel,
/// b' = (b − μ)·γ/√(σ²+ε) + β, computed in float64. Throws if the BN does not track running
/// statistics or the channel counts differ.
torch::nn::Conv2d FoldBatchNorm(const torch::nn::Conv2dImpl& conv,
                                const torch::nn::BatchNorm2dImpl& bn);
torch::nn::Conv1d FoldBatchNorm(const torch::nn::Conv1dImpl& conv,
                                const torch::nn::BatchNorm1dImpl& bn);

// ---------------------------------------------------------------------------------------------
// ResNet

/// torchvision-layout ResNet BasicBlock (`conv1`, `bn1`, `conv2`, `bn2`, optional `downsample`
/// = Sequential(1×1 conv, BN)). Dilation 1.
class BasicBlockImpl : public torch::nn::Module {
 public:
  BasicBlockImpl(int64_t in_planes, int64_t planes, int64_t stride);
  /// [B, in_planes, H, W] → [B, planes, H/stride, W/stride].
  torch::Tensor forward(const torch::Tensor& x);
  /// Inference only: folds bn1, bn2 and the downsample BN into their convolutions (which get
  /// biases); the BN children become Identity. Idempotent.
  void FuseBatchNorm();

 private:
  torch::nn::Conv2d conv1_{nullptr}, conv2_{nullptr};
  SyncBatchNorm2d bn1_{nullptr}, bn2_{nullptr};
  torch::nn::Sequential downsample_{nullptr};
};
TORCH_MODULE(BasicBlock);

/// A ResNet layer: `blocks` BasicBlocks named "0", "1", …; the first one has the stride.
Chain MakeResNetLayer(int64_t in_planes, int64_t planes, int64_t blocks, int64_t stride);

/// BasicBlocks per layer for ResNet-18 ({2,2,2,2}) and ResNet-34 ({3,4,6,3}); throws otherwise.
std::vector<int64_t> ResNetBlocks(int64_t depth);

// ---------------------------------------------------------------------------------------------
// PSPNet

/// Pyramid pooling: for each size s in {1,2,3,6}, `stages.i` = Sequential(AdaptiveAvgPool2d(s),
/// 1×1 conv without bias), bilinearly up-sampled back (align_corners=false); concatenated with
/// the input and mixed by `bottleneck` (1×1 conv with bias) + ReLU.
///
/// Reordered (default, `set_reordered`): a 1×1 convolution commutes with bilinear up-sampling
/// (one mixes channels per pixel, the other pixels per channel), so each pooled prior goes
/// through its slice of `bottleneck` at its s×s size before the up-sampling, and the slices are
/// summed instead of concatenated: the same function (float rounding aside) without the h·w
/// products of the priors (4·in·out per pixel) and without the concatenation.
class PspModuleImpl : public torch::nn::Module {
 public:
  PspModuleImpl(int64_t in_channels, int64_t out_channels, std::vector<int64_t> sizes);
  /// [B, in, h, w] → [B, out, h, w].
  torch::Tensor forward(const torch::Tensor& x);
  void set_reordered(bool reordered) { reordered_ = reordered; }

 private:
  std::vector<torch::nn::Sequential> stage_list_;
  torch::nn::ModuleList stages_{nullptr};
  torch::nn::Conv2d bottleneck_{nullptr};
  bool reordered_ = true;
};
TORCH_MODULE(PspModule);

/// `conv` = Sequential(Upsample ×2 bilinear align_corners=true, 3×3 conv with bias, BN, PReLU).
///
/// Reordered (default when in > out, `set_reordered`): conv3×3(up(x)) = Σ_taps shift_t(up(W_t·x))
/// because each tap W_t (a 1×1 convolution) commutes with the up-sampling. The 9 taps run as one
/// 1×1 convolution in → 9·out at h×w (a quarter of the products of the 3×3 convolution at
/// 2h×2w), the 9·out channels are up-sampled and summed shifted, with zeros where the 3×3 window
/// leaves the 2h×2w map (the convolution's padding). Same function, float rounding aside.
class PspUpsampleImpl : public torch::nn::Module {
 public:
  PspUpsampleImpl(int64_t in_channels, int64_t out_channels);
  /// [B, in, h, w] → [B, out, 2h, 2w].
  torch::Tensor forward(const torch::Tensor& x);
  /// Inference only: folds `conv.2` (BN) into `conv.1`; `conv.2` becomes Identity. Idempotent.
  void FuseBatchNorm();
  void set_reordered(bool reordered) { reordered_ = reordered; }

 private:
  torch::Tensor ReorderedForward(const torch::Tensor& x);
  torch::nn::Sequential conv_{nullptr};
  bool reordered_ = true;
};
TORCH_MODULE(PspUpsample);

// ---------------------------------------------------------------------------------------------
// RandLA-Net

/// Options of every RandLA conv (BN eps 1e-6, momentum 0.99, LeakyReLU 0.2, wrapper name "bn").
ConvBnActOptions RandlaConvOptions(int64_t in_channels, int64_t out_channels, int64_t dim = 2);

/// Attentive pooling: `fc` (1×1 conv, no bias, no BN) → softmax over the K neighbours →
/// weighted sum → `mlp` (conv+BN+LeakyReLU).
class AttPoolingImpl : public torch::nn::Module {
 public:
  AttPoolingImpl(int64_t in_channels, int64_t out_channels);
  /// [B, in, N, K] → [B, out, N, 1].
  torch::Tensor forward(const torch::Tensor& features);

 private:
  torch::nn::Conv2d fc_{nullptr};
  ConvBnAct mlp_{nullptr};
};
TORCH_MODULE(AttPooling);

/// Local feature aggregation (RandLA "Building_block") for output width d: relative position
/// encoding [dist, p_i − p_k, p_i, p_k] → `mlp1` (10 → d/2); `att_pooling_1` (d → d/2) over
/// [neighbour features, encoding]; `mlp2` (d/2 → d/2) on the encoding; `att_pooling_2` (d → d).
class LocalFeatureAggregationImpl : public torch::nn::Module {
 public:
  explicit LocalFeatureAggregationImpl(int64_t d_out);
  /// xyz [B, N, 3], features [B, d/2, N, 1], neighbours [B, N, K] (int64) → [B, d, N, 1].
  torch::Tensor forward(const torch::Tensor& xyz,
                        const torch::Tensor& features,
                        const torch::Tensor& neighbours);

 private:
  ConvBnAct mlp1_{nullptr}, mlp2_{nullptr};
  AttPooling att_pooling_1_{nullptr}, att_pooling_2_{nullptr};
};
TORCH_MODULE(LocalFeatureAggregation);

/// RandLA "Dilated_res_block": `mlp1` (d_in → d/2), `lfa`, `mlp2` (d → 2d, no activation),
/// `shortcut` (d_in → 2d, no activation), then LeakyReLU(0.2) of the sum.
class DilatedResBlockImpl : public torch::nn::Module {
 public:
  DilatedResBlockImpl(int64_t d_in, int64_t d_out);
  /// features [B, d_in, N, 1], xyz [B, N, 3], neighbours [B, N, K] → [B, 2·d_out, N, 1].
  torch::Tensor forward(const torch::Tensor& features,
                        const torch::Tensor& xyz,
                        const torch::Tensor& neighbours);

 private:
  ConvBnAct mlp1_{nullptr}, mlp2_{nullptr}, shortcut_{nullptr};
  LocalFeatureAggregation lfa_{nullptr};
};
TORCH_MODULE(DilatedResBlock);

// ---------------------------------------------------------------------------------------------
// Gathers (no parameters). Index tensors are int64 and count from 0.

/// pc [B, N, d], index [B, M, K] → [B, M, K, d] (RandLA `gather_neighbour`).
torch::Tensor GatherNeighbours(const torch::Tensor& pc, const torch::Tensor& index);

/// features [B, C, N, 1], index [B, M, K] → [B, C, M, 1]: max over the K gathered columns.
torch::Tensor GatherMaxPool(const torch::Tensor& features, const torch::Tensor& index);

/// features [B, C, N, 1], index [B, M, 1] → [B, C, M, 1]: nearest-neighbour up-sampling.
torch::Tensor GatherNearest(const torch::Tensor& features, const torch::Tensor& index);

/// Pixel → point. images [B·V, C, h, w], index [B, V, M, K] into each view's own h·w map →
/// [B, C, V·M, 1]: max over the K pixels, points ordered view-major.
torch::Tensor PixelsToPoints(const torch::Tensor& images, const torch::Tensor& index);

/// Point → pixel. points [B, C, N, 1], index [B, V, h·w, 1] into the fused cloud →
/// [B·V, C, h, w].
torch::Tensor PointsToPixels(const torch::Tensor& points,
                             const torch::Tensor& index,
                             int64_t height,
                             int64_t width);

}  // namespace symfm6d::models
