// The FFB6D / SyMFM6D pose network: a ResNet+PSPNet image stream and a RandLA-Net point stream
// with bidirectional fusion after every encoder and decoder stage, and three per-point heads.
//
// Parameter and buffer names equal the reference `state_dict()` names, e.g.
// `cnn_ds_stages.0.0.conv1.weight`, `rndla_ds_stages.2.lfa.att_pooling_1.fc.weight`,
// `ds_fuse_r2p_pre_layers.3.normlayer.bn.running_var`, `kp_ofst_layer.3.conv.bias`. The PSPNet
// `final` 1×1 conv is one module registered under `cnn_up_stages.2.0` and `cnn_up_stages.3.1`,
// so `named_parameters()` lists its two tensors under both names (as the reference state dict
// does) while `parameters()` holds them twice too: count unique tensors with
// `CountUniqueParameters`. SyMFM6D's unused `ds_compress_r2p_layers` / `up_compress_r2p_layers`
// are not created.
//
// Multi-view: `rgb` [B, V, 3, H, W] runs through the CNN as B·V images; one RandLA-Net runs over
// the fused cloud (all views' points, view-major); pixel→point gathers read each point's own
// view; point→pixel takes the nearest point of the fused cloud. V = 1 is FFB6D.
#pragma once

#include "symfm6d/models/input_contract.h"
#include "symfm6d/models/layers.h"
#include "symfm6d/models/options.h"

#include <torch/torch.h>

#include <array>
#include <cstdint>
#include <string>
#include <vector>

namespace symfm6d::models {

/// Network inputs under the reference key names: member `cld_xyz[i]` is input `cld_xyz{i}`.
/// Notation: V views, N_v points per view, N = V·N_v, N_i = N / s^i, n_i = N_v / s^i with
/// s = sub_sampling (4), K neighbours (knn, 16), h_s·w_s the size of the stride-s pixel map.
/// Single-view tensors may omit the V axis (FFB6D layout); the forward treats them as V = 1. Index
/// tensors are int64 (int32 is converted) and count from 0; pixel indices are row-major in their
/// own view's map.
struct ModelInput {
  torch::Tensor rgb;          ///< [B, V, 3, H, W] or [B, 3, H, W], float 0..255, not normalised.
  torch::Tensor cld_rgb_nrm;  ///< [B, C_in, N] per-point features (xyz, rgb, normal).
  std::array<torch::Tensor, kNumLayers> cld_xyz;            ///< [B, N_i, 3].
  std::array<torch::Tensor, kNumLayers> cld_nei_idx;        ///< [B, N_i, K] within layer i.
  std::array<torch::Tensor, kNumLayers> cld_sub_idx;        ///< [B, N_{i+1}, K] pooling rows.
  std::array<torch::Tensor, kNumLayers> cld_interp_idx;     ///< [B, N_i, 1] into layer i+1.
  std::array<torch::Tensor, kNumLayers> r2p_ds_nei_idx;     ///< [B, V, n_{i+1}, K] pixels.
  std::array<torch::Tensor, kNumLayers> p2r_ds_nei_idx;     ///< [B, V, h_s·w_s, 1] into N_{i+1}.
  std::array<torch::Tensor, kNumUpFusions> r2p_up_nei_idx;  ///< [B, V, n_{3-j}, K] pixels.
  std::array<torch::Tensor, kNumUpFusions> p2r_up_nei_idx;  ///< [B, V, h_s·w_s, 1] into N_{3-j}.
  torch::Tensor choose;  ///< [B, V, 1, N_v] or [B, 1, N]: full-resolution pixel of each point.

  /// Builds the input from a dict with the reference key names (extra keys are ignored, a
  /// missing key throws naming it).
  static ModelInput FromDict(const c10::Dict<std::string, torch::Tensor>& dict);
  /// The same from the GenericDict that `torch::pickle_load` returns for a torch.save'd dict.
  static ModelInput FromGenericDict(const c10::Dict<c10::IValue, c10::IValue>& dict);
  /// Every tensor under its reference key name, in the order the reference forward reads them.
  c10::Dict<std::string, torch::Tensor> ToDict() const;
  /// A copy with every tensor moved to `device`.
  ModelInput To(const torch::Device& device) const;
  /// The reference key names in `ToDict` order (rgb, cld_rgb_nrm, cld_xyz0, …, choose): the
  /// order of the flat tensor list that an exported TorchScript forward takes.
  static std::vector<std::string> Keys();
};

/// Network outputs (reference names in brackets).
struct ModelOutput {
  torch::Tensor seg_logits;   ///< [B, C, N] class logits, no softmax (`pred_rgbd_segs`).
  torch::Tensor kp_offsets;   ///< [B, K_kp, N, 3] point − keypoint (`pred_kp_ofs`).
  torch::Tensor ctr_offsets;  ///< [B, 1, N, 3] point − centre (`pred_ctr_ofs`).
};

/// Random but valid inputs (uniform features and indices in range), e.g. for tests and timing.
/// Multi-view layout (V axis present) unless `single_view_layout` (then `views` must be 1).
/// Requires H, W divisible by 8 and `points_per_view` divisible by 256.
ModelInput RandomModelInput(int64_t batch,
                            int64_t views,
                            int64_t height,
                            int64_t width,
                            int64_t points_per_view,
                            int64_t knn = 16,
                            int64_t point_features = 9,
                            bool single_view_layout = false);

/// The FFB6D / SyMFM6D network.
class PoseNetImpl : public torch::nn::Module {
 public:
  /// Throws symfm6d::core::Error naming the first invalid option.
  explicit PoseNetImpl(const ModelOptions& options);
  /// Checks the input shapes (throws naming the offending key) and runs the network.
  ModelOutput forward(const ModelInput& input);
  void pretty_print(std::ostream& stream) const override;

