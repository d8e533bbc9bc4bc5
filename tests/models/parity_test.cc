// Parity with the reference Python networks (shared/reference/parity): same state-dict names and
// shapes, and the same outputs for rule-generated weights on the reference's own inputs.
//
// The fixture directory is $SYMFM6D_PARITY_DIR, or by default
// ${SYMFM6D_SOURCE_DIR}/../shared/reference/parity. A missing fixture is a failure.
#include "symfm6d/models/network.h"
#include "symfm6d/models/state_dict.h"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

namespace symfm6d::models {
namespace {

namespace fs = std::filesystem;

fs::path ParityDir() {
  const char* env = std::getenv("SYMFM6D_PARITY_DIR");
  if (env != nullptr && *env != '\0') return fs::path(env);
  return fs::path(SYMFM6D_SOURCE_DIR) / ".." / "shared" / "reference" / "parity";
}

struct StateDictEntry {
  std::string name;
  std::string dtype;
  std::vector<int64_t> shape;
  std::string status;
  double first_value = 0.0;
};

std::vector<StateDictEntry> ReadStateDictTxt(const fs::path& path) {
  std::ifstream file(path);
  std::vector<StateDictEntry> entries;
  std::string line;
  while (std::getline(file, line)) {
    if (line.empty() || line[0] == '#') continue;
    std::vector<std::string> fields;
    std::stringstream ss(line);
    std::string field;
    while (std::getline(ss, field, '\t')) fields.push_back(field);
    if (fields.size() < 6) continue;
    StateDictEntry e;
    e.name = fields[0];
    e.dtype = fields[1];
    if (fields[2] != "scalar") {
      std::stringstream dims(fields[2]);
      std::string dim;
      while (std::getline(dims, dim, 'x')) e.shape.push_back(std::stoll(dim));
    }
    e.status = fields[3];
    e.first_value = std::stod(fields[5]);
    entries.push_back(e);
  }
  return entries;
}

bool IsUnusedReferenceEntry(const std::string& name) {
  return name.rfind("ds_compress_r2p_layers.", 0) == 0 ||
         name.rfind("up_compress_r2p_layers.", 0) == 0;
}

bool IsParameterName(const std::string& name) {
  const auto ends = [&](const std::string& s) {
    return name.size() >= s.size() && name.compare(name.size() - s.size(), s.size(), s) == 0;
  };
  return !ends("running_mean") && !ends("running_var") && !ends("num_batches_tracked");
}

struct Fixture {
  fs::path dir;
  nlohmann::json meta;
  PoseNet net{nullptr};
};

/// Loads meta.json and builds the model of the fixture's configuration. Fails (not skips) when
/// the folder is missing.
::testing::AssertionResult LoadFixture(const std::string& name, Fixture* fixture) {
  fixture->dir = ParityDir() / name;
  const fs::path meta_path = fixture->dir / "meta.json";
  if (!fs::exists(meta_path)) {
    return ::testing::AssertionFailure()
           << "parity fixture missing: " << fixture->dir.string()
           << " (set SYMFM6D_PARITY_DIR to the folder holding ffb6d_1view/ and symfm6d_3view/)";
  }
  std::ifstream file(meta_path);
  fixture->meta = nlohmann::json::parse(file);
  const auto& m = fixture->meta;
  const bool ffb6d = m.at("model_class").get<std::string>() == "FFB6D";
  const ModelOptions options = ModelOptions()
                                   .n_classes(m.at("n_classes").get<int64_t>())
                                   .n_keypoints(m.at("n_keypoints").get<int64_t>())
                                   .resnet_depth(34);
  fixture->net = CreateModel(ffb6d ? "ffb6d" : "symfm6d", options);
  return ::testing::AssertionSuccess();
}

TEST(ParityFixture, MissingFolderIsAFailureNamingThePath) {
  const char* old = std::getenv("SYMFM6D_PARITY_DIR");
  const std::string saved = old != nullptr ? old : "";
  setenv("SYMFM6D_PARITY_DIR", "/nonexistent/parity", 1);
  Fixture fx;
  const ::testing::AssertionResult result = LoadFixture("ffb6d_1view", &fx);
  if (old != nullptr) {
    setenv("SYMFM6D_PARITY_DIR", saved.c_str(), 1);
  } else {
    unsetenv("SYMFM6D_PARITY_DIR");
  }
  EXPECT_FALSE(result);
  EXPECT_NE(std::string(result.message()).find("/nonexistent/parity/ffb6d_1view"),
            std::string::npos)
      << result.message();
}

class Parity : public ::testing::TestWithParam<std::string> {};

TEST_P(Parity, StateDictNamesShapesAndRuleValuesMatchTheReference) {
  Fixture fx;
  ASSERT_TRUE(LoadFixture(GetParam(), &fx));
  const auto reference = ReadStateDictTxt(fx.dir / "state_dict.txt");
  ASSERT_EQ(static_cast<int64_t>(reference.size()),
            fx.meta.at("state_dict").at("entries").get<int64_t>());

  std::vector<std::string> ref_params, ref_buffers;
  std::map<std::string, const StateDictEntry*> by_name;
  for (const auto& e : reference) {
    if (IsUnusedReferenceEntry(e.name)) continue;
    (IsParameterName(e.name) ? ref_params : ref_buffers).push_back(e.name);
    by_name[e.name] = &e;
  }
  std::vector<std::string> params, buffers;
  for (const auto& item : fx.net->named_parameters()) params.push_back(item.key());
  for (const auto& item : fx.net->named_buffers()) buffers.push_back(item.key());
  // Same names in the same order (parameters and buffers separately).
  EXPECT_EQ(params, ref_params);
  EXPECT_EQ(buffers, ref_buffers);

  EXPECT_EQ(FillParityWeights(*fx.net, fx.meta.at("salt").get<std::string>()),
            static_cast<int64_t>(std::count_if(by_name.begin(), by_name.end(), [](const auto& kv) {
              return kv.second->dtype == "float32";
            })));
  auto check = [&](const std::string& name, const torch::Tensor& t) {
    const auto it = by_name.find(name);
    ASSERT_NE(it, by_name.end()) << name;
    const StateDictEntry& e = *it->second;
    EXPECT_EQ(t.sizes().vec(), e.shape) << name;
    EXPECT_EQ(t.scalar_type(), e.dtype == "float32" ? torch::kFloat : torch::kLong) << name;
    // 'filled, then overwritten by X' entries show their own first value, but hold X's.
    if (e.dtype == "float32" && e.status.rfind("filled, then overwritten", 0) != 0) {
      const double v = t.flatten()[0].item<double>();
      EXPECT_NEAR(v, e.first_value, 1e-6 * std::max(1.0, std::abs(e.first_value))) << name;
    }
  };
  for (const auto& item : fx.net->named_parameters()) check(item.key(), item.value());
  for (const auto& item : fx.net->named_buffers()) check(item.key(), item.value());
}

TEST_P(Parity, OutputsMatchTheReference) {
  Fixture fx;
  ASSERT_TRUE(LoadFixture(GetParam(), &fx));
  FillParityWeights(*fx.net, fx.meta.at("salt").get<std::string>());
  fx.net->eval();
  const int previous_threads = torch::get_num_threads();
  torch::set_num_threads(1);
  torch::NoGradGuard no_grad;

  const auto inputs = ReadTensorDict((fx.dir / "inputs.pt").string());
  const auto expected = ReadTensorDict((fx.dir / "outputs.pt").string());
  const ModelOutput out = fx.net->forward(ModelInput::FromDict(inputs));
  torch::set_num_threads(previous_threads);

  const std::vector<std::pair<std::string, torch::Tensor>> pairs = {
      {"pred_rgbd_segs", out.seg_logits},
      {"pred_kp_ofs", out.kp_offsets},
      {"pred_ctr_ofs", out.ctr_offsets},
  };
  for (const auto& [key, got] : pairs) {
    ASSERT_TRUE(expected.contains(key)) << key;
    const torch::Tensor ref = expected.at(key);
    ASSERT_EQ(got.sizes(), ref.sizes()) << key;
    const double max_abs_diff = (got - ref).abs().max().item<double>();
    const double max_ref = ref.abs().max().item<double>();
    const double relative = max_abs_diff / max_ref;
    std::cout << "[ parity ] " << GetParam() << " " << key << ": max|out-ref| = " << max_abs_diff
              << ", max|ref| = " << max_ref << ", relative = " << relative << std::endl;
    RecordProperty(key + "_relative_error", std::to_string(relative));
    EXPECT_LT(relative, 1e-4) << key;
  }
}

INSTANTIATE_TEST_SUITE_P(Fixtures,
                         Parity,
                         ::testing::Values("ffb6d_1view", "symfm6d_3view"),
                         [](const auto& info) { return info.param; });

}  // namespace
}  // namespace symfm6d::models
