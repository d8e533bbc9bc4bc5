#include "symfm6d/models/export.h"

#include "symfm6d/core/check.h"

#include <torch/csrc/jit/frontend/tracer.h>

#include <cctype>
#include <memory>
#include <unordered_map>
#include <utility>

namespace symfm6d::models {
namespace {

namespace jit = torch::jit;

std::string JoinLines(const std::vector<std::string>& lines) {
  std::string text;
  for (const auto& line : lines) text += line + "\n";
  return text;
}

/// "symfm6d::models::ConvBnActImpl" → "ConvBnActImpl".
std::string TypeStem(const std::string& name) {
  std::string stem = name.substr(name.rfind(':') == std::string::npos ? 0 : name.rfind(':') + 1);
  for (char& c : stem) {
    if (!std::isalnum(static_cast<unsigned char>(c))) c = '_';
  }
  return stem.empty() ? std::string("Module") : stem;
}

/// Builds the jit mirror of `module`: same tensors, same child names. A C++ module registered
/// under several names (the PSPNet `final` conv) becomes one shared jit module.
class Mirror {
 public:
  Mirror() : cu_(std::make_shared<jit::CompilationUnit>()) {}

  jit::Module Build(const torch::nn::Module& module) {
    const auto found = memo_.find(&module);
    if (found != memo_.end()) return found->second;
    jit::Module mirror(c10::QualifiedName("__torch__.symfm6d." + TypeStem(module.name()) + "_" +
                                          std::to_string(counter_++)),
                       cu_);
    for (const auto& item : module.named_parameters(/*recurse=*/false)) {
      mirror.register_parameter(item.key(), item.value(), /*is_buffer=*/false);
    }
    for (const auto& item : module.named_buffers(/*recurse=*/false)) {
      mirror.register_buffer(item.key(), item.value());
    }
    for (const auto& item : module.named_children()) {
      mirror.register_module(item.key(), Build(*item.value()));
    }
    memo_.emplace(&module, mirror);
    return mirror;
  }

 private:
  std::shared_ptr<jit::CompilationUnit> cu_;
  std::unordered_map<const torch::nn::Module*, jit::Module> memo_;
  int counter_ = 0;
};

}  // namespace

std::vector<std::string> ExportOutputKeys() { return {"seg_logits", "kp_offsets", "ctr_offsets"}; }

std::vector<c10::IValue> FlatInputs(const ModelInput& input) {
  const c10::Dict<std::string, torch::Tensor> dict = input.ToDict();
  std::vector<c10::IValue> flat;
  for (const auto& key : ModelInput::Keys()) {
    SYMFM6D_CHECK(dict.contains(key), "model input '", key, "' is not set");
    flat.emplace_back(dict.at(key));
  }
  return flat;
}

ModelOutput OutputFromIValue(const c10::IValue& value) {
  SYMFM6D_CHECK(value.isTuple(), "exported model output: expected a tuple, got ", value.tagKind());
  const auto& elements = value.toTupleRef().elements();
  SYMFM6D_CHECK(elements.size() == 3, "exported model output: expected 3 tensors, got ",
                elements.size());
  for (const auto& e : elements) {
    SYMFM6D_CHECK(e.isTensor(), "exported model output: expected tensors, got ", e.tagKind());
  }
  ModelOutput out;
  out.seg_logits = elements[0].toTensor();
  out.kp_offsets = elements[1].toTensor();
  out.ctr_offsets = elements[2].toTensor();
  return out;
}

jit::Module TraceModel(PoseNet& net, const ModelInput& example) {
  net->eval();
  Mirror mirror;
  jit::Module module = mirror.Build(*net);
  const std::vector<std::string> keys = ModelInput::Keys();
  std::vector<c10::IValue> inputs = FlatInputs(example);

  torch::NoGradGuard no_grad;
  auto traced_fn = [&](jit::Stack stack) -> jit::Stack {
    SYMFM6D_CHECK(stack.size() == keys.size(), "TraceModel: ", stack.size(), " inputs, expected ",
                  keys.size());
    c10::Dict<std::string, torch::Tensor> dict;
    for (size_t i = 0; i < keys.size(); ++i) dict.insert(keys[i], stack[i].toTensor());
    const ModelOutput out = net->forward(ModelInput::FromDict(dict));
    return {c10::ivalue::Tuple::create({out.seg_logits, out.kp_offsets, out.ctr_offsets})};
  };
  auto traced = jit::tracer::trace(
      std::move(inputs), traced_fn, [](const torch::autograd::Variable&) { return std::string(); },
      /*strict=*/true, /*force_outplace=*/false, &module, keys);
  const std::shared_ptr<jit::Graph> graph = traced.first->graph;
  const c10::QualifiedName method_name(*module.type()->name(), "forward");
  jit::Function* fn = module._ivalue()->compilation_unit()->create_function(method_name, graph);
  module.type()->addMethod(fn);

  module.register_attribute("input_keys", c10::ListType::ofStrings(), c10::List<std::string>(keys));
  module.register_attribute("output_keys", c10::ListType::ofStrings(),
                            c10::List<std::string>(ExportOutputKeys()));
  return module;
}

void SaveTracedModel(const jit::Module& module,
                     const std::string& path,
                     const std::string& metadata_json) {
  jit::ExtraFilesMap extra = {{"input_keys.txt", JoinLines(ModelInput::Keys())},
                              {"output_keys.txt", JoinLines(ExportOutputKeys())}};
  if (!metadata_json.empty()) extra["meta.json"] = metadata_json;
  try {
    module.save(path, extra);
  } catch (const c10::Error& e) {
    SYMFM6D_THROW("cannot save TorchScript module to '", path, "': ", e.what_without_backtrace());
  }
}

}  // namespace symfm6d::models