  const ModelOptions& options() const { return options_; }

  /// Inference only (eval mode; throws in training mode): folds every batch norm into the
  /// convolution before it, using the running statistics. Folded convolutions get a bias, the
  /// BN modules become Identity (or empty wrappers), so the state dict no longer matches the
  /// reference's. Idempotent.
  void FuseBatchNorm();
  /// Memory format of the image stream: the input images and every 4-D conv weight of the CNN
  /// encoder/decoder and of the point→pixel fusion are converted (in place, same parameter
  /// objects). torch::MemoryFormat::Contiguous (default) or ChannelsLast.
  void set_cnn_memory_format(torch::MemoryFormat format);
  torch::MemoryFormat cnn_memory_format() const { return cnn_memory_format_; }
  /// The PSP pyramid pooling and the up-sampling blocks (in > out channels) computed in the
  /// reordered form that needs fewer products (see PspModuleImpl, PspUpsampleImpl): the same
  /// function up to float rounding (tested within 1e-4, outputs and gradients). On by default;
  /// off: the reference's order of operations.
  void set_reordered_upsampling(bool reordered);

 private:
  ModelOptions options_;
  torch::MemoryFormat cnn_memory_format_ = torch::MemoryFormat::Contiguous;
  torch::nn::Sequential cnn_pre_{nullptr};
  ConvBnAct rndla_pre_{nullptr};
  std::vector<Chain> cnn_ds_, cnn_up_;
  std::vector<DilatedResBlock> rndla_ds_;
  std::vector<ConvBnAct> rndla_up_;
  std::vector<ConvBnAct> ds_r2p_pre_, ds_r2p_fuse_, ds_p2r_pre_, ds_p2r_fuse_;
  std::vector<ConvBnAct> up_r2p_pre_, up_r2p_fuse_, up_p2r_pre_, up_p2r_fuse_;
  torch::nn::Sequential seg_head_{nullptr}, ctr_head_{nullptr}, kp_head_{nullptr};
};
TORCH_MODULE(PoseNet);

/// Options of `FoldedForInference`.
struct InferenceOptions {
  /// Fold batch norm into the convolutions.
  TORCH_ARG(bool, fold_batch_norm) = true;
  /// Image-stream memory format (see PoseNetImpl::set_cnn_memory_format).
  TORCH_ARG(torch::MemoryFormat, cnn_memory_format) = torch::MemoryFormat::Contiguous;
};

/// A new model for inference: same options, a copy of `net`'s parameters and buffers (same
/// device), eval mode, batch norm folded and the image stream in the requested memory format.
/// Outputs equal `net` in eval mode within float rounding (tested: 1e-4 relative to max|ref|).
/// `net` is not changed.
PoseNet FoldedForInference(const PoseNet& net, const InferenceOptions& options = {});

/// A process-wide CPU buffer cache for repeated inference. Without it every large temporary of a
/// forward pass is a fresh mmap (glibc) whose pages fault in on first touch; with it, freed
/// buffers of ≥ 1 MiB are kept in size classes (≤ 12.5 % rounding) and handed out again, so a
/// second forward pass of the same sizes touches no new pages. Installed as LibTorch's CPU
/// allocator on the first call (tensors allocated before keep their own deleter). Disabling
/// stops new allocations from using the cache but keeps what is parked (TrimCpuBufferCache
/// frees it). At most `max_cached_bytes` are parked; more is freed.
void SetCpuBufferCache(bool enabled, size_t max_cached_bytes = size_t{8} << 30);

/// Frees every parked buffer of the CPU buffer cache.
void TrimCpuBufferCache();

/// Counters of the CPU buffer cache.
struct CpuBufferCacheStats {
  int64_t hits = 0;         ///< Allocations served from the cache.
  int64_t misses = 0;       ///< Cacheable allocations that needed fresh memory.
  size_t cached_bytes = 0;  ///< Bytes parked now.
};
CpuBufferCacheStats GetCpuBufferCacheStats();

/// Throws symfm6d::core::Error naming the first invalid option.
void ValidateModelOptions(const ModelOptions& options);

/// Number of distinct parameter tensors' elements (shared tensors counted once).
int64_t CountUniqueParameters(const torch::nn::Module& module);

/// Names accepted by `CreateModel`, in table order: "symfm6d", "ffb6d".
std::vector<std::string> ModelNames();

/// "symfm6d": any number of views (multi_view = true). "ffb6d": one view (multi_view = false).
/// Other fields of `options` are used as given. An unknown name throws listing the known ones.
PoseNet CreateModel(const std::string& name, const ModelOptions& options = ModelOptions());

}  // namespace symfm6d::models
