#include "symfm6d/losses/losses.h"

#include "symfm6d/core/check.h"
#include "symfm6d/tensor/tensor.h"

namespace symfm6d::losses {

void LossOptions::Check() const {
  SYMFM6D_CHECK(seg_weight >= 0 && kp_weight >= 0 && ctr_weight >= 0,
                "LossOptions: weights must be >= 0");
  SYMFM6D_CHECK(focal_gamma >= 0, "LossOptions.focal_gamma must be >= 0, got ", focal_gamma);
}

torch::Tensor FocalLoss(const torch::Tensor& logits, const torch::Tensor& labels, double gamma) {
  SYMFM6D_CHECK_SHAPE(logits, {-1, -1, -1});
  SYMFM6D_CHECK_SHAPE(labels, {logits.size(0), logits.size(2)});
  const torch::Tensor log_p =
      torch::log_softmax(logits, 1).gather(1, labels.unsqueeze(1)).squeeze(1);
  const torch::Tensor p = log_p.exp();
  return (-(1 - p).pow(gamma) * log_p).mean();
}

torch::Tensor OffsetL1Loss(const torch::Tensor& pred,
                           const torch::Tensor& target,
                           const torch::Tensor& labels) {
  SYMFM6D_CHECK_SHAPE(pred, {-1, -1, -1, 3});
  SYMFM6D_CHECK(pred.sizes() == target.sizes(), "OffsetL1Loss: prediction ",
                tensor::ShapeString(pred.sizes()), " vs target ",
                tensor::ShapeString(target.sizes()));
  SYMFM6D_CHECK_SHAPE(labels, {pred.size(0), pred.size(1)});
  const torch::Tensor foreground = (labels > 0).to(pred.dtype());                // [B, N]
  const torch::Tensor per_point = (pred - target).abs().sum(3);                  // [B, N, K]
  const torch::Tensor numerator = (per_point * foreground.unsqueeze(2)).sum(1);  // [B, K]
  const torch::Tensor denominator = foreground.sum(1, /*keepdim=*/true) + 1e-3;  // [B, 1]
  return (numerator / denominator).sum();
}

torch::Tensor ChooseHypotheses(const torch::Tensor& pred,
                               const torch::Tensor& sym_targets,
                               const torch::Tensor& sym_valid,
                               const torch::Tensor& instances) {
  torch::NoGradGuard no_grad;
  const int64_t b = pred.size(0), n = pred.size(1), s = sym_targets.size(2);
  SYMFM6D_CHECK_SHAPE(sym_targets, {b, n, -1, pred.size(2), 3});
  SYMFM6D_CHECK_SHAPE(sym_valid, {b, n, s});
  SYMFM6D_CHECK(instances.defined(), "ChooseHypotheses: the targets have no instance indices");
  SYMFM6D_CHECK_SHAPE(instances, {b, n});
  const torch::Tensor foreground = instances >= 0;  // [B, N]
  const int64_t objects = b * n > 0 ? instances.max().item<int64_t>() + 1 : 0;
  if (objects <= 0) return torch::zeros({b, n}, instances.options().dtype(torch::kInt64));
  // Per point and hypothesis: Σ_k ‖pred − target_s‖₂, summed over each instance's points.
  const torch::Tensor distance = (pred.unsqueeze(2) - sym_targets).norm(2, 4).sum(3);  // [B, N, S]
  const torch::Tensor object = instances.clamp_min(0).to(torch::kInt64);               // [B, N]
  const torch::Tensor index = object.unsqueeze(2).expand({b, n, s});
  const torch::Tensor fg = foreground.unsqueeze(2).to(distance.dtype());
  const torch::Tensor score =
      torch::zeros({b, objects, s}, distance.options()).scatter_add_(1, index, distance * fg);
  // A hypothesis counts only when it is valid for every point of the instance.
  const torch::Tensor invalid = torch::zeros({b, objects, s}, distance.options())
                                    .scatter_add_(1, index, (~sym_valid).to(distance.dtype()) * fg);
  const torch::Tensor best =
      torch::where(invalid > 0, torch::full_like(score, INFINITY), score).argmin(2);  // [B, O]
  return best.gather(1, object) * foreground.to(torch::kInt64);
}

LossTerms ComputeLoss(const models::ModelOutput& output,
                      const data::Targets& targets,
                      const LossOptions& options) {
  options.Check();
  LossTerms terms;
  terms.seg = FocalLoss(output.seg_logits, targets.labels, options.focal_gamma);
  const torch::Tensor kp_pred = output.kp_offsets.permute({0, 2, 1, 3});    // [B, N, K, 3]
  const torch::Tensor ctr_pred = output.ctr_offsets.permute({0, 2, 1, 3});  // [B, N, 1, 3]
  const int64_t b = kp_pred.size(0), n = kp_pred.size(1);
  const int64_t s = targets.sym_kp_offsets.size(2);
  const torch::Tensor sym_ctr = targets.sym_ctr_offsets.view({b, n, s, 1, 3});
  torch::Tensor ctr_choice;
  if (options.symmetry_aware) {
    // As the reference: the keypoints and the centre each take their closest hypothesis.
    terms.chosen_hypothesis = ChooseHypotheses(kp_pred.detach(), targets.sym_kp_offsets,
                                               targets.sym_valid, targets.instances);
    ctr_choice = ChooseHypotheses(ctr_pred.detach(), sym_ctr, targets.sym_valid, targets.instances);
  } else {
    terms.chosen_hypothesis =
        torch::zeros({b, n}, torch::TensorOptions().dtype(torch::kInt64).device(kp_pred.device()));
    ctr_choice = terms.chosen_hypothesis;
  }
  // Gather every point's chosen target: [B, N, S, K, 3] → [B, N, K, 3].
  const torch::Tensor kp_target =
      targets.sym_kp_offsets
          .gather(
              2,
              terms.chosen_hypothesis.view({b, n, 1, 1, 1}).expand({b, n, 1, kp_pred.size(2), 3}))
          .squeeze(2);
  const torch::Tensor ctr_target =
      sym_ctr.gather(2, ctr_choice.view({b, n, 1, 1, 1}).expand({b, n, 1, 1, 3})).squeeze(2);
  terms.kp = OffsetL1Loss(kp_pred, kp_target, targets.labels);
  terms.ctr = OffsetL1Loss(ctr_pred, ctr_target, targets.labels);
  terms.total = options.seg_weight * terms.seg + options.kp_weight * terms.kp +
                options.ctr_weight * terms.ctr;
  return terms;
}

torch::Tensor ShardLoss(const LossTerms& terms, const LossOptions& options, int64_t shards) {
  SYMFM6D_CHECK(shards >= 1, "ShardLoss: shards must be >= 1, got ", shards);
  const double n = static_cast<double>(shards);
  return options.seg_weight * terms.seg +
         n * (options.kp_weight * terms.kp + options.ctr_weight * terms.ctr);
}

}  // namespace symfm6d::losses
