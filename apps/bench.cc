// symfm6d_bench: every stage of the pipeline timed in one table (Markdown and JSON), the
// network's FLOP count against the machine's own ceiling, and cost curves.
//
//   symfm6d_bench [--json bench.json] [--skip-paper] [--skip-paper-train] [--profile]
//   symfm6d_bench --curves out/curves/ [--curves-cpu-config]
//
// Table (median, p10/p90 and min of repeated runs after warm-up; peak memory of each stage: the
// heap is trimmed and the kernel's peak-RSS counter reset before the stage, VmHWM read after;
// variants timed interleaved get one more untimed call each for that, after their timing):
//  - pose stage per object (mean shift on the centre votes, 8 keypoint clusterings, least-squares
//    fit), mean shift alone, the exact O(N²) mean shift for contrast, ADD-S / ADD per object;
//  - preprocessing of a full-size synthetic 1- and 3-view sample (in memory), one core (OpenCV
//    is set to one thread for the whole benchmark);
//  - scene generation: GenerateScene + WriteBopScene of 640×480 FixCam scenes of the built-in
//    catalogue into a temporary BOP dataset, per view, one thread;
//  - loading + preprocessing per sample from those files (data::MultiViewDataset::Get: image
//    decoding, hole filling, normals, sampling, pyramid, fusion indices, targets), 1 and 3 views;
//  - the machine's ceiling through the same LibTorch: a float32 N×N matmul and a 3×3
//    convolution (256 channels, 120×160), --threads threads;
//  - network forward (torch::set_num_threads(--threads), denormals flushed, no_grad, random
//    inputs from models::RandomModelInput, default-initialised weights): the CPU configuration
//    (configs/model/cpu_small.yaml, 160×120, 1,280 points/view) and the paper configuration
//    (ResNet-34, 640×480, 12,800 points/view), 1, 3 and 5 views: plain eval, BN folded
//    (models::FoldedForInference), folded + CPU buffer cache (models::SetCpuBufferCache); 5
//    views of the paper configuration folded + cache only. Each row's note gives its FLOPs
//    (tensor::OpRecorder: every convolution and matrix product with its actual shapes, 1 MAC =
//    2 FLOP) and the achieved GFLOP/s as a fraction of the convolution ceiling;
//  - one training step (zero_grad, forward in training mode, losses::ComputeLoss, backward,
//    Adam step), batch 1, one view: CPU and paper configurations, without and with the buffer
//    cache. --profile prints the ops with the most self time of one step; --compare-order adds
//    variants with the PSP blocks in the reference's order of operations (before/after).
// --curves DIR instead times preprocessing, the forward pass and the pose stage against the
// number of views and of points per view (bench_stages.h: RunCurves).
// --device cuda[:N] runs the ceiling, forward and training-step rows on that GPU (inputs and
// weights on the device, torch::cuda::synchronize after every timed call; the buffer-cache
// variants, CPU-only, are left out); the other rows stay CPU work.
#include "symfm6d/core/logging.h"
#include "symfm6d/core/timer.h"
#include "symfm6d/data/dataset.h"
#include "symfm6d/eval/pose_error.h"
#include "symfm6d/geometry/mean_shift.h"
#include "symfm6d/geometry/synthetic.h"
#include "symfm6d/geometry/voting.h"
#include "symfm6d/models/network.h"
#include "symfm6d/preprocess/sample_builder.h"
#include "symfm6d/tensor/autocast.h"
#include "symfm6d/tensor/op_counter.h"
#include "symfm6d/tensor/tensor.h"

#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <functional>
#include <iostream>
#include <optional>

#include "apps/bench_stages.h"
#include "apps/common/app.h"
#include "apps/common/bench_util.h"
#include <unistd.h>

