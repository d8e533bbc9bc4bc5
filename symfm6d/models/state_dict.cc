#include "symfm6d/models/state_dict.h"

#include "symfm6d/core/check.h"
#include "symfm6d/tensor/tensor.h"

#include <cmath>
#include <fstream>
#include <iterator>
#include <map>
#include <sstream>

namespace symfm6d::models {
namespace {

constexpr uint64_t kFnvOffset = 0xcbf29ce484222325ULL;
constexpr uint64_t kFnvPrime = 0x100000001b3ULL;
constexpr uint64_t kGolden = 0x9E3779B97F4A7C15ULL;
constexpr uint64_t kMix1 = 0xBF58476D1CE4E5B9ULL;
constexpr uint64_t kMix2 = 0x94D049BB133111EBULL;

bool EndsWith(const std::string& s, std::string_view suffix) {
  return s.size() >= suffix.size() &&
         s.compare(s.size() - suffix.size(), suffix.size(), suffix.data(), suffix.size()) == 0;
}

bool StartsWith(const std::string& s, const std::string& prefix) {
  return s.compare(0, prefix.size(), prefix) == 0;
}

uint64_t Mix(uint64_t h, int64_t index) {
  uint64_t z = h + static_cast<uint64_t>(index + 1) * kGolden;
  z = (z ^ (z >> 30)) * kMix1;
  z = (z ^ (z >> 27)) * kMix2;
  return z ^ (z >> 31);
}

enum class Branch { kRunningVar, kRunningMean, kFanIn, kWeight1d, kOther };

Branch RuleBranch(const std::string& name, at::IntArrayRef shape) {
  if (EndsWith(name, "running_var")) return Branch::kRunningVar;
  if (EndsWith(name, "running_mean")) return Branch::kRunningMean;
  if (shape.size() >= 2) return Branch::kFanIn;
  if (shape.size() == 1 && EndsWith(name, "weight")) return Branch::kWeight1d;
  return Branch::kOther;
}

float RuleValue(Branch branch, double u, double fan_in_scale) {
  const double s = 2.0 * u - 1.0;
  double v = 0.0;
  switch (branch) {
    case Branch::kRunningVar:
      v = 0.5 + u;
      break;
    case Branch::kRunningMean:
      v = 0.1 * s;
      break;
    case Branch::kFanIn:
      v = s * fan_in_scale;
      break;
    case Branch::kWeight1d:
      v = 1.0 + 0.1 * s;
      break;
    case Branch::kOther:
      v = 0.1 * s;
      break;
  }
  return static_cast<float>(v);
}

double FanInScale(at::IntArrayRef shape) {
  if (shape.size() < 2 || shape[0] == 0) return 0.0;
  int64_t numel = 1;
  for (const int64_t s : shape) numel *= s;
  const int64_t fan_in = numel / shape[0];
  return std::sqrt(3.0 / static_cast<double>(fan_in));
}

double Fraction(uint64_t z) { return static_cast<double>(z >> 40) / 16777216.0; }

}  // namespace

// ---------------------------------------------------------------------------------------------
// Parity weight rule

uint64_t Fnv1a64(std::string_view bytes) {
  uint64_t h = kFnvOffset;
  for (const char c : bytes) h = (h ^ static_cast<uint8_t>(c)) * kFnvPrime;
  return h;
}

ParityRuleValue ParityRuleAt(const std::string& salt,
                             const std::string& name,
                             at::IntArrayRef shape,
                             int64_t index) {
  ParityRuleValue r;
  r.h = Fnv1a64(salt + name);
  r.z = Mix(r.h, index);
  r.u = Fraction(r.z);
  r.value = RuleValue(RuleBranch(name, shape), r.u, FanInScale(shape));
  return r;
}

torch::Tensor ParityRuleTensor(const std::string& salt,
                               const std::string& name,
                               at::IntArrayRef shape) {
  torch::Tensor out = torch::empty(shape, torch::TensorOptions().dtype(torch::kFloat));
  const uint64_t h = Fnv1a64(salt + name);
  const Branch branch = RuleBranch(name, shape);
  const double scale = FanInScale(shape);
  float* data = out.data_ptr<float>();
  const int64_t numel = out.numel();
  for (int64_t i = 0; i < numel; ++i) data[i] = RuleValue(branch, Fraction(Mix(h, i)), scale);
  return out;
}

int64_t FillParityWeights(torch::nn::Module& module, const std::string& salt) {
  torch::NoGradGuard no_grad;
  int64_t written = 0;
  auto fill = [&](const std::string& name, torch::Tensor& t) {
    if (!t.defined() || !t.is_floating_point()) return;
    t.copy_(ParityRuleTensor(salt, name, t.sizes()));
    ++written;
  };
  for (auto& item : module.named_parameters()) fill(item.key(), item.value());
  for (auto& item : module.named_buffers()) fill(item.key(), item.value());
  return written;
}

// ---------------------------------------------------------------------------------------------
// Tensor dicts and state-dict loading

namespace {

c10::IValue ReadPickle(const std::string& path) {
  std::ifstream file(path, std::ios::binary);
  SYMFM6D_CHECK(file.good(), "cannot open tensor dict file '", path, "'");
  const std::vector<char> bytes((std::istreambuf_iterator<char>(file)),
                                std::istreambuf_iterator<char>());
  c10::IValue value;
  try {
    value = torch::pickle_load(bytes);
  } catch (const std::exception& e) {
    // The message of a LibTorch exception ends with a long backtrace; keep its first line.
    std::string reason = e.what();
    reason = reason.substr(0, reason.find('\n'));
    SYMFM6D_THROW("cannot read '", path, "' as a torch.save'd dict: ", reason,
                  ". (LibTorch reads plain dicts of tensors in torch.save's zip format; it reads "
                  "a collections.OrderedDict, e.g. model.state_dict(), as None: re-save with "
                  "torch.save(dict(state_dict), path).)");
  }
  SYMFM6D_CHECK(value.isGenericDict(), "'", path, "' does not hold a dict (got ", value.tagKind(),
                ")");
  return value;
}

c10::Dict<std::string, torch::Tensor> TensorEntries(const c10::impl::GenericDict& dict) {
  c10::Dict<std::string, torch::Tensor> out;
  for (const auto& entry : dict) {
    if (entry.key().isString() && entry.value().isTensor()) {
      out.insert(entry.key().toStringRef(), entry.value().toTensor());
    }
  }
  return out;
}

}  // namespace

c10::Dict<std::string, torch::Tensor> ReadTensorDict(const std::string& path) {
  return TensorEntries(ReadPickle(path).toGenericDict());
}

c10::Dict<std::string, torch::Tensor> ReadStateDict(const std::string& path) {
  const c10::impl::GenericDict top = ReadPickle(path).toGenericDict();
  for (const char* key : {"state_dict", "model_state"}) {
    const auto it = top.find(c10::IValue(std::string(key)));
    if (it != top.end() && it->value().isGenericDict()) {
      return TensorEntries(it->value().toGenericDict());
    }
  }
  c10::Dict<std::string, torch::Tensor> out = TensorEntries(top);
  if (out.size() == 0) {
    std::ostringstream keys;
    for (const auto& entry : top) {
      keys << (keys.tellp() > 0 ? ", " : "")
           << (entry.key().isString() ? entry.key().toStringRef() : entry.key().tagKind());
    }
    SYMFM6D_THROW("'", path, "' holds no tensor dict (top-level keys: ", keys.str(),
                  "); expected a state dict, or a checkpoint with 'state_dict' or 'model_state'");
  }
  return out;
}

LoadStateDictReport LoadStateDict(torch::nn::Module& module,
                                  const c10::Dict<std::string, torch::Tensor>& state,
                                  const LoadStateDictOptions& options) {
  std::map<std::string, torch::Tensor> targets;
  for (auto& item : module.named_parameters()) targets.emplace(item.key(), item.value());
  for (auto& item : module.named_buffers()) targets.emplace(item.key(), item.value());

  LoadStateDictReport report;
  std::map<std::string, bool> seen;
  std::vector<std::pair<torch::Tensor, torch::Tensor>> copies;
  for (const auto& entry : state) {
    std::string name = entry.key();
    for (bool stripped = true; stripped;) {
      stripped = false;
      for (const auto& prefix : options.strip_prefixes()) {
        if (!prefix.empty() && StartsWith(name, prefix)) {
          name = name.substr(prefix.size());
          stripped = true;
        }
      }
    }
    bool ignored = false;
    for (const auto& prefix : options.ignore_prefixes()) ignored |= StartsWith(name, prefix);
    if (ignored) continue;
    const auto it = targets.find(name);
    if (it == targets.end()) {
      report.unexpected.push_back(entry.key());
      continue;
    }
    const torch::Tensor& source = entry.value();
    if (source.sizes() != it->second.sizes()) {
      report.mismatched.push_back(name + ": module " + tensor::ShapeString(it->second.sizes()) +
                                  " vs source " + tensor::ShapeString(source.sizes()));
      continue;
    }
    seen[name] = true;
    copies.emplace_back(it->second, source);
  }
  for (const auto& [name, t] : targets) {
    // Checkpoints from old torch versions have no num_batches_tracked; it only matters when
    // BatchNorm momentum is None.
    if (!seen.count(name) && !EndsWith(name, "num_batches_tracked")) {
      report.missing.push_back(name);
    }
  }
  const bool fail = !report.unexpected.empty() || !report.mismatched.empty() ||
                    (options.strict() && !report.missing.empty());
  if (fail) {
    std::ostringstream msg;
    msg << "state dict does not match the model:";
    auto list = [&](const char* what, const std::vector<std::string>& names) {
      if (names.empty()) return;
      msg << "\n  " << what << " (" << names.size() << "):";
      for (const auto& n : names) msg << "\n    " << n;
    };
    list("shape mismatches", report.mismatched);
    list("unexpected names", report.unexpected);
    if (options.strict()) list("missing names", report.missing);
    SYMFM6D_THROW(msg.str());
  }
  torch::NoGradGuard no_grad;
  for (auto& [target, source] : copies) {
    target.copy_(source.to(target.device(), target.scalar_type()));
    ++report.loaded;
  }
  return report;
}

// ---------------------------------------------------------------------------------------------
// Torchvision ImageNet ResNet weights

namespace {

constexpr std::pair<const char*, const char*> kTorchvisionPrefixes[] = {
    {"conv1.", "cnn_pre_stages.0."},   {"bn1.", "cnn_pre_stages.1."},
    {"layer1.", "cnn_ds_stages.0."},   {"layer2.", "cnn_ds_stages.1."},
    {"layer3.", "cnn_ds_stages.2.0."}, {"layer4.", "cnn_ds_stages.2.1."},
};

}  // namespace

c10::Dict<std::string, torch::Tensor> TorchvisionResNetToCnnStream(
    const c10::Dict<std::string, torch::Tensor>& torchvision) {
  c10::Dict<std::string, torch::Tensor> out;
  for (const auto& entry : torchvision) {
    const std::string& name = entry.key();
    if (StartsWith(name, "fc.")) continue;
    bool mapped = false;
    for (const auto& [from, to] : kTorchvisionPrefixes) {
      if (StartsWith(name, from)) {
        out.insert(to + name.substr(std::string(from).size()), entry.value());
        mapped = true;
        break;
      }
    }
    SYMFM6D_CHECK(mapped, "not a torchvision ResNet entry: '", name,
                  "' (expected conv1.*, bn1.*, layer1-4.*, fc.*)");
  }
  return out;
}

LoadStateDictReport LoadTorchvisionResNet(
    torch::nn::Module& module, const c10::Dict<std::string, torch::Tensor>& torchvision) {
  LoadStateDictReport report = LoadStateDict(module, TorchvisionResNetToCnnStream(torchvision),
                                             LoadStateDictOptions().strict(false));
  std::vector<std::string> missing;
  for (const auto& name : report.missing) {
    // The ResNet part of the CNN stream: the stem and cnn_ds_stages 0, 1 and 2 (layer1-4).
    if (StartsWith(name, "cnn_pre_stages.") || StartsWith(name, "cnn_ds_stages.0.") ||
        StartsWith(name, "cnn_ds_stages.1.") || StartsWith(name, "cnn_ds_stages.2.")) {
      missing.push_back(name);
    }
  }
  if (!missing.empty()) {
    std::ostringstream msg;
    msg << "torchvision ResNet weights do not cover the CNN stream (wrong depth?); missing ("
        << missing.size() << "):";
    for (const auto& n : missing) msg << "\n    " << n;
    SYMFM6D_THROW(msg.str());
  }
  report.missing.clear();
  return report;
}

LoadStateDictReport LoadTorchvisionResNet(torch::nn::Module& module, const std::string& path) {
  return LoadTorchvisionResNet(module, ReadStateDict(path));
}

}  // namespace symfm6d::models
