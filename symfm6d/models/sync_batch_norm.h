// Batch norm that can compute its batch statistics over several processes (synchronised batch
// norm, as torch.nn.SyncBatchNorm). The network's batch norms are these classes: without a
// reducer, and in eval mode, they are exactly torch::nn::BatchNorm1d / BatchNorm2d (same
// parameters, buffers and state-dict names; FoldBatchNorm and `as<BatchNorm2dImpl>()` see them
// as such). With a reducer (EnableSyncBatchNorm), training-mode statistics are summed over every
// process: per channel the sum, the sum of squares and the count in the forward pass, the sums
// of the gradient and of gradient·x̂ in the backward pass. The models layer knows nothing about
// processes: the reducer is a function that sums a tensor in place over all of them.
#pragma once

#include <torch/torch.h>

#include <cstdint>
#include <functional>

namespace symfm6d::models {

/// Sums `t` (a contiguous float64 tensor) in place over every process; throws on failure.
using StatsReducer = std::function<void(torch::Tensor& t)>;

/// y = (x − μ)/√(σ² + ε)·γ + β with μ, σ² over dims {0, 2, 3, …} of every process's `x`; updates
/// the running statistics as torch's batch norm does (momentum, unbiased variance). `weight`,
/// `bias` may be undefined. Differentiable in x, weight and bias; the backward pass reduces as
/// well (every process must run it). The returned gradients of weight and bias are this
/// process's share (summing them over processes gives the full gradient; averaging, as the
/// gradient all-reduce does, matches losses that are averaged over processes).
torch::Tensor SyncBatchNormForward(const torch::Tensor& x,
                                   const torch::Tensor& weight,
                                   const torch::Tensor& bias,
                                   torch::Tensor running_mean,
                                   torch::Tensor running_var,
                                   double momentum,
                                   double eps,
                                   const StatsReducer& reducer);

/// torch::nn::BatchNorm1d / BatchNorm2d with an optional reducer.
template <typename Base>
class SyncBatchNormImpl : public Base {
 public:
  explicit SyncBatchNormImpl(const torch::nn::BatchNormOptions& options) : Base(options) {}
  torch::Tensor forward(const torch::Tensor& input) {
    if (!reducer_ || !this->is_training()) return Base::forward(input);
    this->_check_input_dim(input);
    double factor = this->options.momentum().value_or(0.0);
    if (this->options.track_running_stats() && this->num_batches_tracked.defined()) {
      this->num_batches_tracked += 1;
      if (!this->options.momentum().has_value())
        factor = 1.0 / this->num_batches_tracked.template item<double>();
    }
    return SyncBatchNormForward(input, this->weight, this->bias, this->running_mean,
                                this->running_var, factor, this->options.eps(), reducer_);
  }
  void set_reducer(StatsReducer reducer) { reducer_ = std::move(reducer); }
  bool synchronised() const { return static_cast<bool>(reducer_); }

 private:
  StatsReducer reducer_;
};

class SyncBatchNorm1dImpl : public SyncBatchNormImpl<torch::nn::BatchNorm1dImpl> {
 public:
  using SyncBatchNormImpl<torch::nn::BatchNorm1dImpl>::SyncBatchNormImpl;
};
TORCH_MODULE(SyncBatchNorm1d);

class SyncBatchNorm2dImpl : public SyncBatchNormImpl<torch::nn::BatchNorm2dImpl> {
 public:
  using SyncBatchNormImpl<torch::nn::BatchNorm2dImpl>::SyncBatchNormImpl;
};
TORCH_MODULE(SyncBatchNorm2d);

/// Gives every SyncBatchNorm1d / SyncBatchNorm2d in `module` the reducer (an empty function
/// turns synchronisation off again). Returns how many batch norms were changed.
int64_t EnableSyncBatchNorm(torch::nn::Module& module, const StatsReducer& reducer);

}  // namespace symfm6d::models
