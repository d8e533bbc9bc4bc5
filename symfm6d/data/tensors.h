// Samples as tensors: one preprocess::Sample → the network's ModelInput plus the training
// targets, and the collation of several samples into a batch.
#pragma once

#include "symfm6d/models/network.h"
#include "symfm6d/preprocess/sample_builder.h"

#include <torch/torch.h>

#include <vector>

namespace symfm6d::data {

/// Training targets of a batch (B samples, N points each, K keypoints, S hypothesis slots).
struct Targets {
  torch::Tensor labels;     ///< [B, N] int64 class ids, 0 = background.
  torch::Tensor instances;  ///< [B, N] int64 object instance of the sample, −1 = background.
  torch::Tensor
      kp_offsets;  ///< [B, N, K, 3] float: point − keypoint (the reference's kp_targ_ofst).
  torch::Tensor ctr_offsets;      ///< [B, N, 1, 3] float: point − centre.
  torch::Tensor sym_kp_offsets;   ///< [B, N, S, K, 3] float: offsets to each symmetry hypothesis.
  torch::Tensor sym_ctr_offsets;  ///< [B, N, S, 3] float.
  torch::Tensor sym_valid;        ///< [B, N, S] bool: hypothesis s exists for the point's object.
};

/// A batch: the network's input (multi-view layout, V axis present) and the targets.
struct Batch {
  models::ModelInput input;
  Targets targets;
  int64_t size() const { return input.rgb.defined() ? input.rgb.size(0) : 0; }
};

/// Sets the pyramid (layers, knn, sub_sampling) and fusion (pixels per point, strides) options
/// of `options` from the network's input contract. Throws when the contract is invalid.
void ApplyInputContract(const models::InputContract& contract, preprocess::SampleOptions& options);

/// One sample as a batch of size 1 (CPU tensors; images as float 0..255, RGB). Every index array
/// and the point features are checked against `contract` before they are read: a sample built
/// with other options (knn, sub_sampling, layers, views) throws naming the tensor.
Batch ToBatch(const preprocess::Sample& sample, const models::InputContract& contract);

/// Concatenates batches along the batch axis. Every batch must have the same views, image size,
/// points, keypoints and hypothesis slots; a mismatch throws naming the tensor and both shapes.
Batch Collate(const std::vector<Batch>& batches);

/// A copy with every tensor on `device` (pinned host memory first when copying to CUDA).
Batch ToDevice(const Batch& batch, const torch::Device& device);

}  // namespace symfm6d::data
