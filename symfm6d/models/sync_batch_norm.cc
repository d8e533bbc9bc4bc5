#include "symfm6d/models/sync_batch_norm.h"

#include "symfm6d/core/check.h"

#include <torch/csrc/autograd/function.h>
#include <torch/csrc/autograd/functions/utils.h>
#include <torch/version.h>

#include <memory>
#include <vector>

// LibTorch 1.13 instantiates BatchNormImplBase<D, ...>::pretty_print in its own library but does
// not export it, and a class derived from BatchNorm{1,2}dImpl needs it for its construction
// vtables. This is LibTorch's text. LibTorch 2.x defines it in the header.
#if TORCH_VERSION_MAJOR < 2
namespace torch::nn {
template <size_t D, typename Derived>
void BatchNormImplBase<D, Derived>::pretty_print(std::ostream& stream) const {
  stream << std::boolalpha << "torch::nn::BatchNorm" << D << "d(" << this->options.num_features()
         << ", eps=" << this->options.eps() << ", momentum=";
  if (this->options.momentum().has_value()) {
    stream << this->options.momentum().value();
  } else {
    stream << "None";
  }
  stream << ", affine=" << this->options.affine()
         << ", track_running_stats=" << this->options.track_running_stats() << ")";
}
template void BatchNormImplBase<1, BatchNorm1dImpl>::pretty_print(std::ostream&) const;
template void BatchNormImplBase<2, BatchNorm2dImpl>::pretty_print(std::ostream&) const;
}  // namespace torch::nn
#endif

namespace symfm6d::models {
namespace {

// The backward of a sum over processes is a sum over processes of the incoming gradients (every
// process's loss depends on every process's statistics).
struct AllReduceSumBackward : public torch::autograd::Node {
  StatsReducer reducer;
  torch::autograd::variable_list apply(torch::autograd::variable_list&& grads) override {
    torch::Tensor g = grads[0].to(torch::kDouble).contiguous().clone();
    reducer(g);
    return {g};
  }
  std::string name() const override { return "symfm6d::models::AllReduceSumBackward"; }
};

// `t` (float64) summed over every process, differentiable.
torch::Tensor AllReduceSum(const torch::Tensor& t, const StatsReducer& reducer) {
  torch::Tensor out = t.detach().contiguous().clone();
  reducer(out);
  if (t.requires_grad()) {
    std::shared_ptr<AllReduceSumBackward> node(new AllReduceSumBackward(),
                                               torch::autograd::deleteNode);
    node->reducer = reducer;
    node->set_next_edges(torch::autograd::collect_next_edges(t));
    torch::autograd::set_history(out, node);
  }
  return out;
}

}  // namespace

torch::Tensor SyncBatchNormForward(const torch::Tensor& x,
                                   const torch::Tensor& weight,
                                   const torch::Tensor& bias,
                                   torch::Tensor running_mean,
                                   torch::Tensor running_var,
                                   double momentum,
                                   double eps,
                                   const StatsReducer& reducer) {
  SYMFM6D_CHECK(x.dim() >= 2, "SyncBatchNorm: input must be [B, C, ...], got ", x.dim(), " dims");
  SYMFM6D_CHECK(static_cast<bool>(reducer), "SyncBatchNorm: no reducer");
  const int64_t channels = x.size(1);
  std::vector<int64_t> dims{0};
  for (int64_t d = 2; d < x.dim(); ++d) dims.push_back(d);
  std::vector<int64_t> shape(static_cast<size_t>(x.dim()), 1);
  shape[1] = channels;
  // Two passes, as torch's own batch norm: the mean over every process first, then the mean
  // squared deviation from it (E[x²] − E[x]² would lose the variance to cancellation where the
  // mean is large, as on raw pixel values). Sums accumulate in float64.
  const torch::Tensor sums =
      AllReduceSum(torch::cat({x.sum(dims, false, torch::kDouble),
                               torch::full({1}, static_cast<double>(x.numel() / channels),
                                           x.options().dtype(torch::kDouble))}),
                   reducer);
  const double n = sums.narrow(0, channels, 1).detach().item<double>();
  SYMFM6D_CHECK(n > 1, "SyncBatchNorm: expected more than 1 value per channel over all processes");
  const torch::Tensor mean = sums.narrow(0, 0, channels) / n;
  const torch::Tensor centered = x - mean.to(x.scalar_type()).view(shape);
  const torch::Tensor var =
      AllReduceSum((centered * centered).sum(dims, false, torch::kDouble), reducer) / n;
  if (running_mean.defined() && running_var.defined()) {
    torch::NoGradGuard no_grad;
    running_mean.mul_(1 - momentum).add_(mean.detach().to(running_mean.dtype()), momentum);
    running_var.mul_(1 - momentum)
        .add_((var.detach() * (n / (n - 1))).to(running_var.dtype()), momentum);
  }
  const torch::Tensor invstd = torch::rsqrt(var + eps);
  torch::Tensor scale = invstd.to(x.scalar_type());
  if (weight.defined()) scale = scale * weight;
  torch::Tensor y = centered * scale.view(shape);
  if (bias.defined()) y = y + bias.view(shape);
  return y;
}

int64_t EnableSyncBatchNorm(torch::nn::Module& module, const StatsReducer& reducer) {
  int64_t changed = 0;
  for (const std::shared_ptr<torch::nn::Module>& m : module.modules(/*include_self=*/true)) {
    if (auto* bn = m->as<SyncBatchNorm1dImpl>()) {
      bn->set_reducer(reducer);
      ++changed;
    } else if (auto* bn2 = m->as<SyncBatchNorm2dImpl>()) {
      bn2->set_reducer(reducer);
      ++changed;
    }
  }
  return changed;
}

}  // namespace symfm6d::models
