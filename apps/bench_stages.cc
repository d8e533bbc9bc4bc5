#include "apps/bench_stages.h"

#include "symfm6d/core/check.h"
#include "symfm6d/core/logging.h"
#include "symfm6d/core/random.h"
#include "symfm6d/core/timer.h"
#include "symfm6d/data/dataset.h"
#include "symfm6d/geometry/synthetic.h"
#include "symfm6d/geometry/voting.h"
#include "symfm6d/io/image_io.h"
#include "symfm6d/io/plot.h"
#include "symfm6d/losses/losses.h"
#include "symfm6d/render/bop_writer.h"
#include "symfm6d/render/generator.h"

#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <limits>
#include <unordered_set>

#include "apps/common/app.h"

namespace symfm6d::apps::bench {

models::ModelOptions SmallConfig() {
  return models::ModelOptions().resnet_depth(18).randla_widths({16, 32, 64, 128}).head_width(64);
}

models::ModelOptions PaperConfig() { return models::ModelOptions(); }

std::vector<double> WriteBenchDataset(
    const std::string& dir, int scenes, int view_sets, int width, int height, uint64_t seed) {
  SYMFM6D_CHECK(scenes >= 1 && view_sets >= 1, "WriteBenchDataset: scenes and view_sets must be ",
                ">= 1");
  render::SceneOptions options;
  options.width = width;
  options.height = height;
  options.view_sets = view_sets;
  options.Check();
  const std::vector<render::CatalogueObject> catalogue = render::BuiltinCatalogue();
  const render::SceneAssets assets = render::MakeSceneAssets(options, seed);
  std::filesystem::create_directories(dir);
  render::WriteBopModels(dir, catalogue);
  const render::BopWriteOptions write_options;
  render::WriteBopCameraJson(dir, options.Camera(), write_options.depth_scale);
  std::vector<double> seconds;
  for (int i = 0; i < scenes; ++i) {
    core::Timer timer;
    const render::SyntheticScene scene =
        render::GenerateScene(catalogue, assets, options, core::DeriveSeed(seed, i));
    render::WriteBopScene(dir, "train", i, scene, write_options);
    seconds.push_back(timer.ElapsedSeconds() / static_cast<double>(scene.views.size()));
  }
  return seconds;
}

data::Targets RandomTargets(int64_t points,
                            int64_t n_classes,
                            int64_t n_keypoints,
                            int64_t hypothesis_slots) {
  SYMFM6D_CHECK(points > 0 && n_classes >= 2 && n_keypoints > 0 && hypothesis_slots > 0,
                "RandomTargets: points, keypoints and slots must be > 0, n_classes >= 2");
  const int64_t n = points, k = n_keypoints, s = hypothesis_slots;
  data::Targets t;
  const torch::Tensor foreground = (torch::rand({1, n}) < 0.3).to(torch::kLong);
  t.labels =
      torch::randint(1, n_classes, {1, n}, torch::TensorOptions().dtype(torch::kLong)) * foreground;
  t.instances = t.labels - 1;  // One instance per class.
  t.kp_offsets = 0.05 * torch::randn({1, n, k, 3});
  t.ctr_offsets = 0.05 * torch::randn({1, n, 1, 3});
  t.sym_kp_offsets = 0.05 * torch::randn({1, n, s, k, 3});
  t.sym_ctr_offsets = 0.05 * torch::randn({1, n, s, 3});
  t.sym_valid = torch::rand({1, n, s}) < 0.3;
  t.sym_valid.select(2, 0).fill_(true);
  return t;
}

TrainStep::TrainStep(const models::ModelOptions& options, const torch::Device& device)
    : model_(models::CreateModel("symfm6d", options)) {
  model_->to(device);
  model_->train();
  std::vector<torch::Tensor> unique;
  std::unordered_set<const void*> seen;
  for (const torch::Tensor& p : model_->parameters()) {
    if (seen.insert(p.unsafeGetTensorImpl()).second) unique.push_back(p);
  }
  optimizer_ = std::make_unique<torch::optim::Adam>(unique, torch::optim::AdamOptions(1e-4));
}

void TrainStep::Run(const models::ModelInput& input, const data::Targets& targets) {
  optimizer_->zero_grad();
  const models::ModelOutput output = model_->forward(input);
  const losses::LossTerms terms = losses::ComputeLoss(output, targets, losses::LossOptions());
  terms.total.backward();
  optimizer_->step();
}

std::vector<BenchResult> TimeInterleaved(const std::vector<std::string>& names,
                                         const std::vector<std::function<void()>>& fns,
                                         int warmup,
                                         int runs) {
  SYMFM6D_CHECK(names.size() == fns.size() && runs >= 1 && warmup >= 0,
                "TimeInterleaved: one name per function, runs >= 1, warmup >= 0");
  std::vector<std::vector<double>> times(fns.size());
  std::vector<BenchResult> results(fns.size());
  for (int round = 0; round < warmup + runs; ++round) {
    for (size_t i = 0; i < fns.size(); ++i) {
      const auto start = std::chrono::steady_clock::now();
      fns[i]();
      const double ms =
          std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start)
              .count();
      if (round >= warmup) times[i].push_back(ms);
    }
  }
  // Memory afterwards, one untimed call per variant: trimming the heap between timed calls would
  // make the next call fault its pages in afresh (the apps keep freed memory for that reason).
  for (size_t i = 0; i < fns.size(); ++i) {
    results[i].start_rss_mib = BeginStageMemory();
    fns[i]();
    results[i].peak_rss_mib = StagePeakRssMiB();
    results[i].name = names[i];
    SetTimeStatistics(times[i], &results[i]);
  }
  return results;
}

