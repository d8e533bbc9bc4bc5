// TorchScript export (round trip in C++ and in Python) and the folded inference path.
#include "symfm6d/models/export.h"

#include "symfm6d/core/check.h"
#include "symfm6d/models/config.h"
#include "symfm6d/models/network.h"
#include "symfm6d/models/state_dict.h"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <string>
#include <vector>

#include <sys/wait.h>

namespace symfm6d::models {
namespace {

namespace fs = std::filesystem;

constexpr const char* kPython = SYMFM6D_PYTHON;

ModelOptions TinyOptions() {
  return ModelOptions()
      .n_classes(4)
      .n_keypoints(2)
      .resnet_depth(18)
      .randla_widths({8, 8, 16, 16})
      .head_width(16);
}

/// A tiny model with rule weights (non-trivial BN statistics), in eval mode.
PoseNet TinyModel(const std::string& name) {
  PoseNet net = CreateModel(name, TinyOptions());
  FillParityWeights(*net);
  net->eval();
  return net;
}

ModelOutput Forward(PoseNet& net, const ModelInput& input) {
  torch::NoGradGuard no_grad;
  return net->forward(input);
}

std::vector<std::pair<std::string, std::pair<torch::Tensor, torch::Tensor>>> Pairs(
    const ModelOutput& a, const ModelOutput& b) {
  return {{"seg_logits", {a.seg_logits, b.seg_logits}},
          {"kp_offsets", {a.kp_offsets, b.kp_offsets}},
          {"ctr_offsets", {a.ctr_offsets, b.ctr_offsets}}};
}

/// Expects max|got − ref| ≤ tolerance · max(1, max|ref|) for every output.
void ExpectClose(const ModelOutput& got,
                 const ModelOutput& ref,
                 double tolerance,
                 const char* what) {
  for (const auto& [key, pair] : Pairs(got, ref)) {
    ASSERT_TRUE(pair.first.defined()) << what << " " << key;
    ASSERT_EQ(pair.first.sizes(), pair.second.sizes()) << what << " " << key;
    const double diff = (pair.first - pair.second).abs().max().item<double>();
    const double scale = std::max(1.0, pair.second.abs().max().item<double>());
    std::cout << "[ " << what << " ] " << key << ": max|diff| = " << diff
              << ", max|ref| = " << pair.second.abs().max().item<double>() << std::endl;
    EXPECT_LE(diff, tolerance * scale) << what << " " << key;
  }
}

int RunCommand(const std::string& command, std::string* output) {
  FILE* pipe = popen((command + " 2>&1").c_str(), "r");
  if (pipe == nullptr) return -1;
  char buffer[4096];
  size_t n = 0;
  while ((n = fread(buffer, 1, sizeof(buffer), pipe)) > 0) output->append(buffer, n);
  const int status = pclose(pipe);
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

void WriteTensorDict(const c10::Dict<std::string, torch::Tensor>& dict, const fs::path& path) {
  const std::vector<char> bytes = torch::pickle_save(c10::IValue(dict));
  std::ofstream file(path, std::ios::binary);
  file.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
}

// ---------------------------------------------------------------------------------------------
// TorchScript export

TEST(Export, KeysFollowModelInputOrder) {
  const std::vector<std::string> keys = ModelInput::Keys();
  ASSERT_EQ(keys.size(), 2u + 5u * kNumLayers + 3u * kNumUpFusions + 2u);
  EXPECT_EQ(keys.front(), "rgb");
  EXPECT_EQ(keys[1], "cld_rgb_nrm");
  EXPECT_EQ(keys.back(), "choose");
  const ModelInput input = RandomModelInput(1, 1, 16, 16, 256, 16, 9);
  std::vector<std::string> dict_keys;
  for (const auto& item : input.ToDict()) dict_keys.push_back(item.key());
  EXPECT_EQ(dict_keys, keys);
  EXPECT_EQ(FlatInputs(input).size(), keys.size());
}

TEST(Export, TracedModuleSharesTheParameterTensors) {
  PoseNet net = TinyModel("symfm6d");
  const torch::jit::Module traced = TraceModel(net, RandomModelInput(1, 2, 16, 16, 256));
  int64_t shared = 0, params = 0;
  const auto sources = net->named_parameters();  // find() points into this dictionary.
  for (const auto& item : traced.named_parameters()) {
    ++params;
    const torch::Tensor* source = sources.find(item.name);
    ASSERT_NE(source, nullptr) << item.name;
    EXPECT_TRUE(source->is_same(item.value)) << item.name;
    shared += source->is_same(item.value) ? 1 : 0;
  }
  EXPECT_EQ(params, shared);
  EXPECT_GT(params, 100);
  // Every C++ buffer (running statistics) is there too.
  EXPECT_EQ(static_cast<int64_t>(traced.named_buffers().size()),
            static_cast<int64_t>(net->named_buffers().size()));
}

class ExportRoundTrip : public ::testing::TestWithParam<std::string> {};

TEST_P(ExportRoundTrip, LoadedModuleGivesTheSameOutputsInCpp) {
  const bool ffb6d = GetParam() == "ffb6d";
  PoseNet net = TinyModel(GetParam());
  torch::manual_seed(3);
  const ModelInput example = RandomModelInput(1, ffb6d ? 1 : 2, 16, 24, 256, 16, 9, ffb6d);
  const fs::path path = fs::path(testing::TempDir()) / ("symfm6d_export_" + GetParam() + ".pt");
  SaveTracedModel(TraceModel(net, example), path.string(), R"({"model": "tiny"})");

  torch::jit::ExtraFilesMap extra = {{"input_keys.txt", ""}, {"meta.json", ""}};
  torch::jit::Module loaded = torch::jit::load(path.string(), c10::nullopt, extra);
  EXPECT_EQ(extra["meta.json"], R"({"model": "tiny"})");
  EXPECT_EQ(extra["input_keys.txt"].substr(0, 16), "rgb\ncld_rgb_nrm\n");
  std::vector<std::string> keys;
  for (const auto& k : loaded.attr("input_keys").toListRef()) keys.push_back(k.toStringRef());
  EXPECT_EQ(keys, ModelInput::Keys());

  // Fresh inputs of the traced sizes, not the example: the graph is not specialised to values.
  torch::manual_seed(4);
  const ModelInput input = RandomModelInput(1, ffb6d ? 1 : 2, 16, 24, 256, 16, 9, ffb6d);
  const ModelOutput expected = Forward(net, input);
  torch::NoGradGuard no_grad;
  const ModelOutput got = OutputFromIValue(loaded.forward(FlatInputs(input)));
  ExpectClose(got, expected, 1e-6, "jit C++");
}

INSTANTIATE_TEST_SUITE_P(Models,
                         ExportRoundTrip,
                         ::testing::Values("symfm6d", "ffb6d"),
                         [](const auto& info) { return info.param; });

TEST(Export, FoldedModelExportsToo) {
  PoseNet net = TinyModel("symfm6d");
  PoseNet folded = FoldedForInference(net);
  torch::manual_seed(5);
  const ModelInput input = RandomModelInput(1, 2, 16, 16, 256);
  const fs::path path = fs::path(testing::TempDir()) / "symfm6d_export_folded.pt";
  SaveTracedModel(TraceModel(folded, input), path.string());
  torch::jit::Module loaded = torch::jit::load(path.string());
  torch::NoGradGuard no_grad;
  ExpectClose(OutputFromIValue(loaded.forward(FlatInputs(input))), Forward(folded, input), 1e-6,
              "jit folded");
  // Folded: no running statistics left, every conv has its bias.
  EXPECT_EQ(loaded.named_buffers().size(), 0u);
  EXPECT_EQ(loaded.named_parameters().size(), folded->named_parameters().size());
}

TEST(Export, SavingToAnUnwritablePathNamesIt) {
  PoseNet net = TinyModel("ffb6d");
  const torch::jit::Module traced = TraceModel(net, RandomModelInput(1, 1, 16, 16, 256));
  try {
    SaveTracedModel(traced, "/nonexistent/dir/model.pt");
    ADD_FAILURE() << "no throw";
  } catch (const core::Error& e) {
    EXPECT_NE(std::string(e.what()).find("/nonexistent/dir/model.pt"), std::string::npos)
        << e.what();
  }
}

/// The Python side: torch.jit.load, run on the saved inputs with the saved key order, save the
/// outputs. Not skipped when Python or torch is missing: that is a failure.
TEST(Export, LoadedModuleGivesTheSameOutputsInPython) {
  std::string probe;
  const int probe_rc =
      RunCommand(std::string(kPython) + " -c 'import torch; print(torch.__version__)'", &probe);
  ASSERT_EQ(probe_rc, 0) << kPython << " cannot import torch (" << probe
                         << "): run scripts/install_deps.sh; this "
                            "test checks that the exported file loads in Python";

  const fs::path dir = fs::path(testing::TempDir()) / "symfm6d_export_python";
  fs::remove_all(dir);
  fs::create_directories(dir);
  PoseNet net = TinyModel("symfm6d");
  torch::manual_seed(6);
  const ModelInput input = RandomModelInput(1, 2, 16, 24, 256);
  SaveTracedModel(TraceModel(net, input), (dir / "model.pt").string());
  WriteTensorDict(input.ToDict(), dir / "inputs.pt");
  {
    std::ofstream script(dir / "check.py");
    script << "import sys, torch\n"
              "m = torch.jit.load(sys.argv[1])\n"
              "# PyTorch >= 2.6 loads weights only by default; LibTorch's dicts carry type tags.\n"
              "ser = torch.serialization\n"
              "if hasattr(ser, 'safe_globals'):\n"
              "    import torch.jit._pickle\n"
              "    with ser.safe_globals([torch.jit._pickle.restore_type_tag]):\n"
              "        inputs = torch.load(sys.argv[2])\n"
              "else:\n"
              "    inputs = torch.load(sys.argv[2])\n"
              "assert list(inputs.keys()) == list(m.input_keys), 'key order differs'\n"
              "with torch.no_grad():\n"
              "    out = m(*[inputs[k] for k in m.input_keys])\n"
              "torch.save(dict(zip(m.output_keys, out)), sys.argv[3])\n"
              "print('python ok', torch.__version__)\n";
  }
  std::string output;
  const int rc = RunCommand(std::string(kPython) + " " + (dir / "check.py").string() + " " +
                                (dir / "model.pt").string() + " " + (dir / "inputs.pt").string() +
                                " " + (dir / "outputs.pt").string(),
                            &output);
  ASSERT_EQ(rc, 0) << output;
  EXPECT_NE(output.find("python ok"), std::string::npos) << output;

  const auto outputs = ReadTensorDict((dir / "outputs.pt").string());
  ASSERT_EQ(outputs.size(), 3u);
  ModelOutput got;
  got.seg_logits = outputs.at("seg_logits");
  got.kp_offsets = outputs.at("kp_offsets");
  got.ctr_offsets = outputs.at("ctr_offsets");
  ExpectClose(got, Forward(net, input), 1e-6, "jit Python");
}

// ---------------------------------------------------------------------------------------------
// Folded inference path

TEST(FoldedForInference, RemovesEveryBatchNormAndKeepsTheSource) {
  PoseNet net = TinyModel("symfm6d");
  const int64_t source_params = static_cast<int64_t>(net->named_parameters().size());
  PoseNet folded = FoldedForInference(net);
  int64_t batch_norms = 0;
  for (const auto& m : folded->modules()) {
    batch_norms += (m->as<torch::nn::BatchNorm1dImpl>() != nullptr ||
                    m->as<torch::nn::BatchNorm2dImpl>() != nullptr)
                       ? 1
                       : 0;
  }
  EXPECT_EQ(batch_norms, 0);
  EXPECT_TRUE(folded->named_buffers().is_empty());
  EXPECT_NE(folded->named_parameters().find("cnn_pre_stages.0.bias"), nullptr);
  EXPECT_NE(folded->named_parameters().find("cnn_ds_stages.0.0.conv1.bias"), nullptr);
  EXPECT_NE(folded->named_parameters().find("rgbd_seg_layer.0.conv.bias"), nullptr);
  EXPECT_FALSE(folded->is_training());
  // The source is untouched.
  EXPECT_EQ(static_cast<int64_t>(net->named_parameters().size()), source_params);
  EXPECT_EQ(net->named_parameters().find("cnn_pre_stages.0.bias"), nullptr);
}

TEST(FoldedForInference, MatchesThePlainEvalPath) {
  for (const std::string name : {"symfm6d", "ffb6d"}) {
    PoseNet net = TinyModel(name);
    torch::manual_seed(7);
    const ModelInput input = RandomModelInput(1, name == "ffb6d" ? 1 : 3, 16, 24, 256);
    const ModelOutput plain = Forward(net, input);
    for (const auto format : {torch::MemoryFormat::Contiguous, torch::MemoryFormat::ChannelsLast}) {
      for (const bool fold : {true, false}) {
        PoseNet fast = FoldedForInference(
            net, InferenceOptions().fold_batch_norm(fold).cnn_memory_format(format));
        const ModelOutput out = Forward(fast, input);
        for (const auto& [key, pair] : Pairs(out, plain)) {
          const double diff = (pair.first - pair.second).abs().max().item<double>();
          const double ref = pair.second.abs().max().item<double>();
          EXPECT_LT(diff, 1e-4 * ref)
              << name << " " << key << " fold=" << fold
              << " channels_last=" << (format == torch::MemoryFormat::ChannelsLast);
        }
      }
    }
  }
}

TEST(FoldedForInference, FuseBatchNormNeedsEvalModeAndIsIdempotent) {
  PoseNet net = CreateModel("ffb6d", TinyOptions());
  net->train();
  try {
    net->FuseBatchNorm();
    ADD_FAILURE() << "no throw in training mode";
  } catch (const core::Error& e) {
    EXPECT_NE(std::string(e.what()).find("eval"), std::string::npos) << e.what();
  }
  FillParityWeights(*net);
  net->eval();
  net->FuseBatchNorm();
  const int64_t params = CountUniqueParameters(*net);
  net->FuseBatchNorm();
  EXPECT_EQ(CountUniqueParameters(*net), params);
}

TEST(FoldedForInference, ChannelsLastKeepsTheParameterObjects) {
  PoseNet net = TinyModel("ffb6d");
  const torch::Tensor weight = *net->named_parameters().find("cnn_ds_stages.0.0.conv1.weight");
  net->set_cnn_memory_format(torch::MemoryFormat::ChannelsLast);
  const torch::Tensor after = *net->named_parameters().find("cnn_ds_stages.0.0.conv1.weight");
  EXPECT_TRUE(weight.is_same(after));
  EXPECT_TRUE(after.is_contiguous(torch::MemoryFormat::ChannelsLast));
  EXPECT_EQ(net->cnn_memory_format(), torch::MemoryFormat::ChannelsLast);
  EXPECT_THROW(net->set_cnn_memory_format(torch::MemoryFormat::ChannelsLast3d), core::Error);
}

TEST(CpuBufferCache, ReusesBuffersWithIdenticalOutputs) {
  PoseNet net = FoldedForInference(TinyModel("symfm6d"));
  torch::manual_seed(9);
  const ModelInput input = RandomModelInput(1, 2, 64, 64, 1024);
  const ModelOutput reference = Forward(net, input);
  SetCpuBufferCache(true);
  const CpuBufferCacheStats before = GetCpuBufferCacheStats();
  Forward(net, input);
  const ModelOutput cached = Forward(net, input);
  const CpuBufferCacheStats after = GetCpuBufferCacheStats();
  SetCpuBufferCache(false);
  EXPECT_GT(after.hits, before.hits);
  EXPECT_GT(after.cached_bytes, 0u);
  for (const auto& [key, pair] : Pairs(cached, reference)) {
    EXPECT_TRUE(pair.first.equal(pair.second)) << key;
  }
  TrimCpuBufferCache();
  EXPECT_EQ(GetCpuBufferCacheStats().cached_bytes, 0u);
  // Disabled: a forward pass still works and parks nothing.
  const ModelOutput plain = Forward(net, input);
  EXPECT_TRUE(plain.seg_logits.equal(reference.seg_logits));
  EXPECT_EQ(GetCpuBufferCacheStats().cached_bytes, 0u);
}

// ---------------------------------------------------------------------------------------------
// Folded path on the parity fixtures (same layout and lookup as parity_test.cc)

fs::path ParityDir() {
  const char* env = std::getenv("SYMFM6D_PARITY_DIR");
  if (env != nullptr && *env != '\0') return fs::path(env);
  return fs::path(SYMFM6D_SOURCE_DIR) / ".." / "shared" / "reference" / "parity";
}

class FoldedParity : public ::testing::TestWithParam<std::string> {};

TEST_P(FoldedParity, FoldedOutputsMatchTheReference) {
  const fs::path dir = ParityDir() / GetParam();
  ASSERT_TRUE(fs::exists(dir / "meta.json")) << "parity fixture missing: " << dir.string();
  std::ifstream meta_file(dir / "meta.json");
  const nlohmann::json meta = nlohmann::json::parse(meta_file);
  const bool ffb6d = meta.at("model_class").get<std::string>() == "FFB6D";
  PoseNet net = CreateModel(ffb6d ? "ffb6d" : "symfm6d",
                            ModelOptions()
                                .n_classes(meta.at("n_classes").get<int64_t>())
                                .n_keypoints(meta.at("n_keypoints").get<int64_t>())
                                .resnet_depth(34));
  FillParityWeights(*net, meta.at("salt").get<std::string>());
  net->eval();
  PoseNet folded = FoldedForInference(net);
  const auto inputs = ReadTensorDict((dir / "inputs.pt").string());
  const auto expected = ReadTensorDict((dir / "outputs.pt").string());
  const ModelOutput out = Forward(folded, ModelInput::FromDict(inputs));
  const std::vector<std::pair<std::string, torch::Tensor>> pairs = {
      {"pred_rgbd_segs", out.seg_logits},
      {"pred_kp_ofs", out.kp_offsets},
      {"pred_ctr_ofs", out.ctr_offsets},
  };
  for (const auto& [key, got] : pairs) {
    ASSERT_TRUE(expected.contains(key)) << key;
    const torch::Tensor ref = expected.at(key);
    ASSERT_EQ(got.sizes(), ref.sizes()) << key;
    const double relative = (got - ref).abs().max().item<double>() / ref.abs().max().item<double>();
    std::cout << "[ folded parity ] " << GetParam() << " " << key << ": relative = " << relative
              << std::endl;
    EXPECT_LT(relative, 1e-4) << key;
  }
}

INSTANTIATE_TEST_SUITE_P(Fixtures,
                         FoldedParity,
                         ::testing::Values("ffb6d_1view", "symfm6d_3view"),
                         [](const auto& info) { return info.param; });

// ---------------------------------------------------------------------------------------------
// Torchvision ImageNet ResNet weights

/// Inverse of the documented mapping, to build a torchvision-style dict from a model.
std::string TorchvisionName(const std::string& name) {
  const std::vector<std::pair<std::string, std::string>> prefixes = {
      {"cnn_pre_stages.0.", "conv1."},   {"cnn_pre_stages.1.", "bn1."},
      {"cnn_ds_stages.0.", "layer1."},   {"cnn_ds_stages.1.", "layer2."},
      {"cnn_ds_stages.2.0.", "layer3."}, {"cnn_ds_stages.2.1.", "layer4."}};
  for (const auto& [from, to] : prefixes) {
    if (name.rfind(from, 0) == 0) return to + name.substr(from.size());
  }
  return "";
}

/// A torchvision-layout ResNet dict (random values, with fc.*) for a model of `depth`.
c10::Dict<std::string, torch::Tensor> FakeTorchvisionResNet(int64_t depth) {
  PoseNet source = CreateModel("ffb6d", TinyOptions().resnet_depth(depth));
  c10::Dict<std::string, torch::Tensor> dict;
  auto add = [&](const std::string& name, const torch::Tensor& t) {
    const std::string tv = TorchvisionName(name);
    if (tv.empty()) return;
    dict.insert(tv, t.is_floating_point() ? torch::rand_like(t) + 0.5 : t.clone());
  };
  for (const auto& item : source->named_parameters()) add(item.key(), item.value());
  for (const auto& item : source->named_buffers()) add(item.key(), item.value());
  dict.insert("fc.weight", torch::randn({1000, 512}));
  dict.insert("fc.bias", torch::randn({1000}));
  return dict;
}

TEST(TorchvisionResNet, LoadsIntoTheCnnStreamByName) {
  torch::manual_seed(8);
  const auto torchvision = FakeTorchvisionResNet(18);
  EXPECT_TRUE(torchvision.contains("layer4.1.bn2.running_var"));
  EXPECT_TRUE(torchvision.contains("layer2.0.downsample.0.weight"));
  const fs::path path = fs::path(testing::TempDir()) / "symfm6d_resnet18_tv.pt";
  WriteTensorDict(torchvision, path);

  PoseNet net = CreateModel("symfm6d", TinyOptions());
  const torch::Tensor head_before =
      net->named_parameters().find("rgbd_seg_layer.0.conv.weight")->clone();
  const LoadStateDictReport report = LoadTorchvisionResNet(*net, path.string());
  EXPECT_EQ(report.loaded, static_cast<int64_t>(torchvision.size()) - 2);  // fc.* dropped
  const auto params = net->named_parameters();
  const auto buffers = net->named_buffers();
  EXPECT_TRUE(params.find("cnn_pre_stages.0.weight")->equal(torchvision.at("conv1.weight")));
  EXPECT_TRUE(params.find("cnn_ds_stages.2.1.1.conv2.weight")
                  ->equal(torchvision.at("layer4.1.conv2.weight")));
  EXPECT_TRUE(params.find("cnn_ds_stages.1.0.downsample.1.bias")
                  ->equal(torchvision.at("layer2.0.downsample.1.bias")));
  EXPECT_TRUE(buffers.find("cnn_ds_stages.2.0.0.bn1.running_mean")
                  ->equal(torchvision.at("layer3.0.bn1.running_mean")));
  // The rest of the network is untouched.
  EXPECT_TRUE(params.find("rgbd_seg_layer.0.conv.weight")->equal(head_before));
}

TEST(TorchvisionResNet, WrongDepthAndForeignNamesThrow) {
  const auto resnet18 = FakeTorchvisionResNet(18);
  PoseNet net34 = CreateModel("symfm6d", TinyOptions().resnet_depth(34));
  try {
    LoadTorchvisionResNet(*net34, resnet18);
    ADD_FAILURE() << "no throw";
  } catch (const core::Error& e) {
    EXPECT_NE(std::string(e.what()).find("cnn_ds_stages.0.2.conv1.weight"), std::string::npos)
        << e.what();
  }
  c10::Dict<std::string, torch::Tensor> foreign;
  foreign.insert("features.0.weight", torch::zeros({1}));
  try {
    TorchvisionResNetToCnnStream(foreign);
    ADD_FAILURE() << "no throw";
  } catch (const core::Error& e) {
    EXPECT_NE(std::string(e.what()).find("features.0.weight"), std::string::npos) << e.what();
  }
}

// ---------------------------------------------------------------------------------------------
// Model configuration files

TEST(ModelConfig, ShippedConfigsLoad) {
  const fs::path dir = fs::path(SYMFM6D_SOURCE_DIR) / "configs" / "model";
  const ModelConfig paper = LoadModelConfig((dir / "paper.yaml").string());
  EXPECT_EQ(paper.model, "symfm6d");
  EXPECT_EQ(paper.options.resnet_depth(), 34);
  EXPECT_EQ(paper.options.randla_widths(), (std::vector<int64_t>{32, 64, 128, 256}));
  EXPECT_EQ(paper.options.head_width(), 128);
  EXPECT_EQ(CountUniqueParameters(*CreateModel(paper.model, paper.options)), 33852972);
  const ModelConfig small = LoadModelConfig((dir / "cpu_small.yaml").string());
  EXPECT_EQ(small.options.resnet_depth(), 18);
  EXPECT_EQ(small.options.randla_widths(), (std::vector<int64_t>{16, 32, 64, 128}));
  EXPECT_EQ(small.options.head_width(), 64);
  EXPECT_DOUBLE_EQ(small.options.psp_dropout(), 0.3);
}

TEST(ModelConfig, ErrorsNameTheKey) {
  auto expect_error = [](const std::string& yaml, const std::vector<std::string>& parts) {
    try {
      ParseModelConfig(yaml, "test.yaml");
      ADD_FAILURE() << "no throw for " << yaml;
    } catch (const core::Error& e) {
      for (const auto& part : parts) {
        EXPECT_NE(std::string(e.what()).find(part), std::string::npos) << e.what();
      }
    }
  };
  expect_error("n_clases: 22\n", {"test.yaml", "unknown key 'n_clases'", "'n_classes'"});
  expect_error("resnet-depth: 18\n", {"'resnet-depth'", "'resnet_depth'"});
  expect_error("knn: many\n", {"'knn'", "wrong type"});
  expect_error("resnet_depth: 50\n", {"resnet_depth"});
  expect_error("model: posecnn\n", {"unknown model 'posecnn'"});
  expect_error("[1, 2]\n", {"mapping"});
  EXPECT_THROW(LoadModelConfig("/nonexistent/model.yaml"), core::Error);
  const ModelConfig ffb6d = ParseModelConfig("model: ffb6d\nn_classes: 5\n");
  EXPECT_EQ(ffb6d.model, "ffb6d");
  EXPECT_FALSE(ffb6d.options.multi_view());
  EXPECT_EQ(ffb6d.options.n_classes(), 5);
}

}  // namespace
}  // namespace symfm6d::models
