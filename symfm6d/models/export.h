// TorchScript export of a PoseNet through LibTorch's tracer.
//
// The C++ frontend cannot script modules, so the export builds a torch::jit::Module that mirrors
// the C++ module tree and registers the very same parameter and buffer tensors (not copies),
// traces the C++ forward with that module as `self` (so parameters become attribute reads,
// not constants), and adds the traced graph as its `forward` method.
//
// The exported forward takes the flat list of input tensors in `ModelInput::Keys()` order
//   forward(rgb, cld_rgb_nrm, cld_xyz0, cld_nei_idx0, cld_sub_idx0, p2r_ds_nei_idx0,
//           r2p_ds_nei_idx0, ..., cld_interp_idx3, p2r_up_nei_idx0, r2p_up_nei_idx0, ...,
//           cld_interp_idx0, choose)
// and returns the tuple (seg_logits [B, C, N], kp_offsets [B, K, N, 3], ctr_offsets [B, 1, N, 3]).
// The key lists are saved in the module as the attributes `input_keys` and `output_keys`
// (List[str]) and as the extra files `input_keys.txt` / `output_keys.txt` (one name a line).
// Like every trace it is specialised to the shapes it was traced with (batch, views, image size,
// points): trace at the sizes to be served. Python: `m = torch.jit.load(path);
// out = m(*[inputs[k] for k in m.input_keys])`.
#pragma once

#include "symfm6d/models/network.h"

#include <torch/script.h>

#include <string>
#include <vector>

namespace symfm6d::models {

/// Names of the exported outputs, in tuple order: seg_logits, kp_offsets, ctr_offsets.
std::vector<std::string> ExportOutputKeys();

/// The tensors of `input` in `ModelInput::Keys()` order (throws naming an unset one).
std::vector<c10::IValue> FlatInputs(const ModelInput& input);

/// The traced forward's tuple as a ModelOutput (throws unless a 3-tuple of tensors).
ModelOutput OutputFromIValue(const c10::IValue& value);

/// Traces `net` on `example` (in eval mode: the call switches `net` to eval) into a jit module
/// that shares `net`'s parameter and buffer tensors, with the `input_keys` / `output_keys`
/// attributes set. `net` may be folded (FoldedForInference) or not.
torch::jit::Module TraceModel(PoseNet& net, const ModelInput& example);

/// Saves a module from `TraceModel` to `path`, with the extra files input_keys.txt,
/// output_keys.txt and, when not empty, `metadata_json` as meta.json.
void SaveTracedModel(const torch::jit::Module& module,
                     const std::string& path,
                     const std::string& metadata_json = "");

}  // namespace symfm6d::models