double FitExponent(const std::vector<double>& x, const std::vector<double>& y) {
  double sx = 0, sy = 0, sxx = 0, sxy = 0;
  int n = 0;
  for (size_t i = 0; i < std::min(x.size(), y.size()); ++i) {
    if (!(x[i] > 0) || !(y[i] > 0)) continue;
    const double lx = std::log(x[i]), ly = std::log(y[i]);
    sx += lx, sy += ly, sxx += lx * lx, sxy += lx * ly;
    ++n;
  }
  const double denominator = n * sxx - sx * sx;
  if (n < 2 || denominator <= 0) return std::numeric_limits<double>::quiet_NaN();
  return (n * sxy - sx * sy) / denominator;
}

// ---------------------------------------------------------------------------------------------
// Cost curves

void CurvesOptions::Check() const {
  SYMFM6D_CHECK(!out_dir.empty(), "--curves: the output folder must not be empty");
  SYMFM6D_CHECK(!work_dir.empty(), "CurvesOptions.work_dir must not be empty");
  SYMFM6D_CHECK(threads >= 1 && runs >= 1 && network_runs >= 1,
                "--threads, --curve-runs and --network-runs must be >= 1");
  SYMFM6D_CHECK(!views.empty() && !points.empty(), "--curve-views and --curve-points must not be ",
                "empty");
  for (const int v : views) SYMFM6D_CHECK(v >= 1 && v <= 6, "--curve-views: 1..6, got ", v);
  for (const int p : points) SYMFM6D_CHECK(p >= 256, "--curve-points: >= 256, got ", p);
  SYMFM6D_CHECK(base_points >= 256, "--points-per-view must be >= 256, got ", base_points);
  SYMFM6D_CHECK(width >= 64 && height >= 64 && width % 8 == 0 && height % 8 == 0,
                "--width and --height must be multiples of 8 and >= 64");
  SYMFM6D_CHECK(object_fraction > 0 && object_fraction <= 1,
                "CurvesOptions.object_fraction must be in (0, 1]");
}

namespace {

struct CurvePoint {
  std::string sweep;  ///< "views" or "points".
  std::string stage;  ///< "preprocess", "forward", "pose".
  int views = 0, points_per_view = 0;
  int points_used = 0;  ///< Network: rounded to a multiple of 256; pose: the object's points.
  BenchResult result;
  /// Points per view actually used (multiples of 256; the pose stage's object takes a share).
  int points_used_per_view() const { return std::max(256, (points_per_view + 128) / 256 * 256); }
};

/// Nearest multiple of 256 (the network's four /4 sub-samplings), at least 256.
int NetworkPoints(int points) { return std::max(256, (points + 128) / 256 * 256); }

cv::Mat CurvePanels(const std::vector<CurvePoint>& points,
                    const std::string& sweep,
                    const std::vector<std::string>& stages,
                    const std::vector<std::string>& labels,
                    const nlohmann::json& fits) {
  io::LinePlot time_plot, memory_plot;
  const bool views = sweep == "views";
  time_plot.title = std::string("time relative to the first point, against ") +
                    (views ? "views" : "points per view");
  time_plot.x_label = views ? "views" : "points per view";
  time_plot.y_label = "time / time at the smallest size";
  memory_plot.title = "peak memory above the stage's start";
  memory_plot.x_label = time_plot.x_label;
  memory_plot.y_label = "MiB (log)";
  memory_plot.log_y = true;
  double x0 = 0, x1 = 0;
  for (size_t s = 0; s < stages.size(); ++s) {
    io::PlotSeries time_series, memory_series;
    const nlohmann::json& fit = fits[sweep][stages[s]];
    char name[160];
    std::snprintf(name, sizeof(name), "%s, k = %.2f", labels[s].c_str(),
                  fit.value("time_exponent", std::nan("")));
    time_series.name = name;
    std::snprintf(name, sizeof(name), "%s, k = %.2f", labels[s].c_str(),
                  fit.value("memory_exponent", std::nan("")));
    memory_series.name = name;
    double t0 = 0;
    for (const CurvePoint& p : points) {
      if (p.sweep != sweep || p.stage != stages[s]) continue;
      const double x = views ? p.views : p.points_used_per_view();
      if (t0 == 0) t0 = p.result.median_ms;
      if (x0 == 0) x0 = x;
      x1 = std::max(x1, x);
      time_series.x.push_back(x);
      time_series.y.push_back(p.result.median_ms / t0);
      memory_series.x.push_back(x);
      memory_series.y.push_back(p.result.peak_above_start_mib());
    }
    time_plot.series.push_back(time_series);
    memory_plot.series.push_back(memory_series);
  }
  io::PlotSeries linear;
  linear.name = "linear (x / x at the smallest size)";
  linear.colour_bgr = cv::Scalar(0, 0, 0);
  linear.x = {x0, x1};
  linear.y = {1.0, x0 > 0 ? x1 / x0 : 1.0};
  time_plot.series.push_back(linear);
  cv::Mat panels;
  cv::hconcat(io::RenderLinePlot(time_plot), io::RenderLinePlot(memory_plot), panels);
  return panels;
}

}  // namespace

