// symfm6d_bench: timings of the stages that exist so far, as one table (Markdown) and JSON.
//
//   symfm6d_bench [--runs 50] [--json bench.json] [--points 5000] [--model-points 2600]
//
// Stages: the pose stage per object (mean shift on the centre votes, 8 keypoint clusterings,
// least-squares fit), mean shift alone, ADD-S through the KD-tree, ADD. All single-threaded.
#include "symfm6d/core/logging.h"
#include "symfm6d/eval/pose_error.h"
#include "symfm6d/geometry/mean_shift.h"
#include "symfm6d/geometry/synthetic.h"
#include "symfm6d/geometry/voting.h"
#include "symfm6d/tensor/tensor.h"

#include <cstdio>
#include <iostream>

#include "apps/common/app.h"
#include "apps/common/bench_util.h"

namespace symfm6d::apps {
namespace {

struct BenchFlags {
  int runs = 50;
  int warmup = 3;
  int points = 5000;
  int model_points = 2600;
  int exact_points = 2000;
  std::string json_path;
};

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
  app.add_option("--json", flags.json_path, "also write the results as JSON here");
  return RunApp(&app, argc, argv, [&] { RunBench(common, flags); });
}
