// symfm6d_bench: timings of the stages that exist so far, as one table (Markdown) and JSON.
//
//   symfm6d_bench [--runs 50] [--json bench.json] [--points 5000] [--model-points 2600]
//
// Stages: the pose stage per object (mean shift on the centre votes, 8 keypoint clusterings,
// least-squares fit), mean shift alone, ADD-S through the KD-tree, ADD, and the preprocessing of a
// full-size 1- and 3-view sample (synthetic table scene). All single-threaded.
//
// Network forward pass (torch::set_num_threads(--threads), default 2; denormals flushed with
// at::globalContext().setFlushDenormal(true); no_grad, eval mode, random inputs from
// models::RandomModelInput, default-initialised weights): the small CPU configuration
// (configs/model/cpu_small.yaml, 120x160, 1,280 points/view) and the paper configuration
// (ResNet-34, 480x640, 12,800 points/view; skip with --skip-paper), 1 and 3 views, the plain eval
// path, the folded inference path (models::FoldedForInference), and the folded path with the CPU
// buffer cache (models::SetCpuBufferCache), timed interleaved. Peak RSS
// is the process peak so far (configurations run from small to large).
#include "symfm6d/core/logging.h"
#include "symfm6d/eval/pose_error.h"
#include "symfm6d/geometry/mean_shift.h"
#include "symfm6d/geometry/synthetic.h"
#include "symfm6d/geometry/voting.h"
#include "symfm6d/models/network.h"
#include "symfm6d/preprocess/sample_builder.h"
#include "symfm6d/tensor/tensor.h"

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <functional>
#include <iostream>

#include "apps/common/app.h"
#include "apps/common/bench_util.h"

