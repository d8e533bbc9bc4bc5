// Mixed precision on CUDA: LibTorch 1.13's C++ autocast (at::autocast), the equivalent of
// Python's `with torch.autocast("cuda", dtype=torch.bfloat16):` for one scope.
#pragma once

#include <ATen/autocast_mode.h>

namespace symfm6d::tensor {

/// While alive (and `enabled`), CUDA ops that autocast lists run in bfloat16 (matrix products,
/// convolutions) and the rest in float32. bfloat16 keeps float32's exponent range, so no loss
/// scaling is needed. Nests like Python's context manager: the weight-cast cache is cleared when
/// the outermost scope ends. CPU tensors are not affected.
class CudaAutocast {
 public:
  explicit CudaAutocast(bool enabled) : enabled_(enabled) {
    if (!enabled_) return;
    previous_enabled_ = at::autocast::is_enabled();
    previous_dtype_ = at::autocast::get_autocast_gpu_dtype();
    at::autocast::set_autocast_gpu_dtype(at::kBFloat16);
    at::autocast::set_enabled(true);
    at::autocast::increment_nesting();
  }
  ~CudaAutocast() {
    if (!enabled_) return;
    if (at::autocast::decrement_nesting() == 0) at::autocast::clear_cache();
    at::autocast::set_enabled(previous_enabled_);
    at::autocast::set_autocast_gpu_dtype(previous_dtype_);
  }
  CudaAutocast(const CudaAutocast&) = delete;
  CudaAutocast& operator=(const CudaAutocast&) = delete;

 private:
  bool enabled_;
  bool previous_enabled_ = false;
  at::ScalarType previous_dtype_ = at::kHalf;
};

}  // namespace symfm6d::tensor
