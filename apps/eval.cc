// symfm6d_eval: scores a trained model, or any method's BOP results file, on a BOP dataset.
//
//   symfm6d_eval --config CONFIG.yaml --checkpoint RUN/best.pt --out DIR [--split test]
//       [--set section.key=value ...]
//   symfm6d_eval --results FILE.csv --dataset DIR [--split test] --out DIR [--min-visib 0.1]
//       [--matching auto|bop|ycbv|optimistic-lowest-error] [--model-points toolbox|samples]
//
// Writes DIR/metrics.md, metrics.csv, metrics.json (per class, pooled "All", mean over classes:
// ADD-S AUC, ADD(-S) AUC, ADD-S < 2 cm, ADD(-S) < 2 cm; timings), DIR/auc.png (accuracy-threshold
// curves), and with a model DIR/results.csv (BOP results format: poses in view 0 of each
// group), DIR/instances.csv (every scored object's errors, eval/instances.h), DIR/groups.json (the
// evaluated view groups) and DIR/overlays/ (every view with the ground-truth outlines in white and
// the estimates in class colours).
#include "symfm6d/core/check.h"
#include "symfm6d/core/logging.h"
#include "symfm6d/core/timer.h"
#include "symfm6d/data/frame_source.h"
#include "symfm6d/engine/checkpoint.h"
#include "symfm6d/engine/evaluator.h"
#include "symfm6d/engine/experiment.h"
#include "symfm6d/engine/visualize.h"
#include "symfm6d/eval/instances.h"
#include "symfm6d/eval/matching.h"
#include "symfm6d/eval/pose_error.h"
#include "symfm6d/eval/report.h"
#include "symfm6d/io/bop.h"
#include "symfm6d/io/bop_results.h"
#include "symfm6d/io/image_io.h"
#include "symfm6d/io/plot.h"
#include "symfm6d/tensor/tensor.h"

#include <nlohmann/json.hpp>
#include <opencv2/imgproc.hpp>
#include <torch/torch.h>

#include <filesystem>
#include <limits>

#include "apps/common/app.h"

