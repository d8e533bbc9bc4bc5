#include "symfm6d/engine/trainer.h"

#include "symfm6d/core/check.h"
#include "symfm6d/core/random.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include <unistd.h>

namespace symfm6d::engine {
namespace {

namespace fs = std::filesystem;

// Synthetic two-view samples of a plane with a box-shaped labelled region; sample 3 of every
// epoch is unusable (nullopt) when `with_bad` is set; targets are NaN when `nan_targets`.
class SyntheticSource : public BatchSource {
 public:
  SyntheticSource(int64_t size, bool with_bad = false, bool nan_targets = false)
      : size_(size), with_bad_(with_bad), nan_targets_(nan_targets) {}
  int64_t size() const override { return size_; }
  std::optional<data::Batch> Get(int64_t epoch, int64_t index) override {
    if (with_bad_ && index == 3) return std::nullopt;
    std::mt19937_64 rng(
        core::DeriveSeed(static_cast<uint64_t>(epoch), static_cast<uint64_t>(index)));
    std::vector<preprocess::ViewInput> views;
    for (int v = 0; v < 2; ++v) {
      preprocess::ViewInput view;
      view.camera = {70.0, 70.0, 31.5, 23.5, 64, 48};
      const Eigen::Matrix3d down = Eigen::Vector3d(1, -1, -1).asDiagonal();
      view.world_from_cam = geometry::Rigid3d(
          Eigen::AngleAxisd(0.4 * v, Eigen::Vector3d::UnitZ()).toRotationMatrix() * down,
          Eigen::Vector3d(0.05 * v, 0.01 * index, 0.7 + 0.05 * v));
      view.depth = cv::Mat(48, 64, CV_32F, cv::Scalar(static_cast<float>(0.7 + 0.05 * v)));
      view.rgb = cv::Mat(48, 64, CV_8UC3, cv::Scalar(10 * index, 100, 200));
      view.object_index = cv::Mat(48, 64, CV_32S, cv::Scalar(-1));
      view.object_index(cv::Rect(20, 10, 20, 20)).setTo(0);
      views.push_back(view);
    }
    preprocess::ObjectTarget object;
    object.class_id = 3;
    object.cam0_from_obj =
        geometry::Rigid3d(Eigen::Matrix3d::Identity(), Eigen::Vector3d(0, 0, 0.7));
    object.keypoints_in_obj = 0.03 * Eigen::Matrix3Xd::Identity(3, 8);
    preprocess::SampleOptions options;
    options.sampling.points_per_view = 1024;
    std::optional<preprocess::Sample> sample =
        preprocess::BuildSample(views, {object}, options, rng);
    SYMFM6D_CHECK(sample.has_value(), "synthetic sample failed");
    data::Batch batch = data::ToBatch(*sample);
    if (nan_targets_) batch.targets.sym_kp_offsets.fill_(NAN);
    return batch;
  }

