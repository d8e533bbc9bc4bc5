#include "symfm6d/models/layers.h"

#include "symfm6d/core/check.h"
#include "symfm6d/tensor/tensor.h"

#include <algorithm>
#include <cstdlib>
#include <memory>
#include <string>
#include <utility>
#include <vector>

namespace symfm6d::models {
namespace {

namespace nn = torch::nn;

nn::Conv2d Conv(int64_t in, int64_t out, int64_t kernel, int64_t stride, int64_t pad, bool bias) {
  return nn::Conv2d(nn::Conv2dOptions(in, out, kernel).stride(stride).padding(pad).bias(bias));
}

const char* ActivationName(Activation activation) {
  switch (activation) {
    case Activation::kNone:
      return "none";
    case Activation::kReLU:
      return "relu";
    case Activation::kLeakyReLU:
      return "leaky_relu";
  }
  return "?";
}

}  // namespace

// ---------------------------------------------------------------------------------------------
// Chain

torch::Tensor ChainImpl::forward(const torch::Tensor& x) {
  torch::Tensor y = x;
  for (const auto& step : steps_) y = step(y);
  return y;
}

// ---------------------------------------------------------------------------------------------
// ConvBnAct

ConvBnActImpl::ConvBnActImpl(const ConvBnActOptions& options_) : options(options_) {
  SYMFM6D_CHECK(options.in_channels() > 0, "ConvBnAct: in_channels must be > 0, got ",
                options.in_channels());
  SYMFM6D_CHECK(options.out_channels() > 0, "ConvBnAct: out_channels must be > 0, got ",
                options.out_channels());
  SYMFM6D_CHECK(options.dim() == 1 || options.dim() == 2, "ConvBnAct: dim must be 1 or 2, got ",
                options.dim());
  SYMFM6D_CHECK(!options.norm_name().empty(), "ConvBnAct: norm_name must not be empty");
  const bool bias = !options.batch_norm();
  if (options.dim() == 1) {
    conv1d_ = register_module(
        "conv",
        nn::Conv1d(nn::Conv1dOptions(options.in_channels(), options.out_channels(), 1).bias(bias)));
  } else {
    conv2d_ = register_module(
        "conv",
        nn::Conv2d(nn::Conv2dOptions(options.in_channels(), options.out_channels(), 1).bias(bias)));
  }
  if (options.batch_norm()) {
    // The reference wraps its BatchNorm in a module with one child "bn".
    auto wrapper = std::make_shared<nn::Module>("symfm6d::models::BatchNormWrapper");
    if (options.dim() == 1) {
      bn1d_ = wrapper->register_module(
          "bn", SyncBatchNorm1d(nn::BatchNorm1dOptions(options.out_channels())
                                    .eps(options.bn_eps())
                                    .momentum(options.bn_momentum())));
    } else {
      bn2d_ = wrapper->register_module(
          "bn", SyncBatchNorm2d(nn::BatchNorm2dOptions(options.out_channels())
                                    .eps(options.bn_eps())
                                    .momentum(options.bn_momentum())));
    }
    register_module(options.norm_name(), wrapper);
  }
}

torch::Tensor ConvBnActImpl::forward(const torch::Tensor& x) {
  torch::Tensor y = options.dim() == 1 ? conv1d_->forward(x) : conv2d_->forward(x);
  if (bn1d_) y = bn1d_->forward(y);
  if (bn2d_) y = bn2d_->forward(y);
  switch (options.activation()) {
    case Activation::kNone:
      break;
    case Activation::kReLU:
      y = torch::relu(y);
      break;
    case Activation::kLeakyReLU:
      y = torch::leaky_relu(y, 0.2);
      break;
  }
  return y;
}

void ConvBnActImpl::pretty_print(std::ostream& stream) const {
  stream << "symfm6d::models::ConvBnAct(" << options.in_channels() << ", " << options.out_channels()
         << ", dim=" << options.dim()
         << ", batch_norm=" << (options.batch_norm() ? "true" : "false")
         << ", activation=" << ActivationName(options.activation()) << ")";
}

void ConvBnActImpl::FuseBatchNorm() {
  if (!bn1d_ && !bn2d_) return;
  if (bn1d_) {
    conv1d_ = replace_module("conv", models::FoldBatchNorm(*conv1d_, *bn1d_));
  } else {
    conv2d_ = replace_module("conv", models::FoldBatchNorm(*conv2d_, *bn2d_));
  }
  bn1d_ = nullptr;
  bn2d_ = nullptr;
  replace_module(options.norm_name(),
                 std::make_shared<nn::Module>("symfm6d::models::FoldedBatchNorm"));
  options.batch_norm(false);
}

// ---------------------------------------------------------------------------------------------
// Batch-norm folding

namespace {

template <typename ConvHolder, typename ConvOptions, typename ConvImpl, typename BnImpl>
ConvHolder FoldBatchNormImpl(const ConvImpl& conv, const BnImpl& bn) {
  torch::NoGradGuard no_grad;
  SYMFM6D_CHECK(bn.options.track_running_stats(),
                "FoldBatchNorm: the batch norm has no running statistics");
  const int64_t channels = conv.weight.size(0);
  SYMFM6D_CHECK(bn.running_mean.numel() == channels, "FoldBatchNorm: conv has ", channels,
                " output channels, batch norm ", bn.running_mean.numel());
  const auto& c = conv.options;
  ConvOptions options(c.in_channels(), c.out_channels(), c.kernel_size());
  options.stride(c.stride())
      .padding(c.padding())
      .dilation(c.dilation())
      .groups(c.groups())
      .padding_mode(c.padding_mode())
      .bias(true);
  ConvHolder folded(options);
  folded->to(conv.weight.device(), conv.weight.scalar_type());
  const auto f64 = torch::TensorOptions().dtype(torch::kDouble).device(conv.weight.device());
  const torch::Tensor gamma =
      bn.weight.defined() ? bn.weight.to(torch::kDouble) : torch::ones({channels}, f64);
  const torch::Tensor beta =
      bn.bias.defined() ? bn.bias.to(torch::kDouble) : torch::zeros({channels}, f64);
  const torch::Tensor scale =
      gamma * torch::rsqrt(bn.running_var.to(torch::kDouble) + bn.options.eps());
  std::vector<int64_t> shape(conv.weight.dim(), 1);
  shape[0] = channels;
  folded->weight.copy_(conv.weight.to(torch::kDouble) * scale.view(shape));
  const torch::Tensor bias =
      conv.bias.defined() ? conv.bias.to(torch::kDouble) : torch::zeros({channels}, f64);
  folded->bias.copy_((bias - bn.running_mean.to(torch::kDouble)) * scale + beta);
  folded->weight.set_requires_grad(conv.weight.requires_grad());
  folded->bias.set_requires_grad(conv.weight.requires_grad());
  return folded;
}

}  // namespace

nn::Conv2d FoldBatchNorm(const nn::Conv2dImpl& conv, const nn::BatchNorm2dImpl& bn) {
  return FoldBatchNormImpl<nn::Conv2d, nn::Conv2dOptions>(conv, bn);
}

nn::Conv1d FoldBatchNorm(const nn::Conv1dImpl& conv, const nn::BatchNorm1dImpl& bn) {
  return FoldBatchNormImpl<nn::Conv1d, nn::Conv1dOptions>(conv, bn);
}

// ---------------------------------------------------------------------------------------------
// ResNet

BasicBlockImpl::BasicBlockImpl(int64_t in_planes, int64_t planes, int64_t stride) {
  conv1_ = register_module("conv1", Conv(in_planes, planes, 3, stride, 1, false));
  bn1_ = register_module("bn1", SyncBatchNorm2d(planes));
  conv2_ = register_module("conv2", Conv(planes, planes, 3, 1, 1, false));
  bn2_ = register_module("bn2", SyncBatchNorm2d(planes));
  if (stride != 1 || in_planes != planes) {
    downsample_ = register_module(
        "downsample",
        nn::Sequential(Conv(in_planes, planes, 1, stride, 0, false), SyncBatchNorm2d(planes)));
  }
}

torch::Tensor BasicBlockImpl::forward(const torch::Tensor& x) {
  torch::Tensor out = conv1_->forward(x);
  if (bn1_) out = bn1_->forward(out);
  out = conv2_->forward(torch::relu(out));
  if (bn2_) out = bn2_->forward(out);
  out = out + (downsample_ ? downsample_->forward(x) : x);
  return torch::relu(out);
}

void BasicBlockImpl::FuseBatchNorm() {
  if (!bn1_) return;
  conv1_ = replace_module("conv1", FoldBatchNorm(*conv1_, *bn1_));
  conv2_ = replace_module("conv2", FoldBatchNorm(*conv2_, *bn2_));
  replace_module("bn1", nn::Identity());
  replace_module("bn2", nn::Identity());
  bn1_ = nullptr;
  bn2_ = nullptr;
  if (downsample_) {
    const auto* conv = downsample_->ptr(0)->as<nn::Conv2dImpl>();
    const auto* bn = downsample_->ptr(1)->as<nn::BatchNorm2dImpl>();
    SYMFM6D_CHECK(conv != nullptr && bn != nullptr, "BasicBlock: unexpected downsample layout");
    downsample_ =
        replace_module("downsample", nn::Sequential(FoldBatchNorm(*conv, *bn), nn::Identity()));
  }
}

Chain MakeResNetLayer(int64_t in_planes, int64_t planes, int64_t blocks, int64_t stride) {
  Chain layer;
  layer->push_back(BasicBlock(in_planes, planes, stride));
  for (int64_t i = 1; i < blocks; ++i) layer->push_back(BasicBlock(planes, planes, 1));
  return layer;
}

std::vector<int64_t> ResNetBlocks(int64_t depth) {
  if (depth == 18) return {2, 2, 2, 2};
  if (depth == 34) return {3, 4, 6, 3};
  SYMFM6D_THROW("resnet_depth must be 18 or 34, got ", depth);
}

// ---------------------------------------------------------------------------------------------
// PSPNet

PspModuleImpl::PspModuleImpl(int64_t in_channels,
                             int64_t out_channels,
                             std::vector<int64_t> sizes) {
  stages_ = register_module("stages", nn::ModuleList());
  for (const int64_t size : sizes) {
    nn::Sequential stage(nn::AdaptiveAvgPool2d(nn::AdaptiveAvgPool2dOptions({size, size})),
                         Conv(in_channels, in_channels, 1, 1, 0, false));
    stages_->push_back(stage);
    stage_list_.push_back(stage);
  }
  const int64_t concat = in_channels * (static_cast<int64_t>(sizes.size()) + 1);
  bottleneck_ = register_module("bottleneck", Conv(concat, out_channels, 1, 1, 0, true));
}

torch::Tensor PspModuleImpl::forward(const torch::Tensor& x) {
  const int64_t h = x.size(2), w = x.size(3);
  const auto up = torch::nn::functional::InterpolateFuncOptions()
                      .size(std::vector<int64_t>{h, w})
                      .mode(torch::kBilinear)
                      .align_corners(false);
  if (reordered_) {
    // bottleneck(cat(up(p_0), …, up(p_S-1), x)) = W_x·x + b + Σ_i up(W_i·p_i).
    const int64_t c = x.size(1), parts = static_cast<int64_t>(stage_list_.size());
    const torch::Tensor& weight = bottleneck_->weight;  // [out, c·(S+1), 1, 1]
    torch::Tensor out = torch::conv2d(x, weight.narrow(1, parts * c, c), bottleneck_->bias);
    for (int64_t i = 0; i < parts; ++i) {
      const torch::Tensor mixed =
          torch::conv2d(stage_list_[i]->forward(x), weight.narrow(1, i * c, c));
      out = out + torch::nn::functional::interpolate(mixed, up);
    }
    return torch::relu(out);
  }
  std::vector<torch::Tensor> priors;
  priors.reserve(stage_list_.size() + 1);
  for (auto& stage : stage_list_) {
    priors.push_back(torch::nn::functional::interpolate(
        stage->forward(x), torch::nn::functional::InterpolateFuncOptions()
                               .size(std::vector<int64_t>{h, w})
                               .mode(torch::kBilinear)
                               .align_corners(false)));
  }
  priors.push_back(x);
  return torch::relu(bottleneck_->forward(torch::cat(priors, 1)));
}

PspUpsampleImpl::PspUpsampleImpl(int64_t in_channels, int64_t out_channels) {
  conv_ = register_module(
      "conv", nn::Sequential(nn::Upsample(nn::UpsampleOptions()
                                              .scale_factor(std::vector<double>{2.0, 2.0})
                                              .mode(torch::kBilinear)
                                              .align_corners(true)),
                             Conv(in_channels, out_channels, 3, 1, 1, true),
                             SyncBatchNorm2d(out_channels), nn::PReLU(nn::PReLUOptions())));
}

torch::Tensor PspUpsampleImpl::forward(const torch::Tensor& x) {
  const auto* conv = conv_->ptr(1)->as<nn::Conv2dImpl>();
  if (reordered_ && conv != nullptr && conv->weight.size(1) > conv->weight.size(0)) {
    return ReorderedForward(x);
  }
  return conv_->forward(x);
}

torch::Tensor PspUpsampleImpl::ReorderedForward(const torch::Tensor& x) {
  const auto* conv = conv_->ptr(1)->as<nn::Conv2dImpl>();
  const int64_t out_channels = conv->weight.size(0), in_channels = conv->weight.size(1);
  // [out, in, 3, 3] → [9·out, in, 1, 1], tap t = 3·ky + kx major.
  const torch::Tensor taps =
      conv->weight.permute({2, 3, 0, 1}).reshape({9 * out_channels, in_channels, 1, 1});
  const torch::Tensor up = torch::nn::functional::interpolate(
      torch::conv2d(x, taps), torch::nn::functional::InterpolateFuncOptions()
                                  .scale_factor(std::vector<double>{2.0, 2.0})
                                  .mode(torch::kBilinear)
                                  .align_corners(true));  // [B, 9·out, H, W]
  const int64_t height = up.size(2), width = up.size(3);
  // out[i, j] = b + Σ_t up_t[i + ky − 1, j + kx − 1], zero outside the map.
  torch::Tensor out = conv->bias.view({1, out_channels, 1, 1})
                          .expand({x.size(0), out_channels, height, width})
                          .contiguous(x.suggest_memory_format());
  for (int64_t ky = 0; ky < 3; ++ky) {
    for (int64_t kx = 0; kx < 3; ++kx) {
      const int64_t dy = ky - 1, dx = kx - 1, t = 3 * ky + kx;
      const int64_t rows = height - std::abs(dy), cols = width - std::abs(dx);
      const torch::Tensor source = up.narrow(1, t * out_channels, out_channels)
                                       .narrow(2, std::max<int64_t>(0, dy), rows)
                                       .narrow(3, std::max<int64_t>(0, dx), cols);
      out.narrow(2, std::max<int64_t>(0, -dy), rows)
          .narrow(3, std::max<int64_t>(0, -dx), cols)
          .add_(source);
    }
  }
  torch::Tensor y = out;
  // conv.2 is the batch norm (SyncBatchNorm2d; its forward is not virtual) or, folded, Identity.
  if (auto* sync_bn = conv_->ptr(2)->as<SyncBatchNorm2dImpl>()) {
    y = sync_bn->forward(y);
  } else if (auto* bn = conv_->ptr(2)->as<nn::BatchNorm2dImpl>()) {
    y = bn->forward(y);
  }
  return conv_->ptr(3)->as<nn::PReLUImpl>()->forward(y);
}

void PspUpsampleImpl::FuseBatchNorm() {
  const auto* bn = conv_->ptr(2)->as<nn::BatchNorm2dImpl>();
  if (bn == nullptr) return;
  const auto* conv = conv_->ptr(1)->as<nn::Conv2dImpl>();
  SYMFM6D_CHECK(conv != nullptr, "PspUpsample: unexpected layout");
  conv_ = replace_module(
      "conv",
      nn::Sequential(nn::Upsample(std::dynamic_pointer_cast<nn::UpsampleImpl>(conv_->ptr(0))),
                     FoldBatchNorm(*conv, *bn), nn::Identity(),
                     nn::PReLU(std::dynamic_pointer_cast<nn::PReLUImpl>(conv_->ptr(3)))));
}

// ---------------------------------------------------------------------------------------------
// RandLA-Net

ConvBnActOptions RandlaConvOptions(int64_t in_channels, int64_t out_channels, int64_t dim) {
  return ConvBnActOptions(in_channels, out_channels, dim)
      .bn_eps(1e-6)
      .bn_momentum(0.99)
      .activation(Activation::kLeakyReLU)
      .norm_name("bn");
}

AttPoolingImpl::AttPoolingImpl(int64_t in_channels, int64_t out_channels) {
  fc_ = register_module("fc", Conv(in_channels, in_channels, 1, 1, 0, false));
  mlp_ = register_module("mlp", ConvBnAct(RandlaConvOptions(in_channels, out_channels)));
}

torch::Tensor AttPoolingImpl::forward(const torch::Tensor& features) {
  const torch::Tensor scores = torch::softmax(fc_->forward(features), 3);
  return mlp_->forward(torch::sum(features * scores, 3, /*keepdim=*/true));
}

LocalFeatureAggregationImpl::LocalFeatureAggregationImpl(int64_t d_out) {
  mlp1_ = register_module("mlp1", ConvBnAct(RandlaConvOptions(10, d_out / 2)));
  att_pooling_1_ = register_module("att_pooling_1", AttPooling(d_out, d_out / 2));
  mlp2_ = register_module("mlp2", ConvBnAct(RandlaConvOptions(d_out / 2, d_out / 2)));
  att_pooling_2_ = register_module("att_pooling_2", AttPooling(d_out, d_out));
}

torch::Tensor LocalFeatureAggregationImpl::forward(const torch::Tensor& xyz,
                                                   const torch::Tensor& features,
                                                   const torch::Tensor& neighbours) {
  const int64_t k = neighbours.size(2);
  // Relative position encoding [dist, p_i - p_k, p_i, p_k]: [B, N, K, 10].
  const torch::Tensor neighbour_xyz = GatherNeighbours(xyz, neighbours);
  const torch::Tensor centre_xyz = xyz.unsqueeze(2).expand({-1, -1, k, -1});
  const torch::Tensor relative = centre_xyz - neighbour_xyz;
  const torch::Tensor distance = torch::sqrt(torch::sum(relative * relative, -1, true));
  const torch::Tensor encoding =
      torch::cat({distance, relative, centre_xyz, neighbour_xyz}, -1).permute({0, 3, 1, 2});

  torch::Tensor f_xyz = mlp1_->forward(encoding);  // [B, d/2, N, K]
  torch::Tensor f_neighbours =
      GatherNeighbours(features.squeeze(-1).permute({0, 2, 1}), neighbours).permute({0, 3, 1, 2});
  torch::Tensor aggregated = att_pooling_1_->forward(torch::cat({f_neighbours, f_xyz}, 1));

  f_xyz = mlp2_->forward(f_xyz);
  f_neighbours =
      GatherNeighbours(aggregated.squeeze(-1).permute({0, 2, 1}), neighbours).permute({0, 3, 1, 2});
  return att_pooling_2_->forward(torch::cat({f_neighbours, f_xyz}, 1));
}

DilatedResBlockImpl::DilatedResBlockImpl(int64_t d_in, int64_t d_out) {
  mlp1_ = register_module("mlp1", ConvBnAct(RandlaConvOptions(d_in, d_out / 2)));
  lfa_ = register_module("lfa", LocalFeatureAggregation(d_out));
  mlp2_ = register_module(
      "mlp2", ConvBnAct(RandlaConvOptions(d_out, 2 * d_out).activation(Activation::kNone)));
  shortcut_ = register_module(
      "shortcut", ConvBnAct(RandlaConvOptions(d_in, 2 * d_out).activation(Activation::kNone)));
}

torch::Tensor DilatedResBlockImpl::forward(const torch::Tensor& features,
                                           const torch::Tensor& xyz,
                                           const torch::Tensor& neighbours) {
  torch::Tensor f = mlp1_->forward(features);
  f = lfa_->forward(xyz, f, neighbours);
  f = mlp2_->forward(f);
  return torch::leaky_relu(f + shortcut_->forward(features), 0.2);
}

// ---------------------------------------------------------------------------------------------
// Gathers

torch::Tensor GatherNeighbours(const torch::Tensor& pc, const torch::Tensor& index) {
  const int64_t b = index.size(0), m = index.size(1), k = index.size(2), d = pc.size(2);
  const torch::Tensor flat = index.reshape({b, m * k, 1}).expand({b, m * k, d});
  return pc.gather(1, flat).reshape({b, m, k, d});
}

torch::Tensor GatherMaxPool(const torch::Tensor& features, const torch::Tensor& index) {
  const int64_t b = index.size(0), m = index.size(1), k = index.size(2), c = features.size(1);
  const torch::Tensor flat = index.reshape({b, 1, m * k}).expand({b, c, m * k});
  const torch::Tensor gathered = features.squeeze(3).gather(2, flat).reshape({b, c, m, k});
  return std::get<0>(gathered.max(3, /*keepdim=*/true));
}

torch::Tensor GatherNearest(const torch::Tensor& features, const torch::Tensor& index) {
  const int64_t b = index.size(0), m = index.size(1), c = features.size(1);
  const torch::Tensor flat = index.reshape({b, 1, m}).expand({b, c, m});
  return features.squeeze(3).gather(2, flat).unsqueeze(3);
}

torch::Tensor PixelsToPoints(const torch::Tensor& images, const torch::Tensor& index) {
  const int64_t b = index.size(0), v = index.size(1), m = index.size(2), k = index.size(3);
  const int64_t c = images.size(1), hw = images.size(2) * images.size(3);
  // [B·V, C, h, w] → [B, C, V·hw], view-major, and shift each view's indices into its block.
  const torch::Tensor flat_images =
      images.reshape({b, v, c, hw}).permute({0, 2, 1, 3}).reshape({b, c, v * hw});
  torch::Tensor flat_index = index;
  if (v > 1) {
    flat_index = index + (torch::arange(v, index.options()) * hw).view({1, v, 1, 1});
  }
  flat_index = flat_index.reshape({b, 1, v * m * k}).expand({b, c, v * m * k});
  const torch::Tensor gathered = flat_images.gather(2, flat_index).reshape({b, c, v * m, k});
  return std::get<0>(gathered.max(3, /*keepdim=*/true));
}

torch::Tensor PointsToPixels(const torch::Tensor& points,
                             const torch::Tensor& index,
                             int64_t height,
                             int64_t width) {
  const int64_t b = index.size(0), v = index.size(1), hw = index.size(2), c = points.size(1);
  SYMFM6D_CHECK(hw == height * width, "PointsToPixels: index has ", hw, " pixels per view, the ",
                "feature map ", height, "x", width);
  const torch::Tensor flat = index.reshape({b, 1, v * hw}).expand({b, c, v * hw});
  return points.squeeze(3)
      .gather(2, flat)
      .reshape({b, c, v, height, width})
      .permute({0, 2, 1, 3, 4})
      .reshape({b * v, c, height, width});
}

}  // namespace symfm6d::models
