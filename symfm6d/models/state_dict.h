// State dicts: reading torch.save'd tensor dicts, loading reference weights by name, and the
// parity-fixture weight rule (shared/reference/parity/README.md).
#pragma once

#include <torch/torch.h>

#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

namespace symfm6d::models {

// ---------------------------------------------------------------------------------------------
// Parity weight rule

/// Salt of the shipped parity fixtures.
inline constexpr const char* kParitySalt = "symfm6d-parity-shared";

/// 64-bit FNV-1a of `bytes`.
uint64_t Fnv1a64(std::string_view bytes);

/// One element of the rule, with its intermediate values (for tests).
struct ParityRuleValue {
  uint64_t h = 0;   ///< FNV-1a of salt + name.
  uint64_t z = 0;   ///< Final mixed value of element `index`.
  double u = 0.0;   ///< 24-bit fraction in [0, 1).
  float value = 0;  ///< The element's value.
};

/// The rule for element `index` (flat, row-major) of the state-dict entry `name` of `shape`.
ParityRuleValue ParityRuleAt(const std::string& salt,
                             const std::string& name,
                             at::IntArrayRef shape,
                             int64_t index);

/// Every element of entry `name`: a float32 CPU tensor of `shape`.
torch::Tensor ParityRuleTensor(const std::string& salt,
                               const std::string& name,
                               at::IntArrayRef shape);

/// Overwrites every floating-point parameter and buffer of `module` by the rule, using its
/// name in `named_parameters()` / `named_buffers()` (= the reference state-dict names).
/// Integer buffers (num_batches_tracked) are left alone. A tensor listed under several names
/// (the shared PSPNet `final` conv) is written once per name in order, so it ends with the
/// values of its last name (`cnn_up_stages.3.1.0.*`), exactly as in the reference. Returns the
/// number of entries written.
int64_t FillParityWeights(torch::nn::Module& module, const std::string& salt = kParitySalt);

// ---------------------------------------------------------------------------------------------
// Tensor dicts and state-dict loading

/// LibTorch's unpickler reads a Python `collections.OrderedDict` (what `model.state_dict()`
/// returns) as None, so files must hold plain dicts: `torch.save(dict(state_dict), path)`. The
/// error for such a file says so.
///
/// Reads a `torch.save`d `dict[str, Tensor]` (zip format) in file order. Non-tensor values
/// are skipped. Throws symfm6d::core::Error naming the path when it cannot be read.
c10::Dict<std::string, torch::Tensor> ReadTensorDict(const std::string& path);

/// Reads a state dict saved with torch.save (zip format): a plain `dict[str, Tensor]`, or a
/// checkpoint dict whose "state_dict" (Lightning) or "model_state" (FFB6D .pth.tar) entry is
/// one. Name prefixes are kept (LoadStateDict strips them). Throws naming the path and the
/// top-level keys when no tensor dict is found.
c10::Dict<std::string, torch::Tensor> ReadStateDict(const std::string& path);

/// Options of `LoadStateDict`.
struct LoadStateDictOptions {
  /// Require every parameter and buffer of the module to be present.
  TORCH_ARG(bool, strict) = true;
  /// Prefixes stripped from source names when present (repeatedly, in order): Lightning
  /// checkpoints use "model.", DataParallel ones "module.".
  TORCH_ARG(std::vector<std::string>, strip_prefixes) = std::vector<std::string>{"module.",
                                                                                 "model."};
  /// Source names starting with one of these are ignored (SyMFM6D's unused compress layers).
  TORCH_ARG(std::vector<std::string>, ignore_prefixes) = std::vector<std::string>{
      "ds_compress_r2p_layers.", "up_compress_r2p_layers.", "sym_kp_ofst_layer."};
};

/// What `LoadStateDict` did.
struct LoadStateDictReport {
  int64_t loaded = 0;                   ///< Entries copied.
  std::vector<std::string> missing;     ///< Module entries without a source entry.
  std::vector<std::string> unexpected;  ///< Source entries with no module entry (not ignored).
  std::vector<std::string> mismatched;  ///< "name: module [..] vs source [..]".
};

/// Copies `state` into the parameters and buffers of `module` by name (under NoGradGuard,
/// converting dtype and device). Shape mismatches and unexpected names always throw;
/// missing names throw when `strict`. The error lists every offending name.
LoadStateDictReport LoadStateDict(torch::nn::Module& module,
                                  const c10::Dict<std::string, torch::Tensor>& state,
                                  const LoadStateDictOptions& options = LoadStateDictOptions());

// ---------------------------------------------------------------------------------------------
// Torchvision ImageNet ResNet weights

/// Renames a torchvision ResNet-18/34 state dict to the CNN stream's names (the reference's
/// mapping): conv1 → cnn_pre_stages.0, bn1 → cnn_pre_stages.1, layer1 → cnn_ds_stages.0,
/// layer2 → cnn_ds_stages.1, layer3 → cnn_ds_stages.2.0, layer4 → cnn_ds_stages.2.1; the
/// classifier fc.* is dropped. Any other name throws naming it.
c10::Dict<std::string, torch::Tensor> TorchvisionResNetToCnnStream(
    const c10::Dict<std::string, torch::Tensor>& torchvision);

/// Loads torchvision ImageNet weights (e.g. resnet34-333f7ec4.pth) into the CNN stream of
/// `module` (a PoseNet): every ResNet parameter and running statistic must be present with the
/// right shape (a ResNet-18 file for a ResNet-34 model throws listing the missing blocks);
/// everything else is left alone. The file must be in torch.save's zip format and hold a plain
/// dict; torchvision's download is an old-format OrderedDict, so convert it once with
///   python3 -c "import torch; torch.save(dict(torch.load('resnet34-333f7ec4.pth')), 'r34.pt')"
LoadStateDictReport LoadTorchvisionResNet(torch::nn::Module& module, const std::string& path);

/// The same from a dict already read.
LoadStateDictReport LoadTorchvisionResNet(torch::nn::Module& module,
                                          const c10::Dict<std::string, torch::Tensor>& torchvision);

}  // namespace symfm6d::models