namespace symfm6d::apps {
namespace {

// A synthetic full-size view: a table plane seen from `position` with a box on it and holes.
preprocess::ViewInput SyntheticView(const geometry::Rigid3d& world_from_cam,
                                    int width,
                                    int height,
                                    uint64_t seed) {
  preprocess::ViewInput view;
  view.camera = geometry::YcbCameraK1().Scaled(width / 640.0);
  view.world_from_cam = world_from_cam;
  view.depth = cv::Mat(height, width, CV_32F, cv::Scalar(0.f));
  view.rgb = cv::Mat(height, width, CV_8UC3);
  view.object_index = cv::Mat(height, width, CV_32S, cv::Scalar(-1));
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<float> unit(0.f, 1.f);
  const geometry::Rigid3d cam_from_world = world_from_cam.Inverse();
  const Eigen::Vector3d origin = world_from_cam.translation();
  for (int v = 0; v < height; ++v) {
    for (int u = 0; u < width; ++u) {
      const Eigen::Vector3d ray = world_from_cam.rotation() * view.camera.BackProject(u, v, 1.0);
      if (ray.z() >= 0) continue;
      const double lambda = -origin.z() / ray.z();  // Table z = 0; a 10 cm box at the centre.
      Eigen::Vector3d hit = origin + lambda * ray;
      int object = -1;
      const double box_lambda = (0.1 - origin.z()) / ray.z();
      const Eigen::Vector3d box_hit = origin + box_lambda * ray;
      if (std::abs(box_hit.x()) < 0.05 && std::abs(box_hit.y()) < 0.05) {
        hit = box_hit;
        object = 0;
      }
      const float z = static_cast<float>((cam_from_world * hit).z());
      if (unit(rng) < 0.05f) continue;  // Missing depth.
      view.depth.at<float>(v, u) = z;
      view.object_index.at<int32_t>(v, u) = object;
      view.rgb.at<cv::Vec3b>(v, u) =
          cv::Vec3b(static_cast<uint8_t>(255 * unit(rng)), 128, object < 0 ? 60 : 200);
    }
  }
  return view;
}

geometry::Rigid3d LookAtOrigin(const Eigen::Vector3d& position) {
  const Eigen::Vector3d z = (-position).normalized();
  const Eigen::Vector3d x = Eigen::Vector3d::UnitZ().cross(z).normalized();
  Eigen::Matrix3d R;
  R << x, z.cross(x), z;
  return geometry::Rigid3d(R, position);
}

struct BenchFlags {
  int runs = 50;
  int warmup = 3;
  int points = 5000;
  int model_points = 2600;
  int exact_points = 2000;
  int width = 640, height = 480, points_per_view = 12800;
  int network_runs = 2;
  // ~30 s per plain pass: the 3-view paper configuration runs without warm-up rounds (the
  // buffer-cache variant gets one untimed pass), which keeps the default run near 3 minutes.
  int paper_3view_runs = 1;
  int network_warmup = 1;
  int threads = 2;
  bool skip_paper = false;
  bool skip_network = false;
  bool channels_last = false;
  std::string json_path;
};

/// Runs every fn once per round (warm-up rounds untimed), interleaved, so that machine noise
/// hits all variants alike. One result per fn.
std::vector<BenchResult> TimeInterleaved(const std::vector<std::string>& names,
                                         const std::vector<std::function<void()>>& fns,
                                         int warmup,
                                         int runs) {
  std::vector<std::vector<double>> times(fns.size());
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
  std::vector<BenchResult> results;
  for (size_t i = 0; i < fns.size(); ++i) {
    std::vector<double> t = times[i];
    std::sort(t.begin(), t.end());
    const auto quantile = [&](double q) {
      const double position = q * static_cast<double>(t.size() - 1);
      const size_t lo = static_cast<size_t>(position), hi = std::min(lo + 1, t.size() - 1);
      return t[lo] + (position - static_cast<double>(lo)) * (t[hi] - t[lo]);
    };
    BenchResult r;
    r.name = names[i];
    r.runs = runs;
    r.median_ms = quantile(0.5);
    r.p10_ms = quantile(0.1);
    r.p90_ms = quantile(0.9);
    r.min_ms = t.front();
    r.peak_rss_mib = PeakRssMiB();
    results.push_back(r);
  }
  return results;
}

/// Forward-pass timings of one configuration: plain eval path, folded path (and folded +
/// channels_last when asked), interleaved.
void BenchNetwork(const std::string& label,
                  const models::ModelOptions& options,
                  int views,
                  int height,
                  int width,
                  int points_per_view,
                  double reference_ms,
                  int warmup,
                  int runs,
                  const BenchFlags& flags,
                  std::vector<BenchResult>* results) {
  models::PoseNet plain = models::CreateModel("symfm6d", options);
  plain->eval();
  models::PoseNet folded = models::FoldedForInference(plain);
  models::PoseNet folded_cl{nullptr};
  if (flags.channels_last) {
    folded_cl = models::FoldedForInference(
        plain, models::InferenceOptions().cnn_memory_format(torch::MemoryFormat::ChannelsLast));
  }
  const models::ModelInput input = models::RandomModelInput(
      1, views, height, width, points_per_view, options.knn(), options.point_features());
  torch::NoGradGuard no_grad;
  const std::string what = label + ", " + std::to_string(views) + " view(s) " +
                           std::to_string(width) + "x" + std::to_string(height) + ", " +
                           std::to_string(points_per_view) + " points/view";
  std::vector<std::string> names = {"forward " + what + ", plain eval",
                                    "forward " + what + ", BN folded"};
  models::ModelOutput folded_out, cached_out;
  std::vector<std::function<void()>> fns = {[&] { plain->forward(input); },
                                            [&] { folded_out = folded->forward(input); }};
  names.push_back("forward " + what + ", BN folded + buffer cache");
  fns.push_back([&] {
    models::SetCpuBufferCache(true);
    cached_out = folded->forward(input);
    models::SetCpuBufferCache(false);
  });
  if (folded_cl) {
    names.push_back("forward " + what + ", BN folded + channels_last");
    fns.push_back([&] { folded_cl->forward(input); });
  }
  // Without warm-up rounds the cache still gets one untimed pass (it is what it is for).
  if (warmup == 0) fns[2]();
  std::vector<BenchResult> timed = TimeInterleaved(names, fns, warmup, runs);
  // The cache must not change a single value: the last folded and cached outputs.
  const double cache_diff =
      (cached_out.seg_logits - folded_out.seg_logits).abs().max().item<double>() +
      (cached_out.kp_offsets - folded_out.kp_offsets).abs().max().item<double>() +
      (cached_out.ctr_offsets - folded_out.ctr_offsets).abs().max().item<double>();
  folded_out = cached_out = models::ModelOutput();
  char note[256];
  for (size_t i = 0; i < timed.size(); ++i) {
    std::snprintf(note, sizeof(note), "%d threads, denormals flushed; %.2fx plain", flags.threads,
                  timed[i].median_ms / timed[0].median_ms);
    timed[i].note = note;
    if (names[i].find("buffer cache") != std::string::npos) {
      std::snprintf(note, sizeof(note), "; outputs differ from folded by %g", cache_diff);
      timed[i].note += note;
    }
    if (reference_ms > 0) {
      std::snprintf(note, sizeof(note), "; %.2fx the reference's %.1f s",
                    timed[i].median_ms / reference_ms, reference_ms / 1000.0);
      timed[i].note += note;
    }
    results->push_back(timed[i]);
  }
  models::TrimCpuBufferCache();
}

void RunBench(const CommonFlags& common, const BenchFlags& flags) {
  core::SetLogLevel(core::ParseLogLevel(common.log_level));
  tensor::ParseDevice(common.device);  // The stages benchmarked here run on the CPU.
  tensor::SeedEverything(common.seed);
  SYMFM6D_CHECK(flags.points >= 10 && flags.model_points >= 10 && flags.exact_points >= 10,
                "--points, --model-points and --exact-points must be >= 10");
  SYMFM6D_CHECK(flags.runs >= 1, "--runs must be >= 1");

  const Eigen::Matrix3Xd surface = geometry::SampleBoxSurface({0.10, 0.08, 0.14}, 20000, 1);
  const Eigen::Matrix3Xd keypoints = geometry::FarthestPointSample(surface, 8);
  const Eigen::Vector3d centre = Eigen::Vector3d::Zero();
  const geometry::Rigid3d cam_from_obj(
      Eigen::AngleAxisd(0.9, Eigen::Vector3d(0.3, -1, 0.5).normalized()).toRotationMatrix(),
      Eigen::Vector3d(0.04, -0.06, 0.85));
  geometry::VoteSimulation noisy;
  noisy.noise_sigma = 0.008;
  noisy.outlier_fraction = 0.1;
  geometry::VoteSimulation clean = noisy;
  clean.outlier_fraction = 0.0;
  const geometry::ObjectVotes noisy_votes =
      geometry::SimulateVotes(surface, cam_from_obj, keypoints, centre, flags.points, noisy, 2);
  const geometry::ObjectVotes clean_votes =
      geometry::SimulateVotes(surface, cam_from_obj, keypoints, centre, flags.points, clean, 3);

  std::vector<BenchResult> results;
  geometry::VotingResult last;
  results.push_back(
      TimeIt("pose stage per object, " + std::to_string(flags.points) + " points, 10% outliers",
             flags.warmup, flags.runs,
             [&] { last = geometry::VotePose(noisy_votes, keypoints, centre); }));
  char note[256];
  std::snprintf(
      note, sizeof(note), "pose error %.2f mm, %.2f deg",
      1e3 * (last.cam_from_obj.translation() - cam_from_obj.translation()).norm(),
      geometry::RotationAngleDegrees(last.cam_from_obj.rotation(), cam_from_obj.rotation()));
  results.back().note = note;
  results.push_back(
      TimeIt("pose stage per object, " + std::to_string(flags.points) + " points, no outliers",
             flags.warmup, flags.runs,
             [&] { last = geometry::VotePose(clean_votes, keypoints, centre); }));
  const Eigen::Matrix3Xf centre_votes = noisy_votes.points - noisy_votes.centre_offsets;
  results.push_back(TimeIt("mean shift, " + std::to_string(flags.points) + " centre votes",
                           flags.warmup, flags.runs, [&] { geometry::MeanShift(centre_votes); }));

  // Accuracy against the exact O(N²) method on a subset (the exact one is too slow at full size).
  const Eigen::Matrix3Xf subset =
      centre_votes.leftCols(std::min<int>(flags.exact_points, flags.points));
  geometry::MeanShiftResult exact;
  results.push_back(TimeIt("exact O(N^2) mean shift, " + std::to_string(subset.cols()) + " votes",
                           0, 1, [&] { exact = geometry::MeanShiftExact(subset); }));
  const geometry::MeanShiftResult fast = geometry::MeanShift(subset);
  std::snprintf(note, sizeof(note), "fast mode %.4f mm from exact",
                1e3 * (fast.modes[0].position - exact.modes[0].position).norm());
  results.back().note = note;

  const Eigen::Matrix3Xd model =
      geometry::SampleBoxSurface({0.16, 0.21, 0.07}, flags.model_points, 4);
  const eval::AddSEvaluator evaluator(model);
  const geometry::Rigid3d estimate(
      Eigen::AngleAxisd(0.05, Eigen::Vector3d::UnitY()).toRotationMatrix() *
          cam_from_obj.rotation(),
      cam_from_obj.translation() + Eigen::Vector3d(0.004, 0, -0.003));
  double value = 0;
  results.push_back(TimeIt("ADD-S, " + std::to_string(flags.model_points) + " points, tree reused",
                           flags.warmup, flags.runs,
                           [&] { value = evaluator.AddS(estimate, cam_from_obj); }));
  results.push_back(
      TimeIt("ADD-S, " + std::to_string(flags.model_points) + " points, with tree build",
             flags.warmup, flags.runs, [&] { value = eval::AddS(model, estimate, cam_from_obj); }));
  results.push_back(TimeIt("ADD, " + std::to_string(flags.model_points) + " points", flags.warmup,
                           flags.runs, [&] { value = eval::Add(model, estimate, cam_from_obj); }));

  // Preprocessing of one full-size multi-view sample (hole filling, normals, sampling, pyramid,
  // fusion indices, targets), one core.
  const std::vector<Eigen::Vector3d> positions = {
      {0.6, 0, 0.6}, {-0.3, 0.5, 0.6}, {-0.3, -0.5, 0.6}};
  std::vector<preprocess::ViewInput> views;
  for (size_t v = 0; v < positions.size(); ++v) {
    views.push_back(SyntheticView(LookAtOrigin(positions[v]), flags.width, flags.height, 10 + v));
  }
  preprocess::ObjectTarget box;
  box.class_id = 2;
  box.cam0_from_obj = views[0].world_from_cam.Inverse() *
                      geometry::Rigid3d(Eigen::Matrix3d::Identity(), Eigen::Vector3d(0, 0, 0.05));
  box.keypoints_in_obj =
      geometry::FarthestPointSample(geometry::SampleBoxSurface({0.1, 0.1, 0.1}, 2000, 5), 8);
  preprocess::SampleOptions sample_options;
  sample_options.sampling.points_per_view = flags.points_per_view;
  const int preprocess_runs = std::max(1, flags.runs / 10);
  for (int num_views : {1, 3}) {
    const std::vector<preprocess::ViewInput> group(views.begin(), views.begin() + num_views);
    std::mt19937_64 rng(1);
    results.push_back(TimeIt("preprocess, " + std::to_string(num_views) + " view(s) " +
                                 std::to_string(flags.width) + "x" + std::to_string(flags.height) +
                                 ", " + std::to_string(flags.points_per_view) + " points/view",
                             1, preprocess_runs,
                             [&] { preprocess::BuildSample(group, {box}, sample_options, rng); }));
  }
  results.push_back(TimeIt("  of which depth filling, 1 view", 1, preprocess_runs,
                           [&] { preprocess::FillDepthMultiscale(views[0].depth); }));
  const cv::Mat depth_mm = views[0].depth * 1000.0;
  results.push_back(TimeIt("  of which normals, 1 view", 1, preprocess_runs,
                           [&] { preprocess::ComputeNormals(depth_mm, views[0].camera); }));

  if (!flags.skip_network) {
    SYMFM6D_CHECK(flags.network_runs >= 1 && flags.paper_3view_runs >= 1 &&
                      flags.network_warmup >= 0 && flags.threads >= 1,
                  "--network-runs, --paper-3view-runs and --threads must be >= 1, "
                  "--network-warmup >= 0");
    torch::set_num_threads(flags.threads);
    at::globalContext().setFlushDenormal(true);
    // configs/model/cpu_small.yaml.
    const models::ModelOptions small =
        models::ModelOptions().resnet_depth(18).randla_widths({16, 32, 64, 128}).head_width(64);
    for (int views : {1, 3})
      BenchNetwork("small", small, views, 120, 160, 1280, 0, flags.network_warmup,
                   flags.network_runs, flags, &results);
    if (!flags.skip_paper) {
      const models::ModelOptions paper;  // configs/model/paper.yaml.
      // Reference (Python, same LibTorch, 2 threads): 5.6 s for 1 view, 27.1 s for 3 views.
      BenchNetwork("paper", paper, 1, 480, 640, 12800, 5600, flags.network_warmup,
                   flags.network_runs, flags, &results);
      BenchNetwork("paper", paper, 3, 480, 640, 12800, 27100, /*warmup=*/0, flags.paper_3view_runs,
                   flags, &results);
    }
  }

  std::printf("symfm6d_bench on %s\n\n%s", MachineDescription().c_str(),
              FormatBenchTable(results).c_str());
  if (!flags.json_path.empty()) {
    WriteFileAtomic(flags.json_path, BenchJson(results).dump(2) + "\n");
    SYMFM6D_LOG_INFO("wrote {}", flags.json_path);
  }
}

}  // namespace
}  // namespace symfm6d::apps