namespace symfm6d::apps {
namespace {

using bench::TimeInterleaved;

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
  // ~30 s per plain pass: the 3-view paper configuration runs without warm-up rounds, and 5
  // views only folded + cached (one untimed counting pass warms the cache).
  int paper_3view_runs = 1;
  int paper_5view_runs = 1;
  std::vector<int> paper_views = {1, 3, 5};  ///< View counts of the paper forward benchmarks.
  int small_width = 160, small_height = 120, small_points = 1280;  ///< The CPU configuration's.
  int network_warmup = 1;
  int threads = 2;
  bool skip_paper = false;
  bool skip_paper_train = false;
  bool skip_network = false;
  bool skip_train = false;
  bool skip_generation = false;
  bool channels_last = false;
  bool compare_order = false;  ///< Also time the reference order of the PSP blocks.
  int scene_runs = 5;  ///< Scenes generated (3 views each); also the dataset of the load stage.
  int gen_width = 640, gen_height = 480;
  int load_runs = 5;
  int train_runs = 2;
  int ceiling_matmul = 4096;
  int ceiling_channels = 256, ceiling_height = 120, ceiling_width = 160;
  int ceiling_runs = 3;
  /// --device: the network, training-step and ceiling benchmarks run here (the other stages are
  /// CPU work by nature); CUDA timings synchronise the device after every call.
  torch::Device device = torch::kCPU;
  /// --amp: the network and training-step benchmarks under bfloat16 autocast (CUDA only).
  bool amp = false;
  bool profile = false;
  int profile_top = 25;
  std::string json_path;
  std::string work_dir;
  // Cost curves.
  std::string curves_dir;
  bool curves_cpu_config = false;
  int curve_runs = 3;
  std::vector<int> curve_views = {1, 2, 3, 4, 5};
  std::vector<int> curve_points = {1600, 3200, 6400, 12800, 25600};
};

/// The machine's own limits through this LibTorch, GFLOP/s.
struct Ceiling {
  double matmul_gflops = 0;
  double conv_gflops = 0;  ///< The faster of the contiguous and channels_last convolutions.
};

std::string Format(const char* format, double a, double b = 0, double c = 0) {
  char text[256];
  std::snprintf(text, sizeof(text), format, a, b, c);
  return text;
}

/// Waits for the device's queued work (CUDA); nothing on the CPU.
void Synchronize(const torch::Device& device) {
  if (device.is_cuda()) torch::cuda::synchronize(device.index());
}

/// "2 threads" on the CPU, "cuda:0" or "cuda:0, bf16 autocast" on a GPU.
std::string Where(const BenchFlags& flags) {
  if (flags.device.is_cpu()) return std::to_string(flags.threads) + " threads";
  return flags.device.str() + (flags.amp ? ", bf16 autocast" : "");
}

Ceiling MeasureCeiling(const BenchFlags& flags, std::vector<BenchResult>* results) {
  torch::NoGradGuard no_grad;
  Ceiling ceiling;
  const int64_t n = flags.ceiling_matmul;
  const torch::TensorOptions on = torch::TensorOptions().device(flags.device);
  const torch::Tensor a = torch::randn({n, n}, on), b = torch::randn({n, n}, on);
  torch::Tensor product = torch::empty({n, n}, on);
  BenchResult r = TimeIt("ceiling: float32 matmul " + std::to_string(n) + "x" + std::to_string(n) +
                             ", " + Where(flags),
                         1, flags.ceiling_runs, [&] {
                           torch::mm_out(product, a, b);
                           Synchronize(flags.device);
                         });
  ceiling.matmul_gflops = 2.0 * static_cast<double>(n * n * n) / (r.median_ms * 1e6);
  r.note = Format("%.1f GFLOP/s (%.1f GFLOP per product)", ceiling.matmul_gflops,
                  2e-9 * static_cast<double>(n * n * n));
  results->push_back(r);
  const int64_t c = flags.ceiling_channels, h = flags.ceiling_height, w = flags.ceiling_width;
  const double conv_flop = 2.0 * static_cast<double>(c * c * 9 * h * w);
  for (const bool channels_last : {false, true}) {
    const auto format =
        channels_last ? torch::MemoryFormat::ChannelsLast : torch::MemoryFormat::Contiguous;
    const torch::Tensor x = torch::randn({1, c, h, w}, on).contiguous(format);
    const torch::Tensor weight = torch::randn({c, c, 3, 3}, on).contiguous(format);
    r = TimeIt("ceiling: 3x3 convolution " + std::to_string(c) + "->" + std::to_string(c) +
                   " channels, " + std::to_string(w) + "x" + std::to_string(h) +
                   (channels_last ? ", channels_last" : "") + ", " + Where(flags),
               1, flags.ceiling_runs, [&] {
                 torch::conv2d(x, weight, {}, 1, 1);
                 Synchronize(flags.device);
               });
    const double gflops = conv_flop / (r.median_ms * 1e6);
    ceiling.conv_gflops = std::max(ceiling.conv_gflops, gflops);
    r.note = Format("%.1f GFLOP/s (%.1f GFLOP per convolution)", gflops, 1e-9 * conv_flop);
    results->push_back(r);
  }
  return ceiling;
}

std::string AchievedNote(int64_t macs, double ms, const Ceiling& ceiling) {
  const double gflop = 2e-9 * static_cast<double>(macs), gflops = gflop / (ms * 1e-3);
  std::string note = Format("%.1f GFLOP, %.1f GFLOP/s", gflop, gflops);
  if (ceiling.conv_gflops > 0) {
    note += Format(" = %.0f%% of the conv ceiling", 100.0 * gflops / ceiling.conv_gflops);
  }
  return note;
}

void PrintProfile(const std::string& what, const std::vector<tensor::OpStats>& stats, int top) {
  double total = 0;
  for (const tensor::OpStats& s : stats) total += s.self_ms;
  std::printf("\nProfile of %s: ops by self time (%.0f ms in ops in all)\n\n", what.c_str(), total);
  std::printf("| op | calls | self ms | share | GFLOP |\n|---|---:|---:|---:|---:|\n");
  for (int i = 0; i < std::min<int>(top, static_cast<int>(stats.size())); ++i) {
    std::printf("| %s | %lld | %.1f | %.1f%% | %.1f |\n", stats[i].name.c_str(),
                static_cast<long long>(stats[i].calls), stats[i].self_ms,
                total > 0 ? 100.0 * stats[i].self_ms / total : 0.0,
                2e-9 * static_cast<double>(stats[i].macs));
  }
}

/// Forward-pass timings of one configuration, interleaved: plain eval, folded, folded + buffer
/// cache (only the last when !all_variants), folded + channels_last when asked. One untimed
/// folded + cached pass first counts the FLOPs and fills the cache.
void BenchNetwork(const std::string& label,
                  const models::ModelOptions& options,
                  int views,
                  int height,
                  int width,
                  int points_per_view,
                  double reference_ms,
                  int warmup,
                  int runs,
                  bool all_variants,
                  const BenchFlags& flags,
                  const Ceiling& ceiling,
                  std::vector<BenchResult>* results,
                  nlohmann::json* flops) {
  models::PoseNet plain = models::CreateModel("symfm6d", options);
  plain->eval();
  models::PoseNet folded = models::FoldedForInference(plain);
  models::PoseNet folded_cl{nullptr};
  if (flags.channels_last) {
    folded_cl = models::FoldedForInference(
        plain, models::InferenceOptions().cnn_memory_format(torch::MemoryFormat::ChannelsLast));
    folded_cl->to(flags.device);
  }
  plain->to(flags.device);
  folded->to(flags.device);
  const models::ModelInput input =
      models::RandomModelInput(1, views, height, width, points_per_view, options.knn(),
                               options.point_features())
          .To(flags.device);
  // The buffer cache keeps CPU buffers; on a GPU its variants are left out.
  const bool cache = flags.device.is_cpu();
  torch::NoGradGuard no_grad;
  int64_t macs = 0, reference_macs = 0;
  {
    models::SetCpuBufferCache(true);
    tensor::OpRecorder recorder;
    folded->forward(input);
    macs = recorder.macs();
    models::SetCpuBufferCache(false);
  }
  nlohmann::json& entry = (*flops)[label][std::to_string(views) + "_views"];
  entry = {{"macs", macs},
           {"gflop", 2e-9 * static_cast<double>(macs)},
           {"gflop_per_view", 2e-9 * static_cast<double>(macs) / views},
           {"image", {width, height}},
           {"points_per_view", points_per_view}};
  if (flags.compare_order) {
    folded->set_reordered_upsampling(false);
    tensor::OpRecorder recorder;
    folded->forward(input);
    folded->set_reordered_upsampling(true);
    reference_macs = recorder.macs();
    entry["gflop_reference_order"] = 2e-9 * static_cast<double>(reference_macs);
  }
  const std::string what = label + ", " + std::to_string(views) + " view(s) " +
                           std::to_string(width) + "x" + std::to_string(height) + ", " +
                           std::to_string(points_per_view) + " points/view";
  std::vector<std::string> names;
  std::vector<std::function<void()>> fns;
  models::ModelOutput folded_out, cached_out;
  if (all_variants) {
    names.push_back("forward " + what + ", plain eval");
    fns.push_back([&] { plain->forward(input); });
    names.push_back("forward " + what + ", BN folded");
    fns.push_back([&] { folded_out = folded->forward(input); });
  }
  if (cache) {
    names.push_back("forward " + what + ", BN folded + buffer cache");
    fns.push_back([&] {
      models::SetCpuBufferCache(true);
      cached_out = folded->forward(input);
      models::SetCpuBufferCache(false);
    });
  } else if (!all_variants) {
    names.push_back("forward " + what + ", BN folded");
    fns.push_back([&] { folded->forward(input); });
  }
  if (flags.compare_order && cache) {
    names.push_back("forward " + what + ", BN folded + buffer cache, reference PSP order");
    fns.push_back([&] {
      models::SetCpuBufferCache(true);
      folded->set_reordered_upsampling(false);
      folded->forward(input);
      folded->set_reordered_upsampling(true);
      models::SetCpuBufferCache(false);
    });
  }
  if (folded_cl) {
    names.push_back("forward " + what + ", BN folded + channels_last");
    fns.push_back([&] { folded_cl->forward(input); });
  }
  for (std::function<void()>& fn : fns) {
    fn = [fn, &flags] {
      fn();
      Synchronize(flags.device);
    };
  }
  std::vector<BenchResult> timed = TimeInterleaved(names, fns, warmup, runs);
  double cache_diff = -1;
  if (all_variants && cache) {
    // The cache must not change a single value: the last folded and cached outputs.
    cache_diff = (cached_out.seg_logits - folded_out.seg_logits).abs().max().item<double>() +
                 (cached_out.kp_offsets - folded_out.kp_offsets).abs().max().item<double>() +
                 (cached_out.ctr_offsets - folded_out.ctr_offsets).abs().max().item<double>();
  }
  folded_out = cached_out = models::ModelOutput();
  for (size_t i = 0; i < timed.size(); ++i) {
    const bool reference_order = names[i].find("reference PSP order") != std::string::npos;
    timed[i].note =
        Where(flags) + "; " +
        AchievedNote(reference_order ? reference_macs : macs, timed[i].median_ms, ceiling);
    if (all_variants)
      timed[i].note += Format("; %.2fx plain", timed[i].median_ms / timed[0].median_ms);
    if (names[i].find("buffer cache") != std::string::npos && cache_diff >= 0) {
      timed[i].note += Format("; outputs differ from folded by %g", cache_diff);
    }
    if (reference_ms > 0) {
      timed[i].note += Format("; %.2fx the reference's %.1f s", timed[i].median_ms / reference_ms,
                              reference_ms / 1000.0);
    }
    results->push_back(timed[i]);
  }
  models::TrimCpuBufferCache();
}

/// Training-step timings (batch 1, one view), without and with the buffer cache, interleaved,
/// after one untimed step that counts the FLOPs (and profiles with --profile).
void BenchTrain(const std::string& label,
                const models::ModelOptions& options,
                int height,
                int width,
                int points_per_view,
                double reference_ms,
                const BenchFlags& flags,
                const Ceiling& ceiling,
                std::vector<BenchResult>* results,
                nlohmann::json* flops) {
  bench::TrainStep step(options, flags.device);
  data::Batch batch;
  batch.input = models::RandomModelInput(1, 1, height, width, points_per_view, options.knn(),
                                         options.point_features());
  batch.targets = bench::RandomTargets(points_per_view, options.n_classes(), options.n_keypoints());
  batch = data::ToDevice(batch, flags.device);
  const models::ModelInput& input = batch.input;
  const data::Targets& targets = batch.targets;
  int64_t macs = 0, reference_macs = 0;
  {
    tensor::OpRecorder recorder(/*time_ops=*/flags.profile);
    step.Run(input, targets);
    macs = recorder.macs();
    if (flags.profile)
      PrintProfile("one training step, " + label, recorder.Stats(), flags.profile_top);
  }
  (*flops)[label]["train_step_1_view"] = {{"macs", macs},
                                          {"gflop", 2e-9 * static_cast<double>(macs)}};
  if (flags.compare_order) {
    step.model()->set_reordered_upsampling(false);
    tensor::OpRecorder recorder;
    step.Run(input, targets);
    step.model()->set_reordered_upsampling(true);
    reference_macs = recorder.macs();
    (*flops)[label]["train_step_1_view"]["gflop_reference_order"] =
        2e-9 * static_cast<double>(reference_macs);
  }
  const std::string what = "training step " + label + ", 1 view " + std::to_string(width) + "x" +
                           std::to_string(height) + ", " + std::to_string(points_per_view) +
                           " points, batch 1";
  std::vector<std::string> names = {what + " (forward, loss, backward, Adam)"};
  std::vector<std::function<void()>> fns = {[&] { step.Run(input, targets); }};
  const bool cache = flags.device.is_cpu();  // CPU buffers only.
  if (cache) {
    names.push_back(what + ", buffer cache");
    fns.push_back([&] {
      models::SetCpuBufferCache(true);
      step.Run(input, targets);
      models::SetCpuBufferCache(false);
    });
  }
  if (flags.compare_order && cache) {
    for (const bool cache : {false, true}) {
      names.push_back(what + (cache ? ", buffer cache" : "") + ", reference PSP order");
      fns.push_back([&step, &input, &targets, cache] {
        models::SetCpuBufferCache(cache);
        step.model()->set_reordered_upsampling(false);
        step.Run(input, targets);
        step.model()->set_reordered_upsampling(true);
        models::SetCpuBufferCache(false);
      });
    }
  }
  for (std::function<void()>& fn : fns) {
    fn = [fn, &flags] {
      fn();
      Synchronize(flags.device);
    };
  }
  std::vector<BenchResult> timed = TimeInterleaved(names, fns, /*warmup=*/1, flags.train_runs);
  for (BenchResult& r : timed) {
    const bool reference_order = r.name.find("reference PSP order") != std::string::npos;
    r.note = Where(flags) + "; " +
             AchievedNote(reference_order ? reference_macs : macs, r.median_ms, ceiling);
    if (reference_ms > 0) {
      r.note += Format("; %.2fx the reference's %.1f s (target <= 0.75x)",
                       r.median_ms / reference_ms, reference_ms / 1000.0);
    }
    results->push_back(r);
  }
  models::TrimCpuBufferCache();
}

/// Scene generation into `dataset_dir` and loading + preprocessing from it.
void BenchGenerationAndLoading(const BenchFlags& flags,
                               const std::string& dataset_dir,
                               uint64_t seed,
                               std::vector<BenchResult>* results) {
  BenchResult generation;
  generation.start_rss_mib = BeginStageMemory();
  std::vector<double> per_view_s = bench::WriteBenchDataset(
      dataset_dir, flags.scene_runs, 1, flags.gen_width, flags.gen_height, seed);
  generation.peak_rss_mib = StagePeakRssMiB();
  for (double& s : per_view_s) s *= 1e3;
  SetTimeStatistics(per_view_s, &generation);
  generation.name = "scene generation per view, " + std::to_string(flags.gen_width) + "x" +
                    std::to_string(flags.gen_height) +
                    ", render + BOP write (FixCam, 3 views/scene, built-in catalogue), 1 thread";
  generation.note = Format("%.1f views/s (median); runs = scenes", 1e3 / generation.median_ms);
  results->push_back(generation);

  core::Timer models_timer;
  const data::ObjectModels models = data::LoadBopObjectModels(dataset_dir);
  const double models_s = models_timer.ElapsedSeconds();
  for (const int views : {1, 3}) {
    data::DatasetOptions options;
    options.dataset_dir = dataset_dir;
    options.num_views = views;
    options.sample.sampling.points_per_view = flags.points_per_view;
    const data::MultiViewDataset dataset(options, models);
    SYMFM6D_CHECK(dataset.size() > 0, "bench: the generated dataset has no ", views,
                  "-view sample");
    int64_t next = 0, empty = 0;
    BenchResult r =
        TimeIt("load + preprocess per sample from disk, " + std::to_string(views) + " view(s) " +
                   std::to_string(flags.gen_width) + "x" + std::to_string(flags.gen_height) + ", " +
                   std::to_string(flags.points_per_view) + " points/view",
               1, flags.load_runs, [&] {
                 if (!dataset.Get(0, next++ % dataset.size())) ++empty;
               });
    r.note = "MultiViewDataset::Get (PNG decoding, preprocessing, targets), 1 thread; " +
             std::to_string(dataset.size()) + " samples" +
             (empty > 0 ? ", " + std::to_string(empty) + " with too few points" : "") +
             Format("; object models loaded once in %.1f s", models_s);
    results->push_back(r);
  }
}

void RunBench(const CommonFlags& common, const BenchFlags& given_flags) {
  core::SetLogLevel(core::ParseLogLevel(common.log_level));
  BenchFlags flags = given_flags;
  flags.device = tensor::ParseDevice(common.device);
  SYMFM6D_CHECK(!flags.amp || flags.device.is_cuda(), "--amp needs --device cuda (autocast is ",
                "bfloat16 on CUDA only)");
  tensor::SeedEverything(common.seed);
  SYMFM6D_CHECK(flags.points >= 10 && flags.model_points >= 10 && flags.exact_points >= 10,
                "--points, --model-points and --exact-points must be >= 10");
  SYMFM6D_CHECK(flags.runs >= 1, "--runs must be >= 1");
  SYMFM6D_CHECK(flags.scene_runs >= 1 && flags.load_runs >= 1 && flags.train_runs >= 1 &&
                    flags.ceiling_runs >= 1,
                "--scene-runs, --load-runs, --train-runs and --ceiling-runs must be >= 1");
  SYMFM6D_CHECK(flags.threads >= 1, "--threads must be >= 1, got ", flags.threads);
  SYMFM6D_CHECK(flags.ceiling_matmul >= 16 && flags.ceiling_channels >= 1 &&
                    flags.ceiling_height >= 3 && flags.ceiling_width >= 3,
                "--ceiling-matmul must be >= 16, the ceiling convolution at least 1 channel, 3x3");
  // OpenCV's own thread pool (2 threads here) would let the one-core rows (preprocessing, loading,
  // generation: its bilateral filter, morphology, colour conversions) use every core. The network
  // rows run on torch's threads, which this does not change.
  cv::setNumThreads(1);
  namespace fs = std::filesystem;
  const fs::path work_dir =
      flags.work_dir.empty()
          ? fs::temp_directory_path() / ("symfm6d_bench_" + std::to_string(::getpid()))
          : fs::path(flags.work_dir);

  if (!flags.curves_dir.empty()) {
    bench::CurvesOptions curves;
    curves.out_dir = flags.curves_dir;
    curves.work_dir = work_dir.string();
    curves.threads = flags.threads;
    curves.runs = flags.curve_runs;
    curves.network_runs = flags.network_runs;
    curves.paper = !flags.curves_cpu_config;
    curves.views = flags.curve_views;
    curves.points = flags.curve_points;
    curves.base_points = flags.points_per_view;
    curves.width = flags.width;
    curves.height = flags.height;
    curves.seed = common.seed;
    bench::RunCurves(curves);
    fs::remove_all(work_dir);
    return;
  }

  std::printf("symfm6d_bench on %s, load average %s at the start; per-stage peak RSS: %s\n",
              MachineDescription().c_str(), LoadAverage().c_str(),
              PeakRssResetWorks() ? "yes (/proc/self/clear_refs)" : "no (process peak so far)");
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
  {
    // What a sample fits normals at: its sampled pixels of the filled depth.
    const cv::Mat depth_mm = preprocess::FillDepthMultiscale(views[0].depth) * 1000.0;
    std::vector<int32_t> valid;
    for (int p = 0; p < depth_mm.rows * depth_mm.cols; ++p) {
      if (depth_mm.ptr<float>()[p] > 0) valid.push_back(p);
    }
    std::mt19937_64 rng(2);
    const std::vector<int32_t> pixels =
        preprocess::SampleViewPixels(valid, sample_options.sampling, rng).value();
    results.push_back(
        TimeIt("  of which normals at the sampled pixels, 1 view", 1, preprocess_runs,
               [&] { preprocess::ComputeNormalsAt(depth_mm, views[0].camera, pixels); }));
    rng.seed(1);
    const std::optional<preprocess::Sample> sample =
        preprocess::BuildSample(views, {box}, sample_options, rng);
    preprocess::PyramidOptions pyramid = sample_options.pyramid;
    pyramid.stride_sub_sampling = true;
    results.push_back(
        TimeIt("  of which point pyramid (16-NN of every layer), 3 views", 1, preprocess_runs,
               [&] { preprocess::BuildPointPyramid(sample.value().points, pyramid); }));
  }

  if (!flags.skip_generation) {
    BenchGenerationAndLoading(flags, (work_dir / "bop").string(), common.seed, &results);
    fs::remove_all(work_dir);
  }

  torch::set_num_threads(flags.threads);
  at::globalContext().setFlushDenormal(true);
  const Ceiling ceiling = MeasureCeiling(flags, &results);
  const tensor::CudaAutocast amp(flags.amp);  // The network and training-step benchmarks.
  nlohmann::json flops;
  if (!flags.skip_network) {
    SYMFM6D_CHECK(flags.network_runs >= 1 && flags.paper_3view_runs >= 1 &&
                      flags.paper_5view_runs >= 1 && flags.network_warmup >= 0,
                  "--network-runs, --paper-3view-runs and --paper-5view-runs must be >= 1, "
                  "--network-warmup >= 0");
    for (int views : {1, 3, 5}) {
      BenchNetwork("cpu_small", bench::SmallConfig(), views, flags.small_height, flags.small_width,
                   flags.small_points, 0, flags.network_warmup, flags.network_runs, true, flags,
                   ceiling, &results, &flops);
    }
    if (!flags.skip_paper) {
      // Reference (Python, same LibTorch, 2 threads): 5.6 s for 1 view, 27.1 s for 3 views.
      const auto wanted = [&](int views) {
        return std::count(flags.paper_views.begin(), flags.paper_views.end(), views) > 0;
      };
      if (wanted(1)) {
        BenchNetwork("paper", bench::PaperConfig(), 1, 480, 640, 12800, 5600, flags.network_warmup,
                     flags.network_runs, true, flags, ceiling, &results, &flops);
      }
      if (wanted(3)) {
        BenchNetwork("paper", bench::PaperConfig(), 3, 480, 640, 12800, 27100, /*warmup=*/0,
                     flags.paper_3view_runs, true, flags, ceiling, &results, &flops);
      }
      if (wanted(5)) {
        BenchNetwork("paper", bench::PaperConfig(), 5, 480, 640, 12800, 0, /*warmup=*/0,
                     flags.paper_5view_runs, false, flags, ceiling, &results, &flops);
      }
    }
  }
  if (!flags.skip_train) {
    BenchTrain("cpu_small", bench::SmallConfig(), flags.small_height, flags.small_width,
               flags.small_points, 0, flags, ceiling, &results, &flops);
    if (!flags.skip_paper && !flags.skip_paper_train) {
      // Reference: 10.5 s per step on this machine.
      BenchTrain("paper", bench::PaperConfig(), 480, 640, 12800, 10500, flags, ceiling, &results,
                 &flops);
    }
  }

  std::printf("\n%s", FormatBenchTable(results).c_str());
  std::printf(
      "\nCeiling (%d threads): float32 matmul %.1f GFLOP/s, 3x3 convolution %.1f GFLOP/s.\n",
      flags.threads, ceiling.matmul_gflops, ceiling.conv_gflops);
  for (const auto& config : flops.items()) {
    for (const auto& entry : config.value().items()) {
      const nlohmann::json& e = entry.value();
      std::printf("FLOPs, %s %s: %.1f GFLOP%s%s\n", config.key().c_str(), entry.key().c_str(),
                  e["gflop"].get<double>(),
                  e.contains("gflop_per_view")
                      ? Format(" (%.1f per view)", e["gflop_per_view"].get<double>()).c_str()
                      : "",
                  e.contains("gflop_reference_order")
                      ? Format("; %.1f GFLOP in the reference PSP order",
                               e["gflop_reference_order"].get<double>())
                            .c_str()
                      : "");
    }
  }
  std::printf("Load average at the end: %s\n", LoadAverage().c_str());
  if (!flags.json_path.empty()) {
    nlohmann::json extra;
    extra["ceiling"] = {
        {"threads", flags.threads},
        {"matmul_size", flags.ceiling_matmul},
        {"matmul_gflops", ceiling.matmul_gflops},
        {"conv", {flags.ceiling_channels, flags.ceiling_height, flags.ceiling_width}},
        {"conv_gflops", ceiling.conv_gflops}};
    extra["flops"] = flops;
    extra["load_average_end"] = LoadAverage();
    WriteFileAtomic(flags.json_path, BenchJson(results, flags.threads, extra).dump(2) + "\n");
    SYMFM6D_LOG_INFO("wrote {}", flags.json_path);
  }
}

}  // namespace
}  // namespace symfm6d::apps