void RunCurves(const CurvesOptions& o) {
  o.Check();
  namespace fs = std::filesystem;
  torch::set_num_threads(o.threads);
  at::globalContext().setFlushDenormal(true);
  const int max_views = *std::max_element(o.views.begin(), o.views.end());
  const int max_points =
      std::max(o.base_points, *std::max_element(o.points.begin(), o.points.end()));

  // Views from disk: one FixCam scene with enough views (3 per view set), read once.
  const std::string data_dir = (fs::path(o.work_dir) / "curves_bop").string();
  fs::remove_all(data_dir);
  WriteBenchDataset(data_dir, 1, (max_views + 2) / 3, o.width, o.height, o.seed);
  data::DatasetOptions dataset_options;
  dataset_options.dataset_dir = data_dir;
  dataset_options.num_views = max_views;
  dataset_options.sample.sampling.points_per_view = max_points;
  const data::MultiViewDataset dataset(dataset_options, data::LoadBopObjectModels(data_dir));
  std::vector<preprocess::ObjectTarget> objects;
  const std::vector<preprocess::ViewInput> all_views =
      dataset.ReadViews(dataset.Group(0, 0), &objects, o.seed);

  // The pose stage's votes: a box seen at 0.85 m, 10 % outliers.
  const Eigen::Matrix3Xd surface = geometry::SampleBoxSurface({0.10, 0.08, 0.14}, 20000, 1);
  const Eigen::Matrix3Xd keypoints = geometry::FarthestPointSample(surface, 8);
  const geometry::Rigid3d cam_from_obj(
      Eigen::AngleAxisd(0.9, Eigen::Vector3d(0.3, -1, 0.5).normalized()).toRotationMatrix(),
      Eigen::Vector3d(0.04, -0.06, 0.85));
  geometry::VoteSimulation simulation;
  simulation.noise_sigma = 0.008;

  const models::ModelOptions config = o.paper ? PaperConfig() : SmallConfig();
  const int net_width = o.paper ? 640 : 160, net_height = o.paper ? 480 : 120;
  models::PoseNet plain = models::CreateModel("symfm6d", config);
  plain->eval();
  models::PoseNet folded = models::FoldedForInference(plain);

  std::vector<CurvePoint> curve;
  const auto measure = [&](const std::string& sweep, int views, int points) {
    const std::vector<preprocess::ViewInput> group(all_views.begin(), all_views.begin() + views);
    preprocess::SampleOptions sample_options = dataset_options.sample;
    // Both the network and the point pyramid (four /4 sub-samplings) need multiples of 256.
    const int points_used = NetworkPoints(points);
    sample_options.sampling.points_per_view = points_used;
    CurvePoint p;
    p.sweep = sweep;
    p.views = views;
    p.points_per_view = points;
    // Preprocessing, one core (BuildSample starts no threads; symfm6d_bench sets OpenCV's to 1).
    std::mt19937_64 rng(o.seed);
    p.stage = "preprocess";
    p.points_used = points_used;
    p.result = TimeIt("preprocess", 1, o.runs,
                      [&] { preprocess::BuildSample(group, objects, sample_options, rng); });
    curve.push_back(p);
    // Forward pass, folded batch norm + buffer cache.
    p.stage = "forward";
    p.points_used = points_used;
    {
      const models::ModelInput input = models::RandomModelInput(
          1, views, net_height, net_width, p.points_used, config.knn(), config.point_features());
      torch::NoGradGuard no_grad;
      models::TrimCpuBufferCache();
      models::SetCpuBufferCache(true);
      p.result = TimeIt("forward", 1, o.network_runs, [&] { folded->forward(input); });
      models::SetCpuBufferCache(false);
      models::TrimCpuBufferCache();
    }
    curve.push_back(p);
    // Pose stage of one object holding `object_fraction` of the points.
    p.stage = "pose";
    p.points_used =
        std::max(50, static_cast<int>(std::lround(o.object_fraction * views * points_used)));
    const geometry::ObjectVotes votes = geometry::SimulateVotes(
        surface, cam_from_obj, keypoints, Eigen::Vector3d::Zero(), p.points_used, simulation, 2);
    p.result = TimeIt("pose", 1, 5 * o.runs,
                      [&] { geometry::VotePose(votes, keypoints, Eigen::Vector3d::Zero()); });
    curve.push_back(p);
    SYMFM6D_LOG_INFO(
        "curves: {} sweep, {} view(s), {} points/view: preprocess {:.1f} ms, "
        "forward {:.0f} ms, pose {:.2f} ms",
        sweep, views, points, curve[curve.size() - 3].result.median_ms,
        curve[curve.size() - 2].result.median_ms, curve.back().result.median_ms);
  };
  for (const int v : o.views) measure("views", v, o.base_points);
  for (const int p : o.points) measure("points", 1, p);

  // Fits and outputs.
  const std::vector<std::string> stages = {"preprocess", "forward", "pose"};
  const std::vector<std::string> labels = {"preprocessing (1 thread)",
                                           std::string("forward (") + (o.paper ? "paper" : "CPU") +
                                               " config, folded + cache, " +
                                               std::to_string(o.threads) + " threads)",
                                           "pose stage (1 thread)"};
  nlohmann::json fits;
  for (const std::string sweep : {"views", "points"}) {
    for (const std::string& stage : stages) {
      std::vector<double> x, t, m;
      for (const CurvePoint& p : curve) {
        if (p.sweep != sweep || p.stage != stage) continue;
        x.push_back(sweep == "views" ? p.views : p.points_used_per_view());
        t.push_back(p.result.median_ms);
        m.push_back(p.result.peak_above_start_mib());
      }
      fits[sweep][stage] = {{"time_exponent", FitExponent(x, t)},
                            {"memory_exponent", FitExponent(x, m)},
                            {"size_ratio", x.back() / x.front()},
                            {"time_ratio", t.back() / t.front()}};
    }
  }
  std::string csv =
      "sweep,stage,views,points_per_view,points_used,median_ms,p10_ms,p90_ms,runs,peak_rss_mib,"
      "peak_above_start_mib\n";
  char line[256];
  for (const CurvePoint& p : curve) {
    std::snprintf(line, sizeof(line), "%s,%s,%d,%d,%d,%.4f,%.4f,%.4f,%d,%.1f,%.1f\n",
                  p.sweep.c_str(), p.stage.c_str(), p.views, p.points_per_view, p.points_used,
                  p.result.median_ms, p.result.p10_ms, p.result.p90_ms, p.result.runs,
                  p.result.peak_rss_mib, p.result.peak_above_start_mib());
    csv += line;
  }
  const fs::path out(o.out_dir);
  WriteFileAtomic((out / "curves.csv").string(), csv);
  nlohmann::json summary;
  summary["machine"] = MachineJson(o.threads);
  summary["forward_config"] = o.paper ? "paper" : "cpu_small";
  summary["image"] = {net_width, net_height};
  summary["object_fraction"] = o.object_fraction;
  summary["fits"] = fits;
  WriteFileAtomic((out / "curves.json").string(), summary.dump(2) + "\n");
  for (const std::string sweep : {"views", "points"}) {
    io::WriteImageAtomic((out / ("curves_" + sweep + ".png")).string(),
                         CurvePanels(curve, sweep, stages, labels, fits));
  }
  std::printf(
      "cost curves (%s) in %s\n\n| sweep | stage | time exponent | t(max)/t(min) | size "
      "ratio | memory exponent |\n|---|---|---:|---:|---:|---:|\n",
      MachineDescription().c_str(), o.out_dir.c_str());
  for (const std::string sweep : {"views", "points"}) {
    for (const std::string& stage : stages) {
      const nlohmann::json& f = fits[sweep][stage];
      std::printf("| %s | %s | %.2f | %.2f | %.0f | %.2f |\n", sweep.c_str(), stage.c_str(),
                  f["time_exponent"].get<double>(), f["time_ratio"].get<double>(),
                  f["size_ratio"].get<double>(), f["memory_exponent"].get<double>());
    }
  }
  fs::remove_all(data_dir);
}

}  // namespace symfm6d::apps::bench
