// symfm6d_export opens a run of symfm6d_train as symfm6d_eval does (--config, --checkpoint):
// a tiny run trained for one step is exported, and the TorchScript file gives the C++ model's
// outputs for the run's checkpoint.
#include "symfm6d/models/export.h"

#include "symfm6d/engine/checkpoint.h"
#include "symfm6d/engine/experiment.h"
#include "symfm6d/models/network.h"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>
#include <torch/script.h>

#include <filesystem>
#include <string>
#include <unordered_map>

#include "tests/apps/app_test_util.h"

namespace {

namespace fs = std::filesystem;
using symfm6d::apps::testing_util::FreshDir;
using symfm6d::apps::testing_util::RunApp;
using symfm6d::apps::testing_util::RunResult;
namespace engine = symfm6d::engine;
namespace models = symfm6d::models;

const std::string kSource = SYMFM6D_SOURCE_DIR;

TEST(Export, ATrainedRunExportsAndTheScriptModuleGivesItsOutputs) {
  const fs::path root = FreshDir("symfm6d_export_run", true);
  const std::string data = (root / "data").string();
  const std::string generate = "--config " + kSource +
                               "/configs/generate/main.yaml --objects 2,13 --objects-min 2 "
                               "--objects-max 2 --threads 1 --width 80 --height 64 --out " +
                               data;
  ASSERT_EQ(RunApp("symfm6d_generate", generate + " --scenes 1 --split train").exit_code, 0);
  const std::string run = (root / "run").string();
  const RunResult train = RunApp(
      "symfm6d_train", "--config " + kSource +
                           "/configs/train/main.yaml --no-progress --set data.dataset=" + data +
                           " data.points_per_view=512 data.min_points=50 train.threads=1 "
                           "train.max_steps=1 train.precise_bn_samples=1 --run-dir " +
                           run);
  ASSERT_EQ(train.exit_code, 0) << train.output;

  // The image size comes from the dataset's camera.json, the rest from the run.
  const fs::path out = root / "model.pt";
  const RunResult exported =
      RunApp("symfm6d_export", "--config " + run + "/config.yaml --checkpoint " + run +
                                   "/last.pt --out " + out.string());
  ASSERT_EQ(exported.exit_code, 0) << exported.output;
  EXPECT_NE(exported.output.find("3 view(s) 64x80, 512 points/view"), std::string::npos)
      << exported.output;

  std::unordered_map<std::string, std::string> extra = {{"meta.json", ""}};
  torch::jit::Module loaded = torch::jit::load(out.string(), c10::nullopt, extra);
  const nlohmann::json meta = nlohmann::json::parse(extra.at("meta.json"));
  EXPECT_EQ(meta["views"], 3);
  EXPECT_EQ(meta["width"], 80);
  EXPECT_EQ(meta["points_per_view"], 512);

  // The C++ model of the run with the checkpoint's weights, on an input of the traced shapes.
  const engine::ExperimentConfig config = engine::LoadExperimentConfig(run + "/config.yaml");
  EXPECT_EQ(meta["architecture"].get<std::string>(), engine::ArchitectureString(config.model));
  models::PoseNet net = models::CreateModel(config.model.model, config.model.options);
  engine::LoadCheckpoint(run + "/last.pt", *net, nullptr, nullptr,
                         engine::ArchitectureString(config.model));
  net->eval();
  torch::manual_seed(3);
  const models::ModelInput input = models::RandomModelInput(
      1, 3, 64, 80, 512, config.model.options.knn(), config.model.options.point_features());
  torch::NoGradGuard no_grad;
  const models::ModelOutput want = net->forward(input);
  const models::ModelOutput got =
      models::OutputFromIValue(loaded.forward(models::FlatInputs(input)));
  for (const auto& [name, a, b] : {std::tuple<const char*, torch::Tensor, torch::Tensor>{
                                       "seg", got.seg_logits, want.seg_logits},
                                   {"kp", got.kp_offsets, want.kp_offsets},
                                   {"ctr", got.ctr_offsets, want.ctr_offsets}}) {
    ASSERT_EQ(a.sizes(), b.sizes()) << name;
    const double scale = std::max(1e-6, b.abs().max().item<double>());
    EXPECT_LT((a - b).abs().max().item<double>() / scale, 1e-5) << name;
  }
  // A randomly initialised model differs: the weights did come from the checkpoint.
  models::PoseNet fresh = models::CreateModel(config.model.model, config.model.options);
  fresh->eval();
  EXPECT_GT((fresh->forward(input).kp_offsets - want.kp_offsets).abs().max().item<double>(), 1e-3);

  // --checkpoint alone, or with --weights, is refused.
  const RunResult lone =
      RunApp("symfm6d_export", "--checkpoint " + run + "/last.pt --out " + out.string() + "2");
  EXPECT_EQ(lone.exit_code, 1);
  EXPECT_NE(lone.output.find("--checkpoint needs --config"), std::string::npos) << lone.output;
  EXPECT_FALSE(fs::exists(out.string() + "2"));
}

}  // namespace