int main(int argc, char** argv) {
  using namespace symfm6d::apps;
  CLI::App app(
      "symfm6d_bench: every stage timed in one table (JSON too), FLOPs against the "
      "machine's ceiling, cost curves");
  CommonFlags common;
  BenchFlags flags;
  common.Add(&app);
  app.add_option("--runs", flags.runs, "timed runs of the pose-stage and metric benchmarks")
      ->capture_default_str();
  app.add_option("--warmup", flags.warmup, "untimed runs first")->capture_default_str();
  app.add_option("--points", flags.points, "foreground points of the object")
      ->capture_default_str();
  app.add_option("--model-points", flags.model_points, "model points for ADD(-S)")
      ->capture_default_str();
  app.add_option("--exact-points", flags.exact_points, "votes for the exact mean-shift check")
      ->capture_default_str();
  app.add_option("--width", flags.width, "image width of the preprocessing benchmark and curves")
      ->capture_default_str();
  app.add_option("--height", flags.height, "image height of the preprocessing benchmark and curves")
      ->capture_default_str();
  app.add_option("--points-per-view", flags.points_per_view,
                 "points per view of preprocessing and loading (and the curves' views sweep)")
      ->capture_default_str();
  app.add_option("--network-runs", flags.network_runs, "timed forward passes per network variant")
      ->capture_default_str();
  app.add_option("--paper-3view-runs", flags.paper_3view_runs,
                 "timed forward passes per variant of the 3-view paper configuration")
      ->capture_default_str();
  app.add_option("--paper-5view-runs", flags.paper_5view_runs,
                 "timed forward passes of the 5-view paper configuration (folded + cache)")
      ->capture_default_str();
  app.add_option("--paper-views", flags.paper_views,
                 "view counts of the paper forward benchmarks (of 1, 3, 5)")
      ->delimiter(',')
      ->capture_default_str();
  app.add_option("--small-width", flags.small_width,
                 "image width of the CPU configuration (multiple of 8)")
      ->capture_default_str();
  app.add_option("--small-height", flags.small_height,
                 "image height of the CPU configuration (multiple of 8)")
      ->capture_default_str();
  app.add_option("--small-points", flags.small_points,
                 "points per view of the CPU configuration (multiple of 256)")
      ->capture_default_str();
  app.add_option("--network-warmup", flags.network_warmup, "untimed forward passes first")
      ->capture_default_str();
  app.add_option("--threads", flags.threads, "torch threads of the network benchmarks")
      ->capture_default_str();
  app.add_flag("--skip-paper", flags.skip_paper,
               "skip the paper-size network benchmarks (480x640, 12,800 points/view), forward "
               "and training");
  app.add_flag("--skip-paper-train", flags.skip_paper_train,
               "skip the paper-size training step (~1 min)");
  app.add_flag("--skip-network", flags.skip_network, "skip every forward-pass benchmark");
  app.add_flag("--skip-train", flags.skip_train, "skip every training-step benchmark");
  app.add_flag("--skip-generation", flags.skip_generation,
               "skip scene generation and loading from disk");
  app.add_flag("--channels-last", flags.channels_last,
               "also time the folded path with the image stream in channels_last");
  app.add_flag("--compare-order", flags.compare_order,
               "also time the forward passes (folded + cache) and training steps with the PSP "
               "pooling and up-sampling in the reference's order (PoseNet "
               "set_reordered_upsampling(false))");
  app.add_option("--scene-runs", flags.scene_runs,
                 "scenes generated (3 views each; also the load benchmark's dataset)")
      ->capture_default_str();
  app.add_option("--gen-width", flags.gen_width, "width of the generated scenes")
      ->capture_default_str();
  app.add_option("--gen-height", flags.gen_height, "height of the generated scenes")
      ->capture_default_str();
  app.add_option("--load-runs", flags.load_runs, "timed samples loaded per view count")
      ->capture_default_str();
  app.add_option("--train-runs", flags.train_runs, "timed training steps per variant")
      ->capture_default_str();
  app.add_option("--ceiling-matmul", flags.ceiling_matmul, "size N of the N x N ceiling matmul")
      ->capture_default_str();
  app.add_option("--ceiling-channels", flags.ceiling_channels,
                 "channels of the ceiling 3x3 convolution")
      ->capture_default_str();
  app.add_option("--ceiling-height", flags.ceiling_height, "height of the ceiling convolution")
      ->capture_default_str();
  app.add_option("--ceiling-width", flags.ceiling_width, "width of the ceiling convolution")
      ->capture_default_str();
  app.add_option("--ceiling-runs", flags.ceiling_runs, "timed runs of each ceiling measurement")
      ->capture_default_str();
  app.add_flag("--amp", flags.amp,
               "network and training-step benchmarks under bfloat16 autocast (--device cuda)");
  app.add_flag("--profile", flags.profile,
               "print the ops with the most self time of one training step per configuration");
  app.add_option("--profile-top", flags.profile_top, "ops listed by --profile")
      ->capture_default_str();
  app.add_option("--json", flags.json_path, "also write the results as JSON here");
  app.add_option("--work-dir", flags.work_dir,
                 "folder for the generated dataset (default: a fresh one in the temp folder; "
                 "removed afterwards)");
  app.add_option("--curves", flags.curves_dir,
                 "instead of the table: cost curves (CSV, JSON, PNG) into this folder");
  app.add_flag(
      "--curves-cpu-config", flags.curves_cpu_config,
      "curves: the forward pass in the CPU configuration (160x120) instead of the paper's");
  app.add_option("--curve-runs", flags.curve_runs, "curves: timed runs per point")
      ->capture_default_str();
  app.add_option("--curve-views", flags.curve_views, "curves: view counts (1..6)")
      ->delimiter(',')
      ->capture_default_str();
  app.add_option("--curve-points", flags.curve_points, "curves: points per view")
      ->delimiter(',')
      ->capture_default_str();
  return RunApp(&app, argc, argv, [&] { RunBench(common, flags); });
}
