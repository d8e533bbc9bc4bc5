// Fixtures of the training tests: a BatchSource of synthetic two-view samples (a plane seen by
// two cameras with a labelled box-shaped region, class 3, 8 keypoints; the randomness of every
// sample comes from (epoch, index) alone, so that any process or thread reads the same sample),
// a tiny network, and run directories removed when the test binary exits.
#pragma once

#include "symfm6d/core/check.h"
#include "symfm6d/core/random.h"
#include "symfm6d/engine/trainer.h"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <optional>
#include <random>
#include <string>
#include <vector>

#include <unistd.h>

namespace symfm6d::testing {

struct SyntheticSourceOptions {
  int points_per_view = 1024;
  /// Random depth relief and colours (else a flat plane of colour 10·index): a flat constant
  /// plane makes many point features constant, and batch norm of near-constant channels
  /// amplifies rounding without bound, which comparisons of two runs cannot have.
  bool relief = false;
  bool moving_box = false;  ///< The labelled region moves with the index (else fixed).
  int bad_index = -1;       ///< This index of every epoch is unusable (nullopt); −1: none.
  bool nan_targets = false;
  uint64_t seed = 0;  ///< Mixed into every sample's seed.
};

class SyntheticSource : public engine::BatchSource {
 public:
  explicit SyntheticSource(int64_t size, SyntheticSourceOptions options = {})
      : size_(size), options_(options) {}
  int64_t size() const override { return size_; }
  std::optional<data::Batch> Get(int64_t epoch, int64_t index) override {
    if (index == options_.bad_index) return std::nullopt;
    std::mt19937_64 rng(core::DeriveSeed(static_cast<uint64_t>(epoch) + options_.seed,
                                         static_cast<uint64_t>(index)));
    std::vector<preprocess::ViewInput> views;
    for (int v = 0; v < 2; ++v) {
      preprocess::ViewInput view;
      view.camera = {70.0, 70.0, 31.5, 23.5, 64, 48};
      const Eigen::Matrix3d down = Eigen::Vector3d(1, -1, -1).asDiagonal();
      view.world_from_cam = geometry::Rigid3d(
          Eigen::AngleAxisd(0.4 * v, Eigen::Vector3d::UnitZ()).toRotationMatrix() * down,
          Eigen::Vector3d(0.05 * v, 0.01 * index, 0.7 + 0.05 * v));
      if (options_.relief) {
        cv::RNG pixels(rng());  // Not cv::theRNG(): its state is per thread and order-dependent.
        view.depth = cv::Mat(48, 64, CV_32F);
        pixels.fill(view.depth, cv::RNG::UNIFORM, 0.65 + 0.05 * v, 0.75 + 0.05 * v);
        view.rgb = cv::Mat(48, 64, CV_8UC3);
        pixels.fill(view.rgb, cv::RNG::UNIFORM, 0, 256);
      } else {
        view.depth = cv::Mat(48, 64, CV_32F, cv::Scalar(static_cast<float>(0.7 + 0.05 * v)));
        view.rgb = cv::Mat(48, 64, CV_8UC3, cv::Scalar(10 * index, 100, 200));
      }
      view.object_index = cv::Mat(48, 64, CV_32S, cv::Scalar(-1));
      const int box_x = options_.moving_box ? 10 + 3 * static_cast<int>(index % 5) : 20;
      view.object_index(cv::Rect(box_x, 10, 20, 20)).setTo(0);
      views.push_back(view);
    }
    preprocess::ObjectTarget object;
    object.class_id = 3;
    object.cam0_from_obj =
        geometry::Rigid3d(Eigen::Matrix3d::Identity(), Eigen::Vector3d(0, 0, 0.7));
    object.keypoints_in_obj = 0.03 * Eigen::Matrix3Xd::Identity(3, 8);
    preprocess::SampleOptions sample_options;
    sample_options.sampling.points_per_view = options_.points_per_view;
    std::optional<preprocess::Sample> sample =
        preprocess::BuildSample(views, {object}, sample_options, rng);
    SYMFM6D_CHECK(sample.has_value(), "synthetic sample failed");
    data::Batch batch = data::ToBatch(*sample, models::InputContract{});
    if (options_.nan_targets) batch.targets.sym_kp_offsets.fill_(NAN);
    return batch;
  }

 private:
  int64_t size_;
  SyntheticSourceOptions options_;
};

/// The same tiny network (ResNet-18, RandLA widths 8-64, heads 16) on every call; without
/// dropout when `dropout` is false (its masks are per process).
inline models::PoseNet TinyModel(bool dropout = true) {
  torch::manual_seed(0);
  models::ModelOptions options;
  options.resnet_depth(18).randla_widths({8, 16, 32, 64}).head_width(16);
  if (!dropout) options.psp_dropout(0.0).up_dropout(0.0);
  return models::CreateModel("symfm6d", options);
}

/// A run directory `name`.PID under the test temporary folder (concurrent runs of the suite, a
/// Release and a sanitizer build say, never share one), removed when the test binary exits
/// (checkpoints of the tiny network with its Adam state are about 250 MB each).
inline std::string TestRunDir(const std::string& name) {
  struct Dirs {
    std::vector<std::string> dirs;
    ~Dirs() {
      for (const std::string& d : dirs) std::filesystem::remove_all(d);
    }
  };
  static Dirs dirs;
  dirs.dirs.push_back(::testing::TempDir() + "/" + name + "." + std::to_string(::getpid()));
  return dirs.dirs.back();
}

}  // namespace symfm6d::testing
