// symfm6d_infer: 6D poses of the known objects from N calibrated RGB-D views.
//
//   BOP scene:   symfm6d_infer --config RUN/config.yaml --checkpoint RUN/best.pt --out DIR
//                    --dataset DATA --split test --scene 0 --images 0,1,2
//   Plain files: symfm6d_infer --config ... --checkpoint ... --out DIR --models DATA
//                    --rgb v0.png,v1.png --depth v0.png,v1.png --camera camera.json
//                    [--cam-poses poses.json]
//
// camera.json: {"fx", "fy", "cx", "cy", "depth_scale" (mm per depth unit)} as BOP's camera.json
// (one camera for all views). poses.json: one {"cam_R_w2c": [9 numbers, row-major],
// "cam_t_w2c": [3 numbers, mm]} per view, as BOP's scene_camera.json; optional for one view.
// Views are fused in view 0's frame. Writes DIR/poses.json (every object: class, score,
// cam0_from_obj and world_from_obj), DIR/overlay_{v}.png for every view and, with --ply,
// DIR/scene.ply (the fused points coloured, and the posed model points in class colours).
#include "symfm6d/core/check.h"
#include "symfm6d/core/logging.h"
#include "symfm6d/core/text.h"
#include "symfm6d/core/timer.h"
#include "symfm6d/data/frame_source.h"
#include "symfm6d/engine/checkpoint.h"
#include "symfm6d/engine/evaluator.h"
#include "symfm6d/engine/experiment.h"
#include "symfm6d/engine/visualize.h"
#include "symfm6d/io/image_io.h"
#include "symfm6d/tensor/tensor.h"

#include <nlohmann/json.hpp>
#include <opencv2/imgproc.hpp>
#include <torch/torch.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "apps/common/app.h"

