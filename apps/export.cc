// symfm6d_export: writes a TorchScript module of a (trained) network.
//
//   symfm6d_export --config RUN/config.yaml --checkpoint RUN/best.pt [--set key=value ...]
//       [--height H --width W] [--fold-bn] --out model.pt
//   symfm6d_export --model symfm6d [--weights model.pt] --views 3 --height 480 --width 640
//       --points-per-view 12800 [--fold-bn] --out symfm6d.pt
//
// With --config a run of symfm6d_train is opened as symfm6d_eval opens it: the model options,
// views and points per view come from the configuration, the weights from the checkpoint, and the
// image size from --height/--width or else the dataset's camera.json. --weights takes a reference
// state dict (torch.save'd dict, FFB6D .pth.tar, Lightning .ckpt) for the paper's options.
//
// The file loads with torch::jit::load (C++) and torch.jit.load (Python). Its forward takes the
// flat list of input tensors in the reference key order (stored in the module as the List[str]
// attribute `input_keys`, and as the extra file input_keys.txt):
//   rgb, cld_rgb_nrm, then for i = 0..3: cld_xyz{i}, cld_nei_idx{i}, cld_sub_idx{i},
//   p2r_ds_nei_idx{i}, r2p_ds_nei_idx{i}; then for j = 0..2: cld_interp_idx{3-j},
//   p2r_up_nei_idx{j}, r2p_up_nei_idx{j}; then cld_interp_idx0, choose
// and returns (seg_logits, kp_offsets, ctr_offsets) (`output_keys`). The trace fixes the shapes:
// batch, views, image size and points per view are the ones given here. meta.json (extra file)
// records them with the model options.
#include "symfm6d/models/export.h"

#include "symfm6d/core/check.h"
#include "symfm6d/core/logging.h"
#include "symfm6d/engine/checkpoint.h"
#include "symfm6d/engine/experiment.h"
#include "symfm6d/io/image_io.h"
#include "symfm6d/models/network.h"
#include "symfm6d/models/state_dict.h"
#include "symfm6d/tensor/tensor.h"

#include <nlohmann/json.hpp>

#include <cstdio>
#include <filesystem>

#include "apps/common/app.h"

