// Shared by symfm6d_bench's table (bench.cc) and its cost curves (bench_curves.cc): the network
// configurations, a generated BOP dataset on disk, random training targets, the training step,
// timing of interleaved variants with per-variant peak memory.
#pragma once

#include "symfm6d/data/tensors.h"
#include "symfm6d/models/network.h"

#include <torch/torch.h>

#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "apps/common/bench_util.h"

namespace symfm6d::apps::bench {

/// configs/model/cpu_small.yaml (ResNet-18, RandLA widths 16..128, heads 64); its inputs are
/// 160×120 with 1,280 points per view.
models::ModelOptions SmallConfig();
/// configs/model/paper.yaml (ResNet-34, the defaults); 640×480, 12,800 points per view.
models::ModelOptions PaperConfig();

/// A BOP dataset of the built-in catalogue under `dir` (models, camera.json, `scenes` FixCam
/// scenes of `view_sets` × 3 views, split "train"), width × height. Returns the seconds spent in
/// GenerateScene + WriteBopScene per scene (one thread).
std::vector<double> WriteBenchDataset(
    const std::string& dir, int scenes, int view_sets, int width, int height, uint64_t seed);

/// Random but valid training targets for N = `points` points: 30 % foreground of random classes,
/// offsets ~ 5 cm, hypothesis 0 valid everywhere and each further slot with probability 0.3.
data::Targets RandomTargets(int64_t points,
                            int64_t n_classes,
                            int64_t n_keypoints,
                            int64_t hypothesis_slots = 16);

/// One training step as the trainer does it: zero_grad, forward (training mode), the loss
/// (losses::ComputeLoss, default options), backward, optimiser step.
class TrainStep {
 public:
  /// A fresh model of `options` on `device` with Adam (lr 1e-4) over its unique parameters.
  explicit TrainStep(const models::ModelOptions& options,
                     const torch::Device& device = torch::kCPU);
  void Run(const models::ModelInput& input, const data::Targets& targets);
  models::PoseNet& model() { return model_; }

 private:
  models::PoseNet model_{nullptr};
  std::unique_ptr<torch::optim::Adam> optimizer_;
};

/// Runs every fn once per round (warm-up rounds untimed), interleaved, so that machine noise hits
/// all variants alike. One result per fn. Memory is measured after the timing, in one more
/// untimed call per variant (heap trimmed and peak reset before it, VmHWM after).
std::vector<BenchResult> TimeInterleaved(const std::vector<std::string>& names,
                                         const std::vector<std::function<void()>>& fns,
                                         int warmup,
                                         int runs);

/// Least-squares slope of log(y) against log(x) over the pairs with x, y > 0 (NaN with fewer
/// than two): the exponent k of y ∝ x^k.
double FitExponent(const std::vector<double>& x, const std::vector<double>& y);

/// Flags of the cost curves (symfm6d_bench --curves DIR).
struct CurvesOptions {
  std::string out_dir;
  std::string work_dir;  ///< Where the generated dataset goes (removed afterwards).
  int threads = 2;
  int runs = 3;  ///< Timed runs per point (network: `network_runs`).
  int network_runs = 2;
  bool paper = true;  ///< Forward pass in the paper configuration (else the CPU one).
  std::vector<int> views = {1, 2, 3, 4, 5};
  std::vector<int> points = {1600, 3200, 6400, 12800, 25600};
  int base_points = 12800;  ///< Points per view of the views sweep.
  int width = 640, height = 480;
  double object_fraction = 0.1;  ///< Share of the points on the object of the pose stage.
  uint64_t seed = 0;
  void Check() const;
};

/// Times preprocessing, the forward pass and the pose stage against views and points per view;
/// writes OUT/curves.csv, OUT/curves.json (fitted exponents), OUT/curves_views.png and
/// OUT/curves_points.png, and prints the fits.
void RunCurves(const CurvesOptions& options);

}  // namespace symfm6d::apps::bench