 private:
  int64_t size_;
  bool with_bad_, nan_targets_;
};

models::PoseNet TinyModel() {
  torch::manual_seed(0);
  models::ModelOptions options;
  options.resnet_depth(18).randla_widths({8, 16, 32, 64}).head_width(16);
  return models::CreateModel("symfm6d", options);
}

// Every run directory of these tests is removed when the test binary exits (checkpoints of the
// tiny network with its Adam state are about 250 MB each).
struct RunDirs {
  std::vector<std::string> dirs;
  ~RunDirs() {
    for (const std::string& d : dirs) fs::remove_all(d);
  }
};
RunDirs g_run_dirs;

// `name` with this process's id, so that concurrent runs of the suite (a Release and a sanitizer
// build, say) never share a run directory.
TrainerOptions Options(const std::string& name) {
  const std::string run_dir = name + "." + std::to_string(::getpid());
  g_run_dirs.dirs.push_back(run_dir);
  TrainerOptions options;
  options.epochs = 2;
  options.batch_size = 2;
  options.lr = 1e-3;
  options.run_dir = run_dir;
  options.architecture = "symfm6d tiny";
  options.progress = false;
  options.clip_grad_norm = 10.0;
  fs::remove_all(run_dir);
  return options;
}

TEST(Train, RunsEpochsWritesCheckpointsAndMetrics) {
  torch::set_num_threads(1);
  models::PoseNet model = TinyModel();
  SyntheticSource source(4);
  const TrainerOptions options = Options(::testing::TempDir() + "/train_basic");
  int validations = 0;
  const std::vector<EpochSummary> summaries = Train(model, source, options, [&](models::PoseNet&) {
    ++validations;
    return std::make_pair(1.0 / validations, 10.0 * validations);
  });
  ASSERT_EQ(summaries.size(), 2u);
  EXPECT_EQ(validations, 2);
  EXPECT_GT(summaries[0].train_loss, 0.0);
  EXPECT_TRUE(IsValidCheckpoint(options.run_dir + "/last.pt"));
  EXPECT_TRUE(IsValidCheckpoint(options.run_dir + "/best.pt"));
  std::ifstream metrics(options.run_dir + "/metrics.jsonl");
  int lines = 0;
  for (std::string line; std::getline(metrics, line);) ++lines;
  EXPECT_EQ(lines, 4 + 2);  // 4 steps, 2 validations.
}

TEST(Train, ResumingAnInterruptedRunGivesTheSameParameters) {
  torch::set_num_threads(1);
  SyntheticSource source(4);
  models::PoseNet uninterrupted = TinyModel();
  Train(uninterrupted, source, Options(::testing::TempDir() + "/train_full"));

  TrainerOptions options = Options(::testing::TempDir() + "/train_resumed");
  models::PoseNet first = TinyModel();
  options.max_steps = 1;  // Stops in the middle of epoch 1.
  Train(first, source, options);
  options.max_steps = -1;
  options.resume = true;
  models::PoseNet resumed = TinyModel();
  Train(resumed, source, options);
  for (const auto& p : uninterrupted->named_parameters()) {
    ASSERT_TRUE(torch::equal(p.value(), resumed->named_parameters()[p.key()])) << p.key();
  }
}

TEST(Train, UnusableSamplesAreSkippedAndCounted) {
  models::PoseNet model = TinyModel();
  SyntheticSource source(4, /*with_bad=*/true);
  TrainerOptions options = Options(::testing::TempDir() + "/train_skip");
  options.epochs = 1;
  const std::vector<EpochSummary> summaries = Train(model, source, options);
  EXPECT_EQ(summaries[0].skipped, 1);
}

TEST(Train, ANanLossStopsWithAMessageAndKeepsTheLastCheckpoint) {
  models::PoseNet model = TinyModel();
  SyntheticSource good(2), bad(2, false, /*nan_targets=*/true);
  TrainerOptions options = Options(::testing::TempDir() + "/train_nan");
  options.epochs = 1;
  Train(model, good, options);
  const auto before = fs::last_write_time(options.run_dir + "/last.pt");
  options.epochs = 2;
  options.resume = true;
  try {
    Train(model, bad, options);
    FAIL() << "no throw";
  } catch (const core::Error& e) {
    EXPECT_NE(std::string(e.what()).find("the loss is nan"), std::string::npos) << e.what();
  }
  EXPECT_EQ(fs::last_write_time(options.run_dir + "/last.pt"), before);
  EXPECT_TRUE(IsValidCheckpoint(options.run_dir + "/last.pt"));
}

TEST(TrainerOptions, InvalidValuesNameTheKey) {
  TrainerOptions options;
  options.run_dir = "x";
  options.epochs = 0;
  try {
    options.Check();
    FAIL();
  } catch (const core::Error& e) {
    EXPECT_NE(std::string(e.what()).find("train.epochs"), std::string::npos);
  }
}

}  // namespace
}  // namespace symfm6d::engine
