// Mixed precision on CUDA: LibTorch's C++ autocast (at::autocast), the equivalent of Python's
// `with torch.autocast("cuda", dtype=torch.bfloat16):` for one scope.
#pragma once

#include <ATen/autocast_mode.h>
#include <torch/version.h>

namespace symfm6d::tensor {

/// While alive (and `enabled`), CUDA ops that autocast lists run in bfloat16 (matrix products,
/// convolutions) and the rest in float32. bfloat16 keeps float32's exponent range, so no loss
/// scaling is needed. Nests like Python's context manager: the weight-cast cache is cleared when
/// the outermost scope ends. CPU tensors are not affected.
class CudaAutocast {
 public:
  explicit CudaAutocast(bool enabled) : enabled_(enabled) {
    if (!enabled_) return;
    previous_enabled_ = IsEnabled();
    previous_dtype_ = Dtype();
    Set(true, at::kBFloat16);
    at::autocast::increment_nesting();
  }
  ~CudaAutocast() {
    if (!enabled_) return;
    if (at::autocast::decrement_nesting() == 0) at::autocast::clear_cache();
    Set(previous_enabled_, previous_dtype_);
  }
  CudaAutocast(const CudaAutocast&) = delete;
  CudaAutocast& operator=(const CudaAutocast&) = delete;

 private:
  // LibTorch 2.x names the device (the 1.13 functions remain, deprecated, with a warning).
#if TORCH_VERSION_MAJOR >= 2
  static bool IsEnabled() { return at::autocast::is_autocast_enabled(at::kCUDA); }
  static at::ScalarType Dtype() { return at::autocast::get_autocast_dtype(at::kCUDA); }
  static void Set(bool enabled, at::ScalarType dtype) {
    at::autocast::set_autocast_dtype(at::kCUDA, dtype);
    at::autocast::set_autocast_enabled(at::kCUDA, enabled);
  }
#else
  static bool IsEnabled() { return at::autocast::is_enabled(); }
  static at::ScalarType Dtype() { return at::autocast::get_autocast_gpu_dtype(); }
  static void Set(bool enabled, at::ScalarType dtype) {
    at::autocast::set_autocast_gpu_dtype(dtype);
    at::autocast::set_enabled(enabled);
  }
#endif

  bool enabled_;
  bool previous_enabled_ = false;
  at::ScalarType previous_dtype_ = at::kHalf;
};

}  // namespace symfm6d::tensor
