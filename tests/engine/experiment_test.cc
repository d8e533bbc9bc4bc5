#include "symfm6d/engine/experiment.h"

#include "symfm6d/core/check.h"

#include <gtest/gtest.h>
#include <yaml-cpp/yaml.h>

#include <filesystem>
#include <fstream>
#include <functional>
#include <sstream>

namespace symfm6d::engine {
namespace {

std::string ErrorOf(const std::function<void()>& f) {
  try {
    f();
  } catch (const core::Error& e) {
    return e.what();
  }
  return "";
}

TEST(ExperimentConfig, ParsesSectionsAndKeepsAbsentKeys) {
  ExperimentConfig config;
  ParseExperimentConfig(
      "data:\n  num_views: 2\n  points_per_view: 512\ntrain:\n  lr: 0.001\n  schedule: "
      "cyclic\n  cyclic_max_lr: 0.01\nloss:\n  symmetry_aware: false\n",
      "test.yaml", "", config);
  EXPECT_EQ(config.data.num_views, 2);
  EXPECT_EQ(config.data.sample.sampling.points_per_view, 512);
  EXPECT_DOUBLE_EQ(config.train.lr, 0.001);
  EXPECT_EQ(config.train.schedule, TrainerOptions::Schedule::kCyclic);
  EXPECT_FALSE(config.train.loss.symmetry_aware);
  EXPECT_EQ(config.data.workers, 2);  // Absent: the default.
  EXPECT_NO_THROW(config.Check());
}

TEST(ExperimentConfig, UnknownKeysNameTheNearestValidKey) {
  ExperimentConfig config;
  const std::string error =
      ErrorOf([&] { ParseExperimentConfig("train:\n  epoch: 3\n", "run.yaml", "", config); });
  EXPECT_NE(error.find("run.yaml"), std::string::npos) << error;
  EXPECT_NE(error.find("'train.epoch'"), std::string::npos) << error;
  EXPECT_NE(error.find("did you mean 'train.epochs'"), std::string::npos) << error;
  const std::string top = ErrorOf([&] { ParseExperimentConfig("lr: 3\n", "a.yaml", "", config); });
  EXPECT_NE(top.find("unknown key 'lr'"), std::string::npos) << top;
}

TEST(ExperimentConfig, WrongTypesAndRangesAreErrors) {
  ExperimentConfig config;
  const std::string type =
      ErrorOf([&] { ParseExperimentConfig("train:\n  epochs: many\n", "b.yaml", "", config); });
  EXPECT_NE(type.find("b.yaml: key 'train.epochs' has the wrong type"), std::string::npos) << type;
  const std::string schedule =
      ErrorOf([&] { ParseExperimentConfig("train:\n  schedule: linear\n", "c.yaml", "", config); });
  EXPECT_NE(schedule.find("constant, cyclic, plateau or cosine"), std::string::npos) << schedule;
  ExperimentConfig range;
  ApplyOverrides({"data.num_views=0"}, range);
  const std::string check = ErrorOf([&] { range.Check(); });
  EXPECT_NE(check.find("data.num_views must be >= 1"), std::string::npos) << check;
  EXPECT_NE(check.find("--set data.num_views=0"), std::string::npos) << check;
  ExperimentConfig keypoints;
  ApplyOverrides({"data.num_keypoints=9"}, keypoints);
  EXPECT_NE(ErrorOf([&] { keypoints.Check(); }).find("n_keypoints"), std::string::npos);
  ExperimentConfig matching;
  ApplyOverrides({"eval.matching=lowest"}, matching);
  EXPECT_NE(ErrorOf([&] { matching.Check(); }).find("eval.matching: unknown matching 'lowest'"),
            std::string::npos);
}

TEST(ExperimentConfig, MatchingAutoFollowsTheDatasetFormat) {
  ExperimentConfig config;
  EXPECT_EQ(config.Matching(), eval::Matching::kBop);
  config.data.format = "ycbv";
  EXPECT_EQ(config.Matching(), eval::Matching::kYcbVideo);
  config.eval.matching = "optimistic-lowest-error";
  EXPECT_EQ(config.Matching(), eval::Matching::kOptimisticLowestError);
}

TEST(ExperimentConfig, OverridesParseValuesAsYaml) {
  ExperimentConfig config;
  ApplyOverrides({"train.epochs=7", "data.dataset=/tmp/x", "loss.symmetry_aware=false",
                  "model={resnet_depth: 18, randla_widths: [16, 32, 64, 128]}"},
                 config);
  EXPECT_EQ(config.train.epochs, 7);
  EXPECT_EQ(config.data.dataset, "/tmp/x");
  EXPECT_FALSE(config.train.loss.symmetry_aware);
  EXPECT_EQ(config.model.options.resnet_depth(), 18);
  EXPECT_EQ(config.model.options.randla_widths()[0], 16);
  ApplyOverrides({"model.head_width=48"}, config);
  EXPECT_EQ(config.model.options.head_width(), 48);
  EXPECT_EQ(config.model.options.resnet_depth(), 18);  // The rest of the model is kept.
  EXPECT_NE(ErrorOf([&] {
              ApplyOverrides({"model.head_widht=4"}, config);
            }).find("did you mean 'model.head_width'"),
            std::string::npos);
  EXPECT_NE(ErrorOf([&] { ApplyOverrides({"train.epochs"}, config); }).find("section.key=value"),
            std::string::npos);
  EXPECT_NE(ErrorOf([&] { ApplyOverrides({"train.lrr=1"}, config); }).find("train.lr"),
            std::string::npos);
}

TEST(ExperimentConfig, ModelPathsAreRelativeToTheConfigFile) {
  const std::filesystem::path dir = std::filesystem::path(::testing::TempDir()) / "experiment_cfg";
  std::filesystem::create_directories(dir / "model");
  std::ofstream(dir / "model" / "m.yaml") << "resnet_depth: 18\nhead_width: 32\n";
  std::ofstream(dir / "run.yaml") << "model: model/m.yaml\ntrain:\n  epochs: 2\n";
  const ExperimentConfig config = LoadExperimentConfig((dir / "run.yaml").string());
  EXPECT_EQ(config.model.options.head_width(), 32);
  EXPECT_EQ(config.train.epochs, 2);
  const std::string missing = ErrorOf([&] { LoadExperimentConfig((dir / "none.yaml").string()); });
  EXPECT_NE(missing.find("none.yaml"), std::string::npos) << missing;
}

TEST(ExperimentConfig, ResolvedYamlRoundTrips) {
  ExperimentConfig config;
  ApplyOverrides({"train.epochs=5", "data.num_views=2", "eval.multi_instance=true",
                  "model={resnet_depth: 18}", "train.schedule=plateau"},
                 config);
  const std::string yaml = config.ToYaml();
  ExperimentConfig again;
  ParseExperimentConfig(yaml, "resolved", "", again);
  EXPECT_EQ(again.ToYaml(), yaml);
  // Every key is written, under its section.
  const YAML::Node written = YAML::Load(yaml);
  for (const std::string& key : ExperimentConfigKeys()) {
    if (key == "model") continue;  // The whole model section; its keys are model.*.
    const size_t dot = key.find('.');
    ASSERT_NE(dot, std::string::npos) << key;
    EXPECT_TRUE(written[key.substr(0, dot)][key.substr(dot + 1)].IsDefined()) << key;
  }
  EXPECT_EQ(again.train.epochs, 5);
  EXPECT_TRUE(again.eval.pose.multi_instance);
  EXPECT_EQ(ArchitectureString(again.model), ArchitectureString(config.model));
}

TEST(ExperimentConfig, TheShippedConfigsLoad) {
  for (const char* name : {"default.yaml", "main.yaml"}) {
    const std::string path = std::string(SYMFM6D_SOURCE_DIR) + "/configs/train/" + name;
    EXPECT_NO_THROW(LoadExperimentConfig(path)) << path;
  }
}

// Inference may use fewer views than training: the point budget is checked per view count, with
// a message that names the key to change.
TEST(ExperimentConfig, TooFewPointsForTheViewsNameTheKey) {
  const ExperimentConfig config =
      LoadExperimentConfig(std::string(SYMFM6D_SOURCE_DIR) + "/configs/train/main.yaml",
                           {"data.points_per_view=512", "data.num_views=3"});
  EXPECT_NO_THROW(config.CheckPointsForViews(3));  // 3 * 512 / 64 = 24 points >= knn 16.
  const std::string error = ErrorOf([&] { config.CheckPointsForViews(1); });
  EXPECT_NE(error.find("data.points_per_view = 512 with 1 view(s) leaves 8 points"),
            std::string::npos)
      << error;
}

// Configurations that cannot work are refused when they are loaded, naming the key to change.
TEST(ExperimentConfig, ImpossibleCombinationsNameTheKeyToChange) {
  ExperimentConfig config;
  ParseExperimentConfig("model: {model: ffb6d, resnet_depth: 18}\ndata: {num_views: 3}\n",
                        "ffb6d.yaml", "", config);
  std::string error = ErrorOf([&] { config.Check(); });
  EXPECT_NE(error.find("data.num_views=1"), std::string::npos) << error;
  EXPECT_NE(error.find("ffb6d"), std::string::npos) << error;
  config.data.num_views = 1;
  EXPECT_NO_THROW(config.Check());

  // The objects of a dataset: ids must fit n_classes (22 in cpu_small.yaml: ids up to 21), and
  // hypotheses the slots (16).
  config = LoadExperimentConfig(std::string(SYMFM6D_SOURCE_DIR) + "/configs/train/main.yaml");
  data::ObjectModels models;
  models[21].name = "obj_000021";
  models[21].hypotheses.resize(16);
  EXPECT_NO_THROW(config.CheckObjects(models, "data/x"));
  models[20].name = "obj_000020";  // As the plain can: two continuous axes, 32 hypotheses.
  models[20].hypotheses.resize(32);
  error = ErrorOf([&] { config.CheckObjects(models, "data/x"); });
  EXPECT_NE(error.find("data.num_hypotheses=32"), std::string::npos) << error;
  EXPECT_NE(error.find("obj_000020"), std::string::npos) << error;
  config.data.sample.num_hypotheses = 32;
  EXPECT_NO_THROW(config.CheckObjects(models, "data/x"));
  models[24].name = "obj_000024";
  models[24].hypotheses.resize(1);
  error = ErrorOf([&] { config.CheckObjects(models, "data/x"); });
  EXPECT_NE(error.find("data/x/models: object id 24 needs model.n_classes >= 25"),
            std::string::npos)
      << error;
  EXPECT_NE(error.find("set n_classes: 25"), std::string::npos) << error;
}

TEST(ExperimentConfig, TheInputContractIsCheckedWhenLoaded) {
  // Preprocessing builds 9 features per point; the pyramid needs points per view in multiples
  // of sub_sampling^4.
  auto error_of = [](const std::vector<std::string>& overrides) {
    try {
      LoadExperimentConfig(std::string(SYMFM6D_SOURCE_DIR) + "/configs/train/main.yaml", overrides);
    } catch (const core::Error& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  EXPECT_EQ(error_of({"model.knn=8"}), "");
  const std::string features = error_of({"model.point_features=6"});
  EXPECT_NE(features.find("set point_features: 9"), std::string::npos) << features;
  const std::string per_view = error_of({"data.points_per_view=1000"});
  EXPECT_NE(per_view.find("data.points_per_view = 1000 is not a multiple of 256"),
            std::string::npos)
      << per_view;
  EXPECT_EQ(error_of({"model.sub_sampling=2", "data.points_per_view=1008"}), "");
  // The datasets' samples follow the model: knn and sub_sampling reach the pyramid and fusion.
  const ExperimentConfig config =
      LoadExperimentConfig(std::string(SYMFM6D_SOURCE_DIR) + "/configs/train/main.yaml",
                           {"model.knn=8", "model.sub_sampling=2", "data.points_per_view=1008"});
  const data::DatasetOptions options = config.DatasetOptionsFor("train", true, 1);
  EXPECT_EQ(options.contract.knn, 8);
  EXPECT_EQ(options.contract.sub_sampling, 2);
  EXPECT_EQ(options.sample.pyramid.knn, 8);
  EXPECT_EQ(options.sample.pyramid.sub_sampling, 2);
  EXPECT_EQ(options.sample.fusion.pixels_per_point, 8);
}

TEST(ExperimentConfig, EveryKeyHasADocumentedDefault) {
  // configs/train/default.yaml documents every key: parse it and compare the key lists.
  // Model keys are documented in configs/model/*.yaml.
  auto read = [](const std::string& path) {
    std::ifstream file(std::string(SYMFM6D_SOURCE_DIR) + path);
    std::stringstream text;
    text << file.rdbuf();
    return text.str();
  };
  const std::string train = read("/configs/train/default.yaml");
  const std::string model = read("/configs/model/cpu_small.yaml");
  for (const std::string& key : ExperimentConfigKeys()) {
    const std::string leaf = key.substr(key.find('.') + 1);
    const std::string& text = key.rfind("model.", 0) == 0 ? model : train;
    EXPECT_NE(text.find(leaf + ":"), std::string::npos) << key << " is not documented";
  }
}

TEST(ExperimentConfig, DatasetOptionsFollowTheRole) {
  ExperimentConfig config;
  ApplyOverrides({"data.dataset=/d", "data.max_train_scenes=3", "data.max_val_scenes=1"}, config);
  const data::DatasetOptions train = config.DatasetOptionsFor("train", true, 5);
  const data::DatasetOptions val = config.DatasetOptionsFor("val", false, 5);
  EXPECT_TRUE(train.random_grouping);
  EXPECT_TRUE(train.augment);
  EXPECT_FALSE(val.random_grouping);
  EXPECT_FALSE(val.augment);
  EXPECT_EQ(train.max_scenes, 3);
  EXPECT_EQ(val.max_scenes, 1);
  EXPECT_EQ(val.split, "val");
  EXPECT_EQ(train.seed, 5u);
}

}  // namespace
}  // namespace symfm6d::engine
