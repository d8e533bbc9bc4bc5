// The training objective (docs/method.md §3): focal loss on the segmentation, L1 losses on the
// keypoint and centre offsets normalised by the number of foreground points, and the paper's
// symmetry-aware keypoint loss, which compares each object's prediction with the closest of its
// symmetry hypotheses.
#pragma once

#include "symfm6d/data/tensors.h"
#include "symfm6d/models/network.h"

#include <torch/torch.h>

namespace symfm6d::losses {

struct LossOptions {
  /// The reference code weights segmentation 2, keypoints 1, centre 1 (train_ycb.py /
  /// lightning_train.py); the paper's text puts the 2 on the keypoint term instead.
  double seg_weight = 2.0;
  double kp_weight = 1.0;
  double ctr_weight = 1.0;
  double focal_gamma = 2.0;
  /// The symmetry-aware keypoint (and centre) loss. Off: hypothesis 0 (the annotated pose) is
  /// the target of every object, through the same code path.
  bool symmetry_aware = true;
  void Check() const;
};

struct LossTerms {
  torch::Tensor total;         ///< Scalar: the weighted sum, differentiable.
  torch::Tensor seg, kp, ctr;  ///< Scalars, unweighted.
  /// [B, N] int64: the hypothesis chosen for every point's object (0 for background or with
  /// symmetry_aware off).
  torch::Tensor chosen_hypothesis;
};

/// Focal loss −(1 − p_t)^γ·log p_t averaged over every point of the batch.
/// logits: [B, C, N]; labels: [B, N] int64 in [0, C).
torch::Tensor FocalLoss(const torch::Tensor& logits, const torch::Tensor& labels, double gamma);

/// The reference's of_l1_loss: for every batch element b and keypoint k,
/// Σ_{foreground points} Σ_xyz |pred − target| / (number of foreground points + 1e-3), summed over
/// b and k. pred, target: [B, N, K, 3]; labels: [B, N] (foreground = label > 0).
torch::Tensor OffsetL1Loss(const torch::Tensor& pred,
                           const torch::Tensor& target,
                           const torch::Tensor& labels);

/// For every batch element and every object instance (points sharing an instance index, so two
/// instances of one class choose apart), the hypothesis s that minimises
/// Σ_points Σ_k ‖pred − target_s‖₂ over the hypotheses valid for all its points, without gradient.
/// pred: [B, N, K, 3]; sym_targets: [B, N, S, K, 3]; sym_valid: [B, N, S]; instances: [B, N]
/// int64 (−1 = background). Returns [B, N] int64 (0 on background).
torch::Tensor ChooseHypotheses(const torch::Tensor& pred,
                               const torch::Tensor& sym_targets,
                               const torch::Tensor& sym_valid,
                               const torch::Tensor& instances);

/// The whole objective for a network output and a batch's targets.
LossTerms ComputeLoss(const models::ModelOutput& output,
                      const data::Targets& targets,
                      const LossOptions& options);

/// Data-parallel training: the loss of one of `shards` equal parts of a batch, such that the
/// average of the parts' gradients (what the gradient all-reduce computes) is the gradient of
/// ComputeLoss on the whole batch. The focal term is a mean over the batch's points and stays as
/// it is; the offset terms are sums over the batch's samples and are multiplied by `shards`.
torch::Tensor ShardLoss(const LossTerms& terms, const LossOptions& options, int64_t shards);

}  // namespace symfm6d::losses