namespace symfm6d::apps {
namespace {

namespace fs = std::filesystem;

struct EvalFlags {
  std::string config;
  std::string checkpoint;
  std::vector<std::string> overrides;
  std::string out;
  std::string split;
  std::string results;
  std::string dataset;
  std::string matching = "auto";
  std::string model_points = "toolbox";
  double min_visib = 0.1;
  bool no_progress = false;
};

std::map<int, std::string> ClassNames(const data::ObjectModels& models) {
  std::map<int, std::string> names;
  for (const auto& [id, m] : models) names[id] = m.name;
  return names;
}

// The tables, the curves and a JSON summary with `extra` merged in.
void WriteReport(const std::string& out,
                 const std::vector<eval::InstanceErrors>& instances,
                 const data::ObjectModels& models,
                 const engine::EvalConfig& config,
                 eval::Matching matching,
                 nlohmann::json extra) {
  SYMFM6D_CHECK(!instances.empty(), "no ground-truth object was scored; nothing to report");
  const std::vector<int> symmetric = engine::SymmetricClassIds(models);
  const eval::MetricSummary summary = eval::SummarizeMetrics(
      instances, symmetric, config.max_threshold_m, config.accuracy_threshold_m);
  const std::map<int, std::string> names = ClassNames(models);
  const std::string table =
      eval::MetricsMarkdown(summary, names, symmetric) +
      "\nMatching of estimates to ground truth: " + eval::MatchingName(matching) + ", " +
      eval::MatchingDescription(matching) +
      ".\nADD / ADD-S points: " + engine::EvalPointsSummary(models) + ".\n";
  WriteFileAtomic(out + "/metrics.md", table);
  extra["matching"] = eval::MatchingName(matching);
  extra["eval_points"] = engine::EvalPointsSummary(models);
  WriteFileAtomic(out + "/metrics.csv", eval::MetricsCsv(summary, names, symmetric));
  nlohmann::json json = eval::MetricsJson(summary, names, symmetric);
  json["run"] = extra;
  WriteFileAtomic(out + "/metrics.json", json.dump(2) + "\n");

  // Accuracy against the threshold, pooled over all instances (the AUC is the area under it).
  std::vector<double> adds, add_s;
  for (const eval::InstanceErrors& e : instances) {
    adds.push_back(e.adds);
    const bool sym = std::find(symmetric.begin(), symmetric.end(), e.class_id) != symmetric.end();
    add_s.push_back(sym ? e.adds : e.add);
  }
  io::LinePlot plot;
  plot.title = "accuracy-threshold curves, all " + std::to_string(instances.size()) + " objects";
  plot.x_label = "threshold (cm)";
  plot.y_label = "accuracy %";
  plot.y_min = 0.0;
  plot.y_max = 100.0;
  for (const auto& [name, errors, auc] :
       {std::tuple<std::string, std::vector<double>, double>{"ADD-S", adds, summary.all.adds_auc},
        {"ADD(-S)", add_s, summary.all.add_or_adds_auc}}) {
    io::PlotSeries s;
    char label[64];
    std::snprintf(label, sizeof(label), "%s (AUC %.1f)", name.c_str(), auc);
    s.name = label;
    for (const auto& [t, acc] : eval::AccuracyCurve(errors, config.max_threshold_m)) {
      s.x.push_back(100.0 * t);
      s.y.push_back(acc);
    }
    plot.series.push_back(s);
  }
  io::WritePlotPng(out + "/auc.png", plot);
  std::printf("%s", table.c_str());
  SYMFM6D_LOG_INFO("wrote {}/metrics.md, metrics.csv, metrics.json, auc.png", out);
}

// Every view of a group side by side with ground truth and estimates drawn in.
void WriteOverlay(const std::string& path,
                  const data::LoadedSample& loaded,
                  const engine::SampleResult& result,
                  const data::ObjectModels& models) {
  std::vector<cv::Mat> tiles;
  const geometry::Rigid3d& world_from_cam0 = loaded.world_from_cams[0];
  for (size_t v = 0; v < loaded.sample.rgb.size(); ++v) {
    const geometry::Rigid3d camv_from_cam0 = loaded.world_from_cams[v].Inverse() * world_from_cam0;
    std::vector<engine::OverlayObject> objects;
    for (const engine::ObjectResult& o : result.objects) {
      const data::ObjectModel& m = models.at(o.class_id);
      objects.push_back({o.class_id, camv_from_cam0 * o.cam0_from_obj_gt, &m.model_points,
                         &m.keypoints_in_obj, true});
    }
    for (const engine::PoseEstimate& e : result.estimates) {
      if (models.count(e.class_id) == 0) continue;
      const data::ObjectModel& m = models.at(e.class_id);
      objects.push_back({e.class_id, camv_from_cam0 * e.cam0_from_obj, &m.model_points,
                         &m.keypoints_in_obj, false});
    }
    tiles.push_back(engine::RenderOverlay(loaded.sample.rgb[v], loaded.cameras[v], objects));
  }
  cv::Mat sheet;
  cv::hconcat(tiles, sheet);
  io::WriteImageAtomic(path, sheet);
}

void RunModelEval(const CommonFlags& common, const EvalFlags& flags) {
  SYMFM6D_CHECK(!flags.checkpoint.empty(), "--checkpoint is required (or --results)");
  engine::ExperimentConfig config = engine::LoadExperimentConfig(flags.config, flags.overrides);
  if (!flags.dataset.empty()) config.data.dataset = flags.dataset;
  SYMFM6D_CHECK(!config.data.dataset.empty(), "data.dataset is not set");
  const std::string split = flags.split.empty() ? config.data.test_split : flags.split;
  const torch::Device device = tensor::ParseDevice(common.device);
  if (config.threads > 0) torch::set_num_threads(config.threads);
  tensor::SeedEverything(common.seed);

  models::PoseNet model = models::CreateModel(config.model.model, config.model.options);
  engine::TrainingState state;
  engine::LoadCheckpoint(flags.checkpoint, *model, nullptr, &state,
                         engine::ArchitectureString(config.model));
  model->to(device);
  const data::ObjectModels models =
      data::LoadObjectModels(io::ParseDatasetFormat(config.data.format, "data.format"),
                             config.data.dataset, config.data.objects);
  config.CheckObjects(models, config.data.dataset);
  auto dataset = std::make_shared<const data::MultiViewDataset>(
      config.DatasetOptionsFor(split, false, common.seed), models);
  fs::create_directories(flags.out);
  data::WriteViewGroups(flags.out + "/groups.json", dataset->Groups(0));
  SYMFM6D_LOG_INFO("evaluating {} (epoch {}, step {}) on {} groups of {}/{}", flags.checkpoint,
                   state.epoch, state.step, dataset->size(), config.data.dataset, split);

  std::vector<io::BopResult> results;
  int overlays = 0;
  auto on_sample = [&](const data::LoadedSample& loaded, const models::ModelOutput&,
                       const engine::SampleResult& r) {
    for (const engine::PoseEstimate& e : r.estimates) {
      io::BopResult b;
      b.scene_id = r.group.scene_id;
      b.im_id = r.group.image_ids[0];
      b.obj_id = e.class_id;
      b.score = e.score;
      b.cam_from_obj = e.cam0_from_obj;
      b.time_s = r.forward_s + r.pose_s;
      results.push_back(b);
    }
    if (overlays < config.eval.overlays) {
      char name[64];
      std::snprintf(name, sizeof(name), "/overlays/%06d_%06d.png", r.group.scene_id,
                    r.group.image_ids[0]);
      WriteOverlay(flags.out + name, loaded, r, models);
      ++overlays;
    }
  };
  engine::EvaluateOptions options;
  options.config = config.eval;
  options.matching = config.Matching();
  if (!config.eval.instances_file.empty()) {
    std::set<eval::InstanceKey> keys;
    for (const eval::InstanceRecord& r : eval::ReadInstancesCsv(config.eval.instances_file))
      keys.insert(r.key);
    options.instances = std::make_shared<const std::set<eval::InstanceKey>>(std::move(keys));
  }
  options.loss = config.train.loss;
  options.device = device;
  options.workers = config.data.workers;
  options.progress = !flags.no_progress;
  core::Timer timer;
  const engine::EvaluationResult r = engine::Evaluate(model, dataset, options, on_sample);
  io::WriteBopResultsCsv(flags.out + "/results.csv", results);
  eval::WriteInstancesCsv(flags.out + "/instances.csv", r.records);
  const nlohmann::json extra = {{"checkpoint", flags.checkpoint},
                                {"dataset", config.data.dataset},
                                {"split", split},
                                {"num_views", config.data.num_views},
                                {"groups", r.samples.size()},
                                {"skipped", r.skipped},
                                {"mean_loss", r.mean_loss},
                                {"seconds", timer.ElapsedSeconds()},
                                {"per_group_load_s", r.mean_load_s},
                                {"per_group_forward_s", r.mean_forward_s},
                                {"per_group_pose_s", r.mean_pose_s},
                                {"per_object_pose_s", r.mean_pose_s_per_object},
                                {"device", common.device},
                                {"threads", torch::get_num_threads()}};
  WriteReport(flags.out, r.instances, models, config.eval, options.matching, extra);
  std::printf(
      "%zu groups, %zu objects scored, %lld skipped; per group: forward %.3f s, pose "
      "stage %.1f ms (%.2f ms per object)\n",
      r.samples.size(), r.instances.size(), static_cast<long long>(r.skipped), r.mean_forward_s,
      1000 * r.mean_pose_s, 1000 * r.mean_pose_s_per_object);
}

// Scores a BOP results file: the annotated objects of every image with visib_fract >= the
// threshold are matched to the results by --matching (eval::MatchImage).
void RunResultsEval(const EvalFlags& flags) {
  SYMFM6D_CHECK(!flags.dataset.empty(), "--results needs --dataset");
  const eval::Matching matching = flags.matching == "auto"
                                      ? eval::Matching::kBop
                                      : eval::ParseMatching(flags.matching, "--matching");
  const std::string split = flags.split.empty() ? "test" : flags.split;
  geometry::RotationRepairs result_rotations, gt_rotations;
  const std::vector<io::BopResult> results =
      io::ReadBopResultsCsv(flags.results, &result_rotations);
  data::ObjectModelOptions model_options;
  model_options.eval_points = data::ParseEvalPoints(flags.model_points, "--model-points");
  const data::ObjectModels models = data::LoadBopObjectModels(flags.dataset, model_options);
  const engine::ClassErrorEvaluators evaluators(models);
  std::map<std::pair<int, int>, std::vector<const io::BopResult*>> by_image;
  for (const io::BopResult& r : results) by_image[{r.scene_id, r.im_id}].push_back(&r);

  const io::BopDataset dataset(flags.dataset, split);
  std::vector<eval::InstanceErrors> instances;
  int64_t images = 0, matched = 0;
  std::set<std::pair<int, int>> scored_images;
  for (int scene_id : dataset.SceneIds()) {
    const io::BopScene scene = dataset.ReadScene(scene_id);
    gt_rotations.Merge(scene.rotation_repairs());
    for (int im_id : scene.ImageIds()) {
      const io::BopImage& image = scene.image(im_id);
      const auto it = by_image.find({scene_id, im_id});
      if (it == by_image.end()) continue;  // Only images the method was run on are scored.
      scored_images.insert({scene_id, im_id});
      ++images;
      std::vector<eval::PoseCandidate> candidates;
      for (const io::BopResult* r : it->second)
        candidates.push_back({r->obj_id, r->cam_from_obj, r->score});
      std::vector<eval::GroundTruthInstance> gts;
      for (size_t g = 0; g < image.gt.size(); ++g) {
        const io::BopGt& gt = image.gt[g];
        SYMFM6D_CHECK(models.count(gt.obj_id) > 0, scene.dir(), "/scene_gt.json: image ", im_id,
                      " has obj_id ", gt.obj_id, " without a model in ", flags.dataset, "/models");
        if (!image.gt_info.empty() && image.gt_info[g].visib_fract < flags.min_visib) continue;
        gts.push_back({gt.obj_id, gt.cam_from_obj});
      }
      const std::vector<eval::InstanceMatch> matches =
          eval::MatchImage(gts, candidates, evaluators.by_class, matching);
      for (size_t g = 0; g < gts.size(); ++g) {
        if (matches[g].index >= 0) ++matched;
        instances.push_back({gts[g].class_id, matches[g].add, matches[g].adds});
      }
    }
  }
  SYMFM6D_CHECK(images > 0, flags.results, ": no result refers to an image of ", flags.dataset, "/",
                split);
  for (const auto& [key, list] : by_image) {
    if (scored_images.count(key) == 0) {
      SYMFM6D_LOG_WARNING("{}: results for scene {} image {}, which {}/{} does not have",
                          flags.results, key.first, key.second, flags.dataset, split);
    }
  }
  fs::create_directories(flags.out);
  const nlohmann::json extra = {{"results", flags.results},
                                {"dataset", flags.dataset},
                                {"split", split},
                                {"images", images},
                                {"matched", matched},
                                {"min_visib_fract", flags.min_visib},
                                // Rotations rounded in the files, projected onto the nearest
                                // rotation (geometry::RotationFromFile).
                                {"results_rotations_projected", result_rotations.projected},
                                {"results_rotations_max_deviation", result_rotations.max_deviation},
                                {"gt_rotations_read", gt_rotations.read},
                                {"gt_rotations_projected", gt_rotations.projected},
                                {"gt_rotations_max_deviation", gt_rotations.max_deviation}};
  WriteReport(flags.out, instances, models, engine::EvalConfig{}, matching, extra);
}

}  // namespace
}  // namespace symfm6d::apps

