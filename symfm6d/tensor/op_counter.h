// Counting what LibTorch executes: multiply-accumulates of every convolution and matrix product,
// and the self time of every op, without touching the model code.
//
// LibTorch C++ has no module forward hooks, so the count is taken one level lower, at the
// dispatcher: at::RecordFunction observer callbacks see every aten op that runs on the calling
// thread, with its actual input tensors (the mechanism the autograd profiler uses). MACs are
// computed from those shapes:
//  - aten::convolution (every Conv1d/Conv2d/Conv3d, transposed too): N · C_out · Π(out spatial)
//    · C_in/groups · Π(kernel); aten::convolution_backward: that count for each gradient it
//    computes (input and/or weight; the bias gradient is a sum, not counted);
//  - aten::mm, addmm (Linear), bmm, baddbmm: n·k·m (times the batch); mv, addmv: n·k; dot: n.
// Ops that run inside a counted op (the backend kernels of a convolution, an mm inside a matmul)
// are not counted again. Element-wise work (batch norm, activations, bilinear up-sampling,
// gathers) is not counted: FLOPs here mean matrix work, 1 MAC = 2 FLOP.
#pragma once

#include <cstdint>
#include <map>
#include <string>
#include <vector>

namespace symfm6d::tensor {

/// One op name's totals while an OpRecorder was alive.
struct OpStats {
  std::string name;  ///< "aten::convolution", "autograd::engine::evaluate_function: ...".
  int64_t calls = 0;
  double self_ms = 0;   ///< Wall time inside the op minus the time in the ops it called.
  double total_ms = 0;  ///< Wall time inside the op (nested calls of the same name both count).
  int64_t macs = 0;     ///< Multiply-accumulates (counted ops only).
};

/// Records the ops that run on the constructing thread while it is alive. At most one recorder
/// per thread (a second one throws core::Error). Not copyable.
/// Example: { OpRecorder rec; net->forward(input); gflop = 2e-9 * rec.macs(); }
class OpRecorder {
 public:
  /// `time_ops`: also measure per-op wall time (adds a clock read per op).
  explicit OpRecorder(bool time_ops = false);
  ~OpRecorder();
  OpRecorder(const OpRecorder&) = delete;
  OpRecorder& operator=(const OpRecorder&) = delete;

  /// Multiply-accumulates counted so far.
  int64_t macs() const;
  /// Per op name, sorted by self time (then MACs) in decreasing order.
  std::vector<OpStats> Stats() const;
  /// Clears the counts (keeps recording).
  void Reset();

 private:
  uint64_t handle_ = 0;
};

/// MACs of one convolution from its shapes: input [N, C_in, *spatial], weight
/// [C_out, C_in/groups, *kernel] ([C_in, C_out/groups, *kernel] when transposed). Throws
/// core::Error on inconsistent sizes.
int64_t ConvolutionMacs(const std::vector<int64_t>& input,
                        const std::vector<int64_t>& weight,
                        const std::vector<int64_t>& stride,
                        const std::vector<int64_t>& padding,
                        const std::vector<int64_t>& dilation,
                        bool transposed,
                        const std::vector<int64_t>& output_padding,
                        int64_t groups);

}  // namespace symfm6d::tensor