namespace symfm6d::apps {
namespace {

struct ExportFlags {
  std::string config;
  std::string checkpoint;
  std::vector<std::string> overrides;
  bool size_given = false;  // --height or --width on the command line.
  std::string model = "symfm6d";
  std::string weights;
  int64_t batch = 1, views = 1, height = 480, width = 640, points_per_view = 12800;
  int64_t n_classes = 22, n_keypoints = 8, resnet_depth = 34;
  bool fold_bn = false;
  std::string out;
};

void RunExport(const CommonFlags& common, const ExportFlags& flags) {
  core::SetLogLevel(core::ParseLogLevel(common.log_level));
  const torch::Device device = tensor::ParseDevice(common.device);
  tensor::SeedEverything(common.seed);
  SYMFM6D_CHECK(!flags.out.empty(), "--out is required");
  SYMFM6D_CHECK(flags.batch >= 1, "--batch must be >= 1, got ", flags.batch);
  SYMFM6D_CHECK(flags.views >= 1, "--views must be >= 1, got ", flags.views);
  SYMFM6D_CHECK(flags.model != "ffb6d" || flags.views == 1, "--model ffb6d takes one view, got ",
                "--views ", flags.views);

  models::ModelConfig model_config;
  model_config.model = flags.model;
  model_config.options = models::ModelOptions()
                             .n_classes(flags.n_classes)
                             .n_keypoints(flags.n_keypoints)
                             .resnet_depth(flags.resnet_depth);
  int64_t views = flags.views, points_per_view = flags.points_per_view;
  int64_t height = flags.height, width = flags.width;
  std::string source = flags.weights;
  if (!flags.config.empty()) {
    SYMFM6D_CHECK(!flags.checkpoint.empty(), "--config needs --checkpoint (RUN/best.pt)");
    SYMFM6D_CHECK(flags.weights.empty(), "--weights and --config exclude each other: a run's ",
                  "weights are its --checkpoint");
    const engine::ExperimentConfig config =
        engine::LoadExperimentConfig(flags.config, flags.overrides);
    model_config = config.model;
    views = config.data.num_views;
    points_per_view = config.data.sample.sampling.points_per_view;
    if (!flags.size_given) {
      // The image size of the dataset the run was trained on (BOP camera.json: width, height).
      const std::filesystem::path camera =
          std::filesystem::path(config.data.dataset) / "camera.json";
      SYMFM6D_CHECK(!config.data.dataset.empty() && std::filesystem::is_regular_file(camera),
                    "no image size: give --height and --width (", camera.string(),
                    " does not exist)");
      const std::vector<unsigned char> bytes = io::ReadFileBytes(camera.string());
      nlohmann::json j;
      try {
        j = nlohmann::json::parse(bytes.begin(), bytes.end());
      } catch (const nlohmann::json::exception& e) {
        SYMFM6D_THROW(camera.string(), " is not valid JSON: ", e.what());
      }
      SYMFM6D_CHECK(j.contains("width") && j.contains("height"), camera.string(),
                    " has no width and height: give --height and --width");
      height = j["height"].get<int64_t>();
      width = j["width"].get<int64_t>();
    }
    source = flags.checkpoint;
  } else {
    SYMFM6D_CHECK(flags.checkpoint.empty(), "--checkpoint needs --config (RUN/config.yaml); ",
                  "reference weights go with --weights");
  }
  SYMFM6D_CHECK(model_config.model != "ffb6d" || views == 1, "model ffb6d takes one view, got ",
                views);
  const models::ModelOptions& options = model_config.options;
  models::PoseNet net = models::CreateModel(model_config.model, options);
  if (!flags.checkpoint.empty()) {
    engine::TrainingState state;
    engine::LoadCheckpoint(flags.checkpoint, *net, nullptr, &state,
                           engine::ArchitectureString(model_config));
    SYMFM6D_LOG_INFO("loaded {} (epoch {}, step {})", flags.checkpoint, state.epoch, state.step);
  } else if (!flags.weights.empty()) {
    const models::LoadStateDictReport report =
        models::LoadStateDict(*net, models::ReadStateDict(flags.weights));
    SYMFM6D_LOG_INFO("loaded {} entries from {}", report.loaded, flags.weights);
  } else {
    SYMFM6D_LOG_WARNING("no --weights or --checkpoint: exporting randomly initialised weights");
  }
  net->to(device);
  net->eval();
  if (flags.fold_bn) net = models::FoldedForInference(net);

  const models::ModelInput example =
      models::RandomModelInput(flags.batch, views, height, width, points_per_view, options.knn(),
                               options.point_features())
          .To(device);
  const nlohmann::json meta = {{"model", model_config.model},
                               {"weights", source},
                               {"config", flags.config},
                               {"architecture", engine::ArchitectureString(model_config)},
                               {"batch", flags.batch},
                               {"views", views},
                               {"height", height},
                               {"width", width},
                               {"points_per_view", points_per_view},
                               {"n_classes", options.n_classes()},
                               {"n_keypoints", options.n_keypoints()},
                               {"resnet_depth", options.resnet_depth()},
                               {"knn", options.knn()},
                               {"batch_norm_folded", flags.fold_bn},
                               {"device", common.device},
                               {"input_keys", models::ModelInput::Keys()},
                               {"output_keys", models::ExportOutputKeys()}};
  const std::filesystem::path parent = std::filesystem::path(flags.out).parent_path();
  if (!parent.empty()) std::filesystem::create_directories(parent);
  models::SaveTracedModel(models::TraceModel(net, example), flags.out, meta.dump(2));
  std::printf("wrote %s (%s, %lld view(s) %lldx%lld, %lld points/view, batch %lld%s)\n",
              flags.out.c_str(), model_config.model.c_str(), static_cast<long long>(views),
              static_cast<long long>(height), static_cast<long long>(width),
              static_cast<long long>(points_per_view), static_cast<long long>(flags.batch),
              flags.fold_bn ? ", batch norm folded" : "");
}

}  // namespace
}  // namespace symfm6d::apps

int main(int argc, char** argv) {
  using namespace symfm6d::apps;
  CLI::App app("symfm6d_export: TorchScript module of the network, traced at the given sizes");
  CommonFlags common;
  ExportFlags flags;
  common.Add(&app);
  app.add_option(
      "--config", flags.config,
      "a run's config.yaml: model options, views and points from it (with --checkpoint)");
  app.add_option("--checkpoint", flags.checkpoint, "the run's checkpoint (RUN/best.pt, last.pt)");
  app.add_option("--set", flags.overrides, "with --config: override a key (section.key=value)")
      ->take_all();
  app.add_option("--model", flags.model, "symfm6d or ffb6d")
      ->check(CLI::IsMember(symfm6d::models::ModelNames()))
      ->capture_default_str();
  app.add_option("--weights", flags.weights,
                 "state dict (torch.save'd dict, FFB6D .pth.tar or Lightning .ckpt); default: "
                 "random initialisation");
  app.add_option("--batch", flags.batch, "batch size traced")->capture_default_str();
  app.add_option("--views", flags.views, "views traced (without --config)")->capture_default_str();
  app.add_option("--height", flags.height, "image height (multiple of 8)")->capture_default_str();
  app.add_option("--width", flags.width, "image width (multiple of 8)")->capture_default_str();
  app.add_option("--points-per-view", flags.points_per_view, "points per view (multiple of 256)")
      ->capture_default_str();
  app.add_option("--classes", flags.n_classes, "segmentation classes incl. background")
      ->capture_default_str();
  app.add_option("--keypoints", flags.n_keypoints, "keypoints per object")->capture_default_str();
  app.add_option("--resnet-depth", flags.resnet_depth, "18 or 34")->capture_default_str();
  app.add_flag("--fold-bn", flags.fold_bn, "export the inference model with batch norm folded");
  app.add_option("--out", flags.out, "output file (.pt)")->required();
  return RunApp(&app, argc, argv, [&] {
    flags.size_given = app.count("--height") > 0 || app.count("--width") > 0;
    RunExport(common, flags);
  });
}