int main(int argc, char** argv) {
  using namespace symfm6d::apps;
  CLI::App app("symfm6d_eval: score a model or a BOP results file on a BOP dataset");
  CommonFlags common;
  EvalFlags flags;
  common.Add(&app);
  app.add_option("--config", flags.config, "experiment YAML (the run's config.yaml)");
  app.add_option("--checkpoint", flags.checkpoint, "checkpoint (RUN/best.pt or RUN/last.pt)");
  app.add_option("--set", flags.overrides, "override a config key: section.key=value");
  app.add_option("--out", flags.out, "output folder")->required();
  app.add_option("--split", flags.split, "split to evaluate (default: data.test_split / test)");
  app.add_option("--results", flags.results, "a BOP results CSV to score instead of a model");
  app.add_option("--dataset", flags.dataset,
                 "BOP dataset (with --results; overrides data.dataset)");
  app.add_option("--min-visib", flags.min_visib,
                 "--results: score objects with at least this visible fraction")
      ->capture_default_str();
  app.add_option("--matching", flags.matching,
                 "--results: estimates to ground truth: bop (bop_toolkit), ycbv (the "
                 "best-scoring per class), optimistic-lowest-error; auto: bop")
      ->capture_default_str();
  app.add_option("--model-points", flags.model_points,
                 "--results: the points ADD / ADD-S average over: toolbox (bop_toolkit: the "
                 "vertices of models_eval/, else models/) or samples (2,000 surface samples)")
      ->capture_default_str();
  app.add_flag("--no-progress", flags.no_progress, "no progress bars");
  return RunApp(&app, argc, argv, [&] {
    symfm6d::core::SetLogLevel(symfm6d::core::ParseLogLevel(common.log_level));
    if (!flags.results.empty()) {
      RunResultsEval(flags);
    } else {
      RunModelEval(common, flags);
    }
  });
}
