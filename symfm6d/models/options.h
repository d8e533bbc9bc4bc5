// Options of the SyMFM6D / FFB6D network and of its building blocks.
//
// Only <torch/arg.h> is needed here, so configuration code can fill these structs without
// pulling in the module headers. Sizes that do not change any parameter shape (number of
// points, image size, number of views) are run-time properties of the inputs, not options.
#pragma once

#include <torch/arg.h>

#include <cstdint>
#include <string>
#include <vector>

namespace symfm6d::models {

/// Activation applied after the (optional) batch norm of a `ConvBnAct`.
enum class Activation {
  kNone,
  kReLU,       ///< Fusion MLPs and heads (FFB6D `pytorch_utils`).
  kLeakyReLU,  ///< RandLA-Net layers, negative slope 0.2.
};

/// Options for `ConvBnAct`: a 1×1 convolution, optional batch norm and an activation.
/// Example: ConvBnAct mlp(ConvBnActOptions(64, 128, 2).activation(Activation::kLeakyReLU));
struct ConvBnActOptions {
  ConvBnActOptions(int64_t in_channels, int64_t out_channels, int64_t dim)
      : in_channels_(in_channels), out_channels_(out_channels), dim_(dim) {}
  TORCH_ARG(int64_t, in_channels);
  TORCH_ARG(int64_t, out_channels);
  /// 1: Conv1d/BatchNorm1d on [B, C, N]; 2: Conv2d/BatchNorm2d on [B, C, N, K].
  TORCH_ARG(int64_t, dim);
  /// With batch norm the convolution has no bias; without it, it has one.
  TORCH_ARG(bool, batch_norm) = true;
  TORCH_ARG(double, bn_eps) = 1e-5;
  /// PyTorch semantics (weight of the batch statistic in the running average).
  TORCH_ARG(double, bn_momentum) = 0.1;
  TORCH_ARG(Activation, activation) = Activation::kReLU;
  /// Name of the module that wraps the batch norm: "normlayer" (FFB6D `pytorch_utils`,
  /// state-dict path `<x>.normlayer.bn.*`) or "bn" (RandLA `pytorch_utils`, `<x>.bn.bn.*`).
  TORCH_ARG(std::string, norm_name) = "normlayer";
};

/// Options for the whole network (FFB6D for one view, SyMFM6D for several).
/// Example: PoseNet net(ModelOptions().n_classes(22).resnet_depth(34));
struct ModelOptions {
  /// Segmentation classes including background (YCB-Video: 22).
  TORCH_ARG(int64_t, n_classes) = 22;
  /// Keypoints per object (without the centre).
  TORCH_ARG(int64_t, n_keypoints) = 8;
  /// ResNet backbone depth: 18 or 34 (both BasicBlock, same channel widths).
  TORCH_ARG(int64_t, resnet_depth) = 34;
  /// RandLA-Net `d_out` of the 4 encoder layers; layer i outputs 2·d_out[i] channels. Each
  /// entry must be even (the local feature aggregation works with d_out/2).
  TORCH_ARG(std::vector<int64_t>, randla_widths) = std::vector<int64_t>{32, 64, 128, 256};
  /// Input features per point (xyz, rgb, normal = 9).
  TORCH_ARG(int64_t, point_features) = 9;
  /// Factor on the point features' colour channels (3..5, raw 0..255) before the point stem.
  /// 1 (the references): the stem's first linear layer mixes colours of spread ~50 with
  /// coordinates and normals of spread ~0.1, and its batch norm leaves the geometry a
  /// negligible share until the colour weights have shrunk; 1/255 puts all features on a scale.
  TORCH_ARG(double, point_rgb_scale) = 1.0;
  /// Neighbours per point in the RandLA and pixel→point index tensors (checked on the inputs).
  TORCH_ARG(int64_t, knn) = 16;
  /// Each RandLA-Net layer keeps 1 / sub_sampling of its points (the input pyramid's; the
  /// network reads the sizes from its inputs, preprocessing builds them: input_contract.h).
  TORCH_ARG(int64_t, sub_sampling) = 4;
  /// Channels of the three hidden layers of each head.
  TORCH_ARG(int64_t, head_width) = 128;
  /// Beyond the references: the keypoint and centre heads also read every point's own
  /// coordinates (cld_xyz0, view-0 camera frame, in decimetres), so that an offset
  /// point − keypoint is the point passed through minus a per-object constant instead of a
  /// coordinate the fused features must first encode. Adds 3 input channels to those two heads.
  TORCH_ARG(bool, head_xyz) = false;
  /// Dropout2d after the PSP module (training only).
  TORCH_ARG(double, psp_dropout) = 0.3;
  /// Dropout2d after the first two PSP up-sampling blocks (training only).
  TORCH_ARG(double, up_dropout) = 0.15;
  /// false (FFB6D): the forward accepts exactly one view. true (SyMFM6D): any number of views.
  TORCH_ARG(bool, multi_view) = true;
};

}  // namespace symfm6d::models