namespace symfm6d::apps {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

struct InferFlags {
  std::string config, checkpoint, out;
  std::vector<std::string> overrides;
  std::string dataset, split = "test", images;
  int scene = -1;
  std::string models, rgb, depth, camera, cam_poses;
  bool ply = false;
  bool no_progress = false;  // Accepted like the other apps; inference draws no progress bar.
};

json ReadJson(const std::string& path) {
  std::ifstream file(path);
  SYMFM6D_CHECK(file.good(), "cannot read '", path, "'");
  try {
    return json::parse(file);
  } catch (const json::exception& e) {
    SYMFM6D_THROW(path, ": not valid JSON (", e.what(), ")");
  }
}

double Number(const json& j, const char* key, const std::string& what) {
  SYMFM6D_CHECK(j.contains(key) && j[key].is_number(), what, ": missing number '", key, "'");
  return j[key].get<double>();
}

// Views from plain files.
std::vector<preprocess::ViewInput> ReadPlainViews(const InferFlags& flags) {
  const std::vector<std::string> rgb = core::SplitList(flags.rgb);
  const std::vector<std::string> depth = core::SplitList(flags.depth);
  SYMFM6D_CHECK(!rgb.empty() && rgb.size() == depth.size(), "--rgb has ", rgb.size(),
                " images and --depth ", depth.size(), "; give one of each per view");
  SYMFM6D_CHECK(!flags.camera.empty(), "--camera camera.json is required with --rgb");
  const json cam = ReadJson(flags.camera);
  const double depth_scale_mm =
      cam.contains("depth_scale") ? Number(cam, "depth_scale", flags.camera) : 1.0;
  SYMFM6D_CHECK(std::isfinite(depth_scale_mm) && depth_scale_mm > 0, flags.camera,
                ": depth_scale must be a positive finite number (mm per depth unit), got ",
                depth_scale_mm);
  std::vector<geometry::Rigid3d> world_from_cams(rgb.size());
  if (!flags.cam_poses.empty()) {
    const json poses = ReadJson(flags.cam_poses);
    SYMFM6D_CHECK(poses.is_array() && poses.size() == rgb.size(), flags.cam_poses,
                  ": expected a list of ", rgb.size(), " camera poses");
    for (size_t v = 0; v < rgb.size(); ++v) {
      const std::string what = flags.cam_poses + " entry " + std::to_string(v);
      SYMFM6D_CHECK(poses[v].contains("cam_R_w2c") && poses[v]["cam_R_w2c"].size() == 9 &&
                        poses[v].contains("cam_t_w2c") && poses[v]["cam_t_w2c"].size() == 3,
                    what, ": needs cam_R_w2c (9 numbers) and cam_t_w2c (3 numbers, mm)");
      Eigen::Matrix4d m = Eigen::Matrix4d::Identity();
      for (int i = 0; i < 9; ++i) m(i / 3, i % 3) = poses[v]["cam_R_w2c"][i].get<double>();
      for (int i = 0; i < 3; ++i) m(i, 3) = poses[v]["cam_t_w2c"][i].get<double>() / 1000.0;
      world_from_cams[v] = geometry::Rigid3d::FromMatrix(m, what).Inverse();
    }
  } else {
    SYMFM6D_CHECK(rgb.size() == 1, "--cam-poses is required for ", rgb.size(), " views");
  }
  std::vector<preprocess::ViewInput> views;
  for (size_t v = 0; v < rgb.size(); ++v) {
    preprocess::ViewInput view;
    view.rgb = io::ReadColor(rgb[v]);
    view.depth = io::ReadDepthPng(depth[v], depth_scale_mm / 1000.0);
    SYMFM6D_CHECK(view.rgb.size() == view.depth.size(), rgb[v], " is ", view.rgb.cols, "x",
                  view.rgb.rows, " but ", depth[v], " is ", view.depth.cols, "x", view.depth.rows);
    // The views of a group share one camera model and are fused point by point: one size.
    SYMFM6D_CHECK(v == 0 || view.rgb.size() == views[0].rgb.size(), rgb[v], " (view ", v, ") is ",
                  view.rgb.cols, "x", view.rgb.rows, " but view 0 (", rgb[0], ") is ",
                  views[0].rgb.cols, "x", views[0].rgb.rows, "; every view must have one size");
    SYMFM6D_CHECK(cv::countNonZero(view.depth > 0) > 0, depth[v],
                  ": no depth (every pixel is 0); nothing to estimate");
    view.camera.fx = Number(cam, "fx", flags.camera);
    view.camera.fy = Number(cam, "fy", flags.camera);
    view.camera.cx = Number(cam, "cx", flags.camera);
    view.camera.cy = Number(cam, "cy", flags.camera);
    view.camera.width = view.rgb.cols;
    view.camera.height = view.rgb.rows;
    view.camera.Check(flags.camera);
    view.world_from_cam = world_from_cams[v];
    views.push_back(view);
  }
  return views;
}

json PoseJson(const geometry::Rigid3d& pose) {
  json R = json::array(), t = json::array();
  for (int i = 0; i < 9; ++i) R.push_back(pose.rotation()(i / 3, i % 3));
  for (int i = 0; i < 3; ++i) t.push_back(pose.translation()(i));
  return {{"R", R}, {"t_m", t}};
}

void WritePly(const std::string& path,
              const preprocess::Sample& sample,
              const std::vector<engine::PoseEstimate>& poses,
              const data::ObjectModels& models) {
  std::ostringstream body;
  int64_t count = 0;
  for (Eigen::Index i = 0; i < sample.points.cols(); ++i, ++count) {
    body << sample.points(0, i) << ' ' << sample.points(1, i) << ' ' << sample.points(2, i) << ' '
         << static_cast<int>(sample.features(3, i)) << ' '
         << static_cast<int>(sample.features(4, i)) << ' '
         << static_cast<int>(sample.features(5, i)) << '\n';
  }
  for (const engine::PoseEstimate& p : poses) {
    const cv::Scalar c = engine::ClassColour(p.class_id);
    const Eigen::Matrix3Xd pts = p.cam0_from_obj * models.at(p.class_id).model_points;
    for (Eigen::Index i = 0; i < pts.cols(); ++i, ++count) {
      body << pts(0, i) << ' ' << pts(1, i) << ' ' << pts(2, i) << ' ' << static_cast<int>(c[2])
           << ' ' << static_cast<int>(c[1]) << ' ' << static_cast<int>(c[0]) << '\n';
    }
  }
  const std::string header =
      "ply\nformat ascii 1.0\ncomment symfm6d_infer: fused points (view 0 frame, metres) and "
      "posed models\nelement vertex " +
      std::to_string(count) +
      "\nproperty float x\nproperty float y\nproperty float z\nproperty uchar red\nproperty "
      "uchar green\nproperty uchar blue\nend_header\n";
  WriteFileAtomic(path, header + body.str());
}

void RunInfer(const CommonFlags& common, const InferFlags& flags) {
  core::SetLogLevel(core::ParseLogLevel(common.log_level));
  SYMFM6D_CHECK(!flags.checkpoint.empty(), "--checkpoint is required");
  engine::ExperimentConfig config = engine::LoadExperimentConfig(flags.config, flags.overrides);
  const std::string models_dir = !flags.models.empty()    ? flags.models
                                 : !flags.dataset.empty() ? flags.dataset
                                                          : config.data.dataset;
  SYMFM6D_CHECK(!models_dir.empty(), "--models DIR (a BOP dataset root with models/) is required");
  const torch::Device device = tensor::ParseDevice(common.device);
  if (config.threads > 0) torch::set_num_threads(config.threads);
  tensor::SeedEverything(common.seed);
  // --models and --dataset name BOP datasets; otherwise the config's dataset in its format.
  const io::DatasetFormat models_format =
      flags.models.empty() && flags.dataset.empty()
          ? io::ParseDatasetFormat(config.data.format, "data.format")
          : io::DatasetFormat::kBop;
  const data::ObjectModels models =
      data::LoadObjectModels(models_format, models_dir, config.data.objects);
  config.CheckObjects(models, models_dir);
  models::PoseNet model = models::CreateModel(config.model.model, config.model.options);
  engine::LoadCheckpoint(flags.checkpoint, *model, nullptr, nullptr,
                         engine::ArchitectureString(config.model));
  model->to(device);
  model->eval();

  std::vector<preprocess::ViewInput> views;
  json source;
  if (!flags.rgb.empty()) {
    views = ReadPlainViews(flags);
    source = {{"rgb", flags.rgb}, {"depth", flags.depth}, {"camera", flags.camera}};
  } else {
    SYMFM6D_CHECK(!flags.dataset.empty() && flags.scene >= 0 && !flags.images.empty(),
                  "give --rgb/--depth/--camera, or --dataset, --scene and --images");
    data::DatasetOptions options = config.DatasetOptionsFor(flags.split, false, common.seed);
    options.dataset_dir = flags.dataset;
    options.scene_ids = {flags.scene};
    const data::MultiViewDataset dataset(options, models);
    data::ViewGroup group{flags.scene, {}};
    for (const std::string& id : core::SplitList(flags.images))
      group.image_ids.push_back(std::stoi(id));
    views = dataset.ReadViews(group, nullptr, common.seed);
    source = {{"dataset", flags.dataset},
              {"split", flags.split},
              {"scene_id", flags.scene},
              {"image_ids", group.image_ids}};
  }
  for (preprocess::ViewInput& v : views) v.object_index.release();

  config.CheckPointsForViews(static_cast<int>(views.size()));
  core::Timer timer;
  preprocess::SampleOptions sample_options = config.DatasetOptionsFor("", false, 0).sample;
  std::mt19937_64 rng(common.seed);
  const std::optional<preprocess::Sample> sample =
      preprocess::BuildSample(views, {}, sample_options, rng);
  SYMFM6D_CHECK(sample.has_value(), "a view has fewer than ", sample_options.sampling.min_points,
                " pixels with depth; nothing to estimate");
  const double preprocess_s = timer.ElapsedSeconds();
  timer.Restart();
  const data::Batch batch =
      data::ToDevice(data::ToBatch(*sample, models::InputContractOf(config.model.options)), device);
  torch::NoGradGuard no_grad;
  const models::ModelOutput out = model->forward(batch.input);
  const models::ModelOutput cpu{out.seg_logits.cpu(), out.kp_offsets.cpu(), out.ctr_offsets.cpu()};
  const double forward_s = timer.ElapsedSeconds();
  timer.Restart();
  const std::map<int, engine::ClassModel> classes = engine::ClassModels(models);
  const torch::Tensor cloud = batch.input.cld_xyz[0][0].cpu();
  std::vector<engine::PoseEstimate> poses =
      engine::EstimatePoses(cpu, 0, cloud, classes, config.eval.pose);
  if (config.eval.icp)
    engine::RefinePosesIcp(poses, cpu, 0, cloud, classes, config.eval.icp_options);
  const double pose_s = timer.ElapsedSeconds();

  fs::create_directories(flags.out);
  json objects = json::array();
  for (const engine::PoseEstimate& p : poses) {
    objects.push_back({{"obj_id", p.class_id},
                       {"name", models.count(p.class_id) ? models.at(p.class_id).name : ""},
                       {"score", p.score},
                       {"points", p.num_points},
                       {"cam0_from_obj", PoseJson(p.cam0_from_obj)},
                       {"world_from_obj", PoseJson(views[0].world_from_cam * p.cam0_from_obj)}});
    std::printf("obj %3d %-28s score %.2f  t_cam0 = (%.3f, %.3f, %.3f) m\n", p.class_id,
                models.count(p.class_id) ? models.at(p.class_id).name.c_str() : "?", p.score,
                p.cam0_from_obj.translation().x(), p.cam0_from_obj.translation().y(),
                p.cam0_from_obj.translation().z());
  }
  if (poses.empty()) std::printf("no object detected\n");
  const json result = {
      {"source", source},
      {"checkpoint", flags.checkpoint},
      {"views", views.size()},
      {"objects", objects},
      {"seconds", {{"preprocess", preprocess_s}, {"forward", forward_s}, {"pose", pose_s}}}};
  WriteFileAtomic(flags.out + "/poses.json", result.dump(2) + "\n");
  for (size_t v = 0; v < views.size(); ++v) {
    const geometry::Rigid3d camv_from_cam0 =
        views[v].world_from_cam.Inverse() * views[0].world_from_cam;
    std::vector<engine::OverlayObject> drawn;
    for (const engine::PoseEstimate& p : poses) {
      const data::ObjectModel& m = models.at(p.class_id);
      drawn.push_back({p.class_id, camv_from_cam0 * p.cam0_from_obj, &m.model_points,
                       &m.keypoints_in_obj, false});
    }
    const cv::Mat bgr = engine::RenderOverlay(views[v].rgb, views[v].camera, drawn);
    io::WriteImageAtomic(flags.out + "/overlay_" + std::to_string(v) + ".png", bgr);
  }
  if (flags.ply) WritePly(flags.out + "/scene.ply", *sample, poses, models);
  std::printf(
      "%zu object(s) in %zu view(s): preprocess %.2f s, network %.2f s, poses %.1f ms; "
      "wrote %s/poses.json\n",
      poses.size(), views.size(), preprocess_s, forward_s, 1000 * pose_s, flags.out.c_str());
}

}  // namespace
}  // namespace symfm6d::apps