int main(int argc, char** argv) {
  using namespace symfm6d::apps;
  CLI::App app("symfm6d_bench: timings of the pose stage and the metrics (one table, JSON)");
  CommonFlags common;
  BenchFlags flags;
  common.Add(&app);
  app.add_option("--runs", flags.runs, "timed runs per benchmark")->capture_default_str();
  app.add_option("--warmup", flags.warmup, "untimed runs first")->capture_default_str();
  app.add_option("--points", flags.points, "foreground points of the object")
      ->capture_default_str();
  app.add_option("--model-points", flags.model_points, "model points for ADD(-S)")
      ->capture_default_str();
  app.add_option("--exact-points", flags.exact_points, "votes for the exact mean-shift check")
      ->capture_default_str();
  app.add_option("--width", flags.width, "image width of the preprocessing benchmark")
      ->capture_default_str();
  app.add_option("--height", flags.height, "image height of the preprocessing benchmark")
      ->capture_default_str();
  app.add_option("--points-per-view", flags.points_per_view, "points per view (multiple of 256)")
      ->capture_default_str();
  app.add_option("--network-runs", flags.network_runs, "timed forward passes per network variant")
      ->capture_default_str();
  app.add_option("--paper-3view-runs", flags.paper_3view_runs,
                 "timed forward passes per variant of the 3-view paper configuration")
      ->capture_default_str();
  app.add_option("--network-warmup", flags.network_warmup, "untimed forward passes first")
      ->capture_default_str();
  app.add_option("--threads", flags.threads, "torch threads of the network benchmarks")
      ->capture_default_str();
  app.add_flag("--skip-paper", flags.skip_paper,
               "skip the paper-size network benchmarks (480x640, 12,800 points/view)");
  app.add_flag("--skip-network", flags.skip_network, "skip every network benchmark");
  app.add_flag("--channels-last", flags.channels_last,
               "also time the folded path with the image stream in channels_last");
  app.add_option("--json", flags.json_path, "also write the results as JSON here");
  return RunApp(&app, argc, argv, [&] { RunBench(common, flags); });
}
