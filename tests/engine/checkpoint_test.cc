#include "symfm6d/engine/checkpoint.h"

#include "symfm6d/core/check.h"
#include "symfm6d/core/random.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

namespace symfm6d::engine {
namespace {

namespace fs = std::filesystem;

struct TinyNetImpl : torch::nn::Module {
  explicit TinyNetImpl(int64_t width) {
    fc = register_module("fc", torch::nn::Linear(3, width));
    bn = register_module("bn", torch::nn::BatchNorm1d(width));
  }
  torch::Tensor forward(const torch::Tensor& x) { return bn(fc(x)).sum(); }
  torch::nn::Linear fc{nullptr};
  torch::nn::BatchNorm1d bn{nullptr};
};
TORCH_MODULE(TinyNet);

void TrainStep(TinyNet& net, torch::optim::Adam& adam) {
  adam.zero_grad();
  net->forward(torch::rand({4, 3})).backward();
  adam.step();
}

std::string TempPath(const std::string& name) {
  const std::string path = ::testing::TempDir() + "/" + name;
  fs::remove(path);
  fs::remove(path + ".tmp");
  return path;
}

TEST(Checkpoint, RoundTripResumesExactly) {
  torch::manual_seed(0);
  TinyNet net(5);
  torch::optim::Adam adam(net->parameters(), torch::optim::AdamOptions(1e-2));
  TrainStep(net, adam);
  TrainingState state;
  state.epoch = 2;
  state.step = 17;
  state.data_position = 40;
  state.best_metric = 91.5;
  state.architecture = "tiny width 5";
  state.schedule = R"({"lr":0.01})";
  core::SeedEverything(3);
  CaptureRngState(&state);
  const std::string path = TempPath("ckpt_roundtrip.pt");
  SaveCheckpoint(path, *net, &adam, state);
  EXPECT_TRUE(IsValidCheckpoint(path));
  EXPECT_FALSE(fs::exists(path + ".tmp"));

  // Continue the original for one step...
  const uint64_t next_core = core::GlobalRng()();
  torch::manual_seed(11);
  TrainStep(net, adam);

  // ...and a fresh model resumed from the file for the same step.
  TinyNet resumed(5);
  torch::optim::Adam resumed_adam(resumed->parameters(), torch::optim::AdamOptions(1e-2));
  TrainingState loaded;
  LoadCheckpoint(path, *resumed, &resumed_adam, &loaded, "tiny width 5");
  EXPECT_EQ(loaded.epoch, 2);
  EXPECT_EQ(loaded.step, 17);
  EXPECT_EQ(loaded.data_position, 40);
  EXPECT_DOUBLE_EQ(loaded.best_metric, 91.5);
  EXPECT_EQ(loaded.schedule, state.schedule);
  core::SeedEverything(99);
  RestoreRngState(loaded);
  EXPECT_EQ(core::GlobalRng()(), next_core);
  torch::manual_seed(11);
  TrainStep(resumed, resumed_adam);
  for (const auto& p : net->named_parameters()) {
    EXPECT_TRUE(torch::equal(p.value(), resumed->named_parameters()[p.key()])) << p.key();
  }
  EXPECT_TRUE(torch::equal(net->bn->running_mean, resumed->bn->running_mean));
}

TEST(Checkpoint, DamagedTruncatedAndForeignFilesAreErrors) {
  TinyNet net(5);
  const std::string path = TempPath("ckpt_damaged.pt");
  TrainingState state;
  state.architecture = "tiny width 5";
  SaveCheckpoint(path, *net, nullptr, state);
  std::string bytes;
  {
    std::ifstream in(path, std::ios::binary);
    bytes.assign(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
  }
  auto expect_error = [&](const std::string& file, const std::string& fragment,
                          const std::string& arch) {
    TinyNet target(5);
    try {
      LoadCheckpoint(file, *target, nullptr, nullptr, arch);
      FAIL() << "no throw for " << fragment;
    } catch (const core::Error& e) {
      EXPECT_NE(std::string(e.what()).find(fragment), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find(file), std::string::npos) << e.what();
    }
  };
  std::string flipped = bytes;
  flipped[flipped.size() - 100] ^= 0x55;
  std::ofstream(TempPath("ckpt_flipped.pt"), std::ios::binary) << flipped;
  expect_error(::testing::TempDir() + "/ckpt_flipped.pt", "checksum mismatch", "");
  std::ofstream(TempPath("ckpt_truncated.pt"), std::ios::binary)
      << bytes.substr(0, bytes.size() / 2);
  expect_error(::testing::TempDir() + "/ckpt_truncated.pt", "truncated", "");
  std::ofstream(TempPath("ckpt_garbage.pt"), std::ios::binary) << "hello";
  expect_error(::testing::TempDir() + "/ckpt_garbage.pt", "not a symfm6d checkpoint", "");
  expect_error(path, "another architecture", "symfm6d resnet34");
  expect_error(::testing::TempDir() + "/no_such_checkpoint.pt", "cannot open", "");
  EXPECT_FALSE(IsValidCheckpoint(::testing::TempDir() + "/ckpt_flipped.pt"));
  // Another size: every mismatched tensor is listed.
  TinyNet wider(7);
  try {
    LoadCheckpoint(path, *wider, nullptr, nullptr);
    FAIL() << "no throw";
  } catch (const core::Error& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("fc.weight is [5, 3] in the file, [7, 3] in the model"), std::string::npos)
        << what;
    EXPECT_NE(what.find("bn.running_var"), std::string::npos) << what;
  }
}

TEST(Checkpoint, AFailedWriteKeepsThePreviousCheckpoint) {
  TinyNet net(5);
  const std::string dir = ::testing::TempDir() + "/ckpt_dir_as_file";
  fs::remove_all(dir);
  fs::create_directories(dir + "/last.pt.tmp");  // The temporary file cannot be created.
  const std::string path = dir + "/last.pt";
  std::ofstream(path) << "previous";
  EXPECT_THROW(SaveCheckpoint(path, *net, nullptr, TrainingState()), core::Error);
  std::ifstream in(path);
  std::string content;
  in >> content;
  EXPECT_EQ(content, "previous");
}

}  // namespace
}  // namespace symfm6d::engine