int main(int argc, char** argv) {
  using namespace symfm6d::apps;
  CLI::App app("symfm6d_infer: 6D object poses from N calibrated RGB-D views");
  CommonFlags common;
  InferFlags flags;
  common.Add(&app);
  app.add_option("--config", flags.config, "experiment YAML (the run's config.yaml)");
  app.add_option("--checkpoint", flags.checkpoint, "checkpoint (RUN/best.pt)");
  app.add_option("--set", flags.overrides, "override a config key: section.key=value");
  app.add_option("--out", flags.out, "output folder")->required();
  app.add_option("--dataset", flags.dataset, "BOP dataset (scene mode)");
  app.add_option("--split", flags.split, "split (scene mode)")->capture_default_str();
  app.add_option("--scene", flags.scene, "scene id (scene mode)");
  app.add_option("--images", flags.images, "comma-separated image ids, view 0 first");
  app.add_option("--models", flags.models, "BOP dataset root holding models/ (plain mode)");
  app.add_option("--rgb", flags.rgb, "comma-separated colour images, view 0 first");
  app.add_option("--depth", flags.depth, "comma-separated 16-bit depth PNGs");
  app.add_option("--camera", flags.camera, "camera.json: fx, fy, cx, cy, depth_scale");
  app.add_option("--cam-poses", flags.cam_poses, "poses.json: cam_R_w2c, cam_t_w2c per view");
  app.add_flag("--no-progress", flags.no_progress, "no progress bars (there are none here)");
  app.add_flag("--ply", flags.ply, "also write the fused cloud and posed models as PLY");
  return RunApp(&app, argc, argv, [&] { RunInfer(common, flags); });
}
