#include "symfm6d/tensor/op_counter.h"

#include "symfm6d/core/check.h"

#include <ATen/record_function.h>
#include <torch/torch.h>

#include <algorithm>
#include <chrono>
#include <cstring>
#include <memory>

namespace symfm6d::tensor {
namespace {

using Clock = std::chrono::steady_clock;

struct Frame : at::ObserverContext {
  const char* name = "";
  Clock::time_point start;
  double child_ms = 0;
  Frame* parent = nullptr;
  bool matrix_op = false;  ///< A counted kind of op (nested ones of this kind are not counted).
  int64_t macs = 0;
};

struct RecorderState {
  bool active = false;
  bool time_ops = false;
  int counted_depth = 0;  ///< Open matrix ops on this thread.
  Frame* top = nullptr;
  int64_t macs = 0;
  std::map<std::string, OpStats> stats;
};

thread_local RecorderState t_state;

std::vector<int64_t> Sizes(const c10::IValue& value) {
  SYMFM6D_CHECK(value.isTensor(), "OpRecorder: expected a tensor argument");
  const auto sizes = value.toTensor().sizes();
  return {sizes.begin(), sizes.end()};
}

std::vector<int64_t> Ints(const c10::IValue& value) {
  if (value.isIntList()) return value.toIntVector();
  if (value.isInt()) return {value.toInt()};
  std::vector<int64_t> out;
  if (value.isList()) {
    for (const c10::IValue& item : value.toListRef()) {
      SYMFM6D_CHECK(item.isInt(), "OpRecorder: expected an int list argument");
      out.push_back(item.toInt());
    }
  }
  return out;
}

int64_t ConvolutionMacsFromInputs(c10::ArrayRef<const c10::IValue> in, int first_shape) {
  // convolution:          (input, weight, bias, stride, padding, dilation, transposed, out_pad,
  //                        groups)
  // convolution_backward: (grad_out, input, weight, bias_sizes, stride, ..., groups, mask)
  const int p = first_shape;
  return ConvolutionMacs(Sizes(in[p]), Sizes(in[p + 1]), Ints(in[p + 3]), Ints(in[p + 4]),
                         Ints(in[p + 5]), in[p + 6].toBool(), Ints(in[p + 7]), in[p + 8].toInt());
}

int64_t MatrixMacs(const std::vector<int64_t>& a, const std::vector<int64_t>& b) {
  // [.., n, k] × [.., k, m]
  SYMFM6D_CHECK(a.size() >= 2 && b.size() >= 2, "OpRecorder: matrix product of non-matrices");
  int64_t batch = 1;
  for (size_t i = 0; i + 2 < a.size(); ++i) batch *= a[i];
  return batch * a[a.size() - 2] * a.back() * b.back();
}

/// MACs of a counted op from its inputs; false when the op is not one of the counted kinds.
bool CountedMacs(const at::RecordFunction& fn, int64_t* macs) {
  const char* name = fn.name();
  if (std::strncmp(name, "aten::", 6) != 0) return false;
  const std::string op = name + 6;
  static const char* const kOps[] = {
      "convolution", "convolution_backward", "mm", "addmm", "bmm", "baddbmm", "mv", "addmv", "dot"};
  if (std::find_if(std::begin(kOps), std::end(kOps), [&](const char* k) { return op == k; }) ==
      std::end(kOps)) {
    return false;
  }
  *macs = 0;
  if (!fn.needsInputs()) return true;
  const auto in = fn.inputs();
  if (op == "convolution") {
    *macs = ConvolutionMacsFromInputs(in, 0);
  } else if (op == "convolution_backward") {
    const int64_t forward = ConvolutionMacsFromInputs(in, 1);
    const c10::List<bool> mask = in[10].toBoolList();
    *macs = forward * ((mask.get(0) ? 1 : 0) + (mask.get(1) ? 1 : 0));
  } else if (op == "mm" || op == "bmm") {
    *macs = MatrixMacs(Sizes(in[0]), Sizes(in[1]));
  } else if (op == "addmm" || op == "baddbmm") {
    *macs = MatrixMacs(Sizes(in[1]), Sizes(in[2]));
  } else if (op == "mv") {
    const std::vector<int64_t> a = Sizes(in[0]);
    *macs = a[0] * a[1];
  } else if (op == "addmv") {
    const std::vector<int64_t> a = Sizes(in[1]);
    *macs = a[0] * a[1];
  } else if (op == "dot") {
    *macs = Sizes(in[0])[0];
  }
  return true;
}

std::unique_ptr<at::ObserverContext> OnStart(const at::RecordFunction& fn) {
  RecorderState& s = t_state;
  if (!s.active) return nullptr;
  auto frame = std::make_unique<Frame>();
  frame->name = fn.name();
  int64_t macs = 0;
  if (CountedMacs(fn, &macs)) {
    frame->matrix_op = true;
    if (s.counted_depth == 0) frame->macs = macs;
    ++s.counted_depth;
  }
  frame->parent = s.top;
  s.top = frame.get();
  if (s.time_ops) frame->start = Clock::now();
  return frame;
}

void OnEnd(const at::RecordFunction&, at::ObserverContext* context) {
  RecorderState& s = t_state;
  auto* frame = static_cast<Frame*>(context);
  if (frame == nullptr) return;
  double elapsed_ms = 0;
  if (s.time_ops) {
    elapsed_ms = std::chrono::duration<double, std::milli>(Clock::now() - frame->start).count();
  }
  s.top = frame->parent;
  if (frame->parent != nullptr) frame->parent->child_ms += elapsed_ms;
  if (frame->matrix_op) --s.counted_depth;
  if (!s.active) return;
  OpStats& stats = s.stats[frame->name];
  if (stats.name.empty()) stats.name = frame->name;
  ++stats.calls;
  stats.total_ms += elapsed_ms;
  stats.self_ms += elapsed_ms - frame->child_ms;
  stats.macs += frame->macs;
  s.macs += frame->macs;
}

}  // namespace

int64_t ConvolutionMacs(const std::vector<int64_t>& input,
                        const std::vector<int64_t>& weight,
                        const std::vector<int64_t>& stride,
                        const std::vector<int64_t>& padding,
                        const std::vector<int64_t>& dilation,
                        bool transposed,
                        const std::vector<int64_t>& output_padding,
                        int64_t groups) {
  SYMFM6D_CHECK(input.size() >= 3 && weight.size() == input.size(),
                "ConvolutionMacs: input and weight need the same rank >= 3, got ", input.size(),
                " and ", weight.size());
  SYMFM6D_CHECK(groups >= 1, "ConvolutionMacs: groups must be >= 1, got ", groups);
  const size_t spatial = input.size() - 2;
  // Per-dimension parameters may be given once for every dimension.
  const auto at = [&](const std::vector<int64_t>& v, size_t i, int64_t fallback) {
    return v.empty() ? fallback : v.size() == 1 ? v[0] : v.at(i);
  };
  int64_t weight_numel = 1;
  for (const int64_t w : weight) weight_numel *= w;
  int64_t positions = input[0];  // Output positions (input positions when transposed).
  for (size_t i = 0; i < spatial; ++i) {
    const int64_t in = input[2 + i], k = weight[2 + i];
    if (transposed) {
      positions *= in;
      continue;
    }
    const int64_t out =
        (in + 2 * at(padding, i, 0) - at(dilation, i, 1) * (k - 1) - 1) / at(stride, i, 1) + 1;
    SYMFM6D_CHECK(out > 0, "ConvolutionMacs: kernel larger than the padded input");
    positions *= out;
  }
  (void)output_padding;  // Only changes the output size of a transposed convolution, not MACs.
  // Normal: every output position of every output channel sums C_in/groups · Π(kernel) products
  // (= weight numel / C_out): N·Π(out)·numel(weight). Transposed: every input position of every
  // input channel spreads into C_out/groups · Π(kernel) outputs: N·Π(in)·numel(weight).
  return positions * weight_numel;
}

OpRecorder::OpRecorder(bool time_ops) {
  RecorderState& s = t_state;
  SYMFM6D_CHECK(!s.active, "OpRecorder: one is already recording on this thread");
  s = RecorderState();
  s.active = true;
  s.time_ops = time_ops;
  handle_ = at::addThreadLocalCallback(
      at::RecordFunctionCallback(&OnStart, &OnEnd)
          .needsInputs(true)
          .scopes({at::RecordScope::FUNCTION, at::RecordScope::BACKWARD_FUNCTION,
                   at::RecordScope::USER_SCOPE}));
}

OpRecorder::~OpRecorder() {
  at::removeCallback(handle_);
  t_state.active = false;
  t_state.top = nullptr;
}

int64_t OpRecorder::macs() const { return t_state.macs; }

std::vector<OpStats> OpRecorder::Stats() const {
  std::vector<OpStats> out;
  for (const auto& [name, stats] : t_state.stats) out.push_back(stats);
  std::sort(out.begin(), out.end(), [](const OpStats& a, const OpStats& b) {
    return a.self_ms != b.self_ms ? a.self_ms > b.self_ms : a.macs > b.macs;
  });
  return out;
}

void OpRecorder::Reset() {
  t_state.stats.clear();
  t_state.macs = 0;
}

}  // namespace symfm6d::tensor
