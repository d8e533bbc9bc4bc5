// symfm6d_pose_demo: the pose stage and the YCB-Video metrics end to end on simulated votes.
//
// Until the network exists, this is the project's main job: for the 21 YCB-Video classes
// (sizes from their diameters, simple box and cylinder shapes) it places objects in front of
// YCB-Video's camera K1, simulates the per-point votes a trained network would give (noise,
// outliers, occlusion: fewer points), recovers every pose with mean shift and the least-squares
// fit, and scores them with ADD-S / ADD(-S) AUC and <2 cm exactly as the YCB-Video protocol does.
//
//   symfm6d_pose_demo [--frames 60] [--out out/pose_demo] [--seed 0]
#include "symfm6d/core/logging.h"
#include "symfm6d/core/progress.h"
#include "symfm6d/core/random.h"
#include "symfm6d/core/timer.h"
#include "symfm6d/eval/auc.h"
#include "symfm6d/eval/pose_error.h"
#include "symfm6d/geometry/camera.h"
#include "symfm6d/geometry/synthetic.h"
#include "symfm6d/geometry/voting.h"
#include "symfm6d/tensor/tensor.h"

#include <nlohmann/json.hpp>

#include <cstdio>
#include <random>

#include "apps/common/app.h"

namespace symfm6d::apps {
namespace {

struct YcbClass {
  int id;
  const char* name;
  double diameter_mm;
  bool cylinder;
};

// formats_metrics.md §4 (ids = cls_indexes, diameters in mm).
const YcbClass kYcbClasses[] = {
    {1, "002_master_chef_can", 172.063, true},
    {2, "003_cracker_box", 269.573, false},
    {3, "004_sugar_box", 198.377, false},
    {4, "005_tomato_soup_can", 120.543, true},
    {5, "006_mustard_bottle", 196.463, false},
    {6, "007_tuna_fish_can", 89.797, true},
    {7, "008_pudding_box", 142.543, false},
    {8, "009_gelatin_box", 114.053, false},
    {9, "010_potted_meat_can", 129.540, false},
    {10, "011_banana", 197.796, false},
    {11, "019_pitcher_base", 259.534, true},
    {12, "021_bleach_cleanser", 259.566, false},
    {13, "024_bowl", 161.922, true},
    {14, "025_mug", 124.990, true},
    {15, "035_power_drill", 226.170, false},
    {16, "036_wood_block", 237.299, false},
    {17, "037_scissors", 203.973, false},
    {18, "040_large_marker", 121.365, true},
    {19, "051_large_clamp", 174.746, false},
    {20, "052_extra_large_clamp", 217.094, false},
    {21, "061_foam_brick", 102.903, false},
};

struct DemoObject {
  YcbClass info;
  Eigen::Matrix3Xd model_points;  // 3×2600, metres, object frame (like points.xyz).
  Eigen::Matrix3Xd keypoints;     // 3×8 farthest-point samples.
};

std::vector<DemoObject> MakeObjects(int model_points, uint64_t seed) {
  std::vector<DemoObject> objects;
  for (const YcbClass& c : kYcbClasses) {
    const double d = c.diameter_mm * 1e-3;
    DemoObject object{c, {}, {}};
    if (c.cylinder) {
      // Diameter of a cylinder with height 1.2·radius·2 ... solved for radius: d² = (2r)² + h².
      const double r = d / (2.0 * std::sqrt(1.0 + 1.44));
      object.model_points = geometry::SampleCylinderSurface(r, 2.4 * r, model_points, seed + c.id);
    } else {
      const Eigen::Vector3d shape(0.62, 0.38, 0.69);  // Normalised to unit diagonal below.
      object.model_points =
          geometry::SampleBoxSurface(shape / shape.norm() * d, model_points, seed + c.id);
    }
    object.keypoints = geometry::FarthestPointSample(object.model_points, 8);
    objects.push_back(std::move(object));
  }
  return objects;
}

struct DemoFlags {
  int frames = 60;
  int objects_per_frame = 5;
  int model_points = 2600;
  std::string out = "out/pose_demo";
};

void RunDemo(const CommonFlags& common, const DemoFlags& flags) {
  core::SetLogLevel(core::ParseLogLevel(common.log_level));
  tensor::ParseDevice(common.device);  // The pose stage and the metrics run on the CPU.
  tensor::SeedEverything(common.seed);
  SYMFM6D_CHECK(flags.frames >= 1, "--frames must be >= 1, got ", flags.frames);
  SYMFM6D_CHECK(flags.objects_per_frame >= 1 && flags.objects_per_frame <= 21,
                "--objects-per-frame must be in [1, 21], got ", flags.objects_per_frame);
  SYMFM6D_CHECK(flags.model_points >= 10, "--model-points must be >= 10");

  const std::vector<DemoObject> objects = MakeObjects(flags.model_points, common.seed);
  std::vector<eval::AddSEvaluator> evaluators;
  for (const DemoObject& o : objects) evaluators.emplace_back(o.model_points);
  const geometry::PinholeCamera camera = geometry::YcbCameraK1();

  std::mt19937_64 rng(core::DeriveSeed(common.seed, 1));
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  std::vector<eval::InstanceErrors> instances;
  nlohmann::json poses = nlohmann::json::array();
  double pose_ms_total = 0;
  core::ProgressBar bar(flags.frames, "pose demo", "frame");
  for (int frame = 0; frame < flags.frames; ++frame) {
    std::vector<int> ids(21);
    std::iota(ids.begin(), ids.end(), 0);
    std::shuffle(ids.begin(), ids.end(), rng);
    for (int k = 0; k < flags.objects_per_frame; ++k) {
      const DemoObject& object = objects[ids[k]];
      // A pose in front of the camera, inside the image.
      const double z = 0.6 + 0.6 * unit(rng);
      const double u = 80 + 480 * unit(rng), v = 60 + 360 * unit(rng);
      const Eigen::Quaterniond q = Eigen::Quaterniond::UnitRandom();
      const geometry::Rigid3d cam_from_obj(
          q.toRotationMatrix(), camera.BackProject(static_cast<int>(u), static_cast<int>(v), z));
      // Occlusion and network quality vary per instance.
      geometry::VoteSimulation simulation;
      simulation.noise_sigma = 0.004 + 0.010 * unit(rng);
      simulation.outlier_fraction = 0.05 + 0.2 * unit(rng);
      const int visible_points = 300 + static_cast<int>(4700 * unit(rng));
      const geometry::ObjectVotes votes =
          geometry::SimulateVotes(object.model_points, cam_from_obj, object.keypoints,
                                  Eigen::Vector3d::Zero(), visible_points, simulation, rng());
      core::Timer timer;
      const geometry::VotingResult result =
          geometry::VotePose(votes, object.keypoints, Eigen::Vector3d::Zero());
      pose_ms_total += timer.ElapsedMilliseconds();
      const eval::InstanceErrors errors{
          object.info.id, eval::Add(object.model_points, result.cam_from_obj, cam_from_obj),
          evaluators[ids[k]].AddS(result.cam_from_obj, cam_from_obj)};
      instances.push_back(errors);
      poses.push_back(
          {{"frame", frame},
           {"class_id", object.info.id},
           {"class", object.info.name},
           {"points", visible_points},
           {"add_m", errors.add},
           {"adds_m", errors.adds},
           {"cam_from_obj_est", result.cam_from_obj.ToMatrix4().reshaped<Eigen::RowMajor>()},
           {"cam_from_obj_gt", cam_from_obj.ToMatrix4().reshaped<Eigen::RowMajor>()}});
    }
    bar.Update(1);
  }
  bar.Finish();

  const eval::MetricSummary summary = eval::SummarizeMetrics(instances);
  std::string table =
      "| class | instances | ADD-S AUC | ADD(-S) AUC | ADD-S <2cm | ADD(-S) <2cm |\n"
      "|---|---:|---:|---:|---:|---:|\n";
  char line[256];
  auto row = [&](const std::string& name, const eval::MetricRow& r) {
    std::snprintf(line, sizeof(line), "| %s | %d | %.2f | %.2f | %.2f | %.2f |\n", name.c_str(),
                  r.num_instances, r.adds_auc, r.add_or_adds_auc, r.adds_below,
                  r.add_or_adds_below);
    table += line;
  };
  nlohmann::json per_class = nlohmann::json::object();
  auto row_json = [](const eval::MetricRow& r) {
    return nlohmann::json{{"instances", r.num_instances},
                          {"adds_auc", r.adds_auc},
                          {"add_or_adds_auc", r.add_or_adds_auc},
                          {"adds_below_2cm", r.adds_below},
                          {"add_or_adds_below_2cm", r.add_or_adds_below}};
  };
  for (const auto& [id, r] : summary.per_class) {
    row(kYcbClasses[id - 1].name, r);
    per_class[kYcbClasses[id - 1].name] = row_json(r);
  }
  row("**All (pooled)**", summary.all);
  row("**Mean over classes**", summary.mean_over_classes);
  const double pose_ms = pose_ms_total / static_cast<double>(instances.size());
  std::snprintf(line, sizeof(line),
                "\n%zu instances in %d frames; pose stage %.3f ms per object (mean, one core).\n",
                instances.size(), flags.frames, pose_ms);
  table += line;

  const std::string report =
      "# symfm6d pose demo\n\nSimulated network votes (the network is not built yet), real pose "
      "stage and real YCB-Video metrics.\n\n" +
      table;
  WriteFileAtomic(flags.out + "/report.md", report);
  nlohmann::json metrics{{"per_class", per_class},
                         {"all", row_json(summary.all)},
                         {"mean_over_classes", row_json(summary.mean_over_classes)},
                         {"pose_ms_per_object", pose_ms},
                         {"instances", instances.size()},
                         {"frames", flags.frames},
                         {"seed", common.seed}};
  WriteFileAtomic(flags.out + "/metrics.json", metrics.dump(2) + "\n");
  WriteFileAtomic(flags.out + "/poses.json", poses.dump(1) + "\n");
  std::printf("%s", table.c_str());
  SYMFM6D_LOG_INFO("wrote {}/report.md, metrics.json, poses.json", flags.out);
}

}  // namespace
}  // namespace symfm6d::apps

int main(int argc, char** argv) {
  using namespace symfm6d::apps;
  CLI::App app(
      "symfm6d_pose_demo: pose stage + YCB-Video metrics on simulated votes for the 21 YCB "
      "classes");
  CommonFlags common;
  DemoFlags flags;
  common.Add(&app);
  app.add_option("--frames", flags.frames, "frames to simulate")->capture_default_str();
  app.add_option("--objects-per-frame", flags.objects_per_frame, "objects in each frame")
      ->capture_default_str();
  app.add_option("--model-points", flags.model_points, "model points per object (ADD, ADD-S)")
      ->capture_default_str();
  app.add_option("--out", flags.out, "output folder")->capture_default_str();
  return RunApp(&app, argc, argv, [&] { RunDemo(common, flags); });
}
