// symfm6d_generate: synthetic multi-view RGB-D scenes of the built-in objects, in BOP format or
// in the layouts of YCB-Video and MV-YCB SymMovCam.
//
//   symfm6d_generate --out data/mv_fixcam --scenes 100 --seed 0 --rig fixcam|wigglecam|symmovcam
//       [--config configs/generate/default.yaml] [--width 640 --height 480]
//       [--objects-min 8 --objects-max 16] [--view-sets 1] [--threads 2] [--depth-noise]
//       [--objects 1,2,13] [--split train] [--format bop|ycbv|mvycb] [--first-scene 0]
//       [--scans data/scans [--scan-size-cm 12]]
//
// bop (default): OUT/models/ (PLY in mm, models_info.json with the exact symmetries),
// OUT/camera.json, OUT/{split}/{scene:06d}/ (symfm6d/render/bop_writer.h).
// ycbv / mvycb: one video / sequence per scene plus the class lists, keypoint files, models and
// split lists of those layouts (symfm6d/render/ycb_writer.h); mvycb uses the SymMovCam camera.
// --scans (config key objects.scans) adds every mesh of a folder (scripts/fetch_scans.sh writes the
// Stanford bunny, armadillo and dragons to data/scans) as non-symmetric objects with ids 25, 26,
// ... in file-name order, textured and scaled to --scan-size-cm (mesh/scanned_objects.h). Always
// OUT/preview.png (RGB, coloured depth and instance labels of every view of the first scene) and
// OUT/generate_info.json. Scenes already on disk are kept, so an interrupted run continues where it
// stopped; scene i is generated from core::DeriveSeed(seed, i), whatever the thread count or the
// order.
#include "symfm6d/core/check.h"
#include "symfm6d/core/logging.h"
#include "symfm6d/core/progress.h"
#include "symfm6d/core/random.h"
#include "symfm6d/core/text.h"
#include "symfm6d/core/timer.h"
#include "symfm6d/io/mvycb.h"
#include "symfm6d/render/bop_writer.h"
#include "symfm6d/render/generator.h"
#include "symfm6d/render/ycb_writer.h"

#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <atomic>
#include <cstdio>
#include <exception>
#include <filesystem>
#include <mutex>
#include <thread>

#include "apps/common/app.h"

namespace symfm6d::apps {
namespace {

struct GenerateFlags {
  std::string out;
  std::string config;
  std::string split = "train";
  int scenes = 10;
  int first_scene = 0;
  std::string format = "bop";
  std::string rig = "fixcam";
  int width = 640, height = 480;
  int objects_min = 8, objects_max = 16;
  int view_sets = 1;
  int threads = 0;
  bool depth_noise = false;
  bool extras = false;
  std::string objects;
  std::string scans;
  double scan_size_cm = 12;
  int png_compression = -1;
  bool mask_1bit = false;
};

void RunGenerate(const CommonFlags& common, const GenerateFlags& flags, const CLI::App& app) {
  core::SetLogLevel(core::ParseLogLevel(common.log_level));
  SYMFM6D_CHECK(flags.scenes >= 1, "--scenes must be >= 1, got ", flags.scenes);
  render::SceneOptions options;
  if (!flags.config.empty()) render::LoadSceneConfig(flags.config, options);
  // Flags given on the command line override the config file.
  auto given = [&](const char* name) { return app.count(name) > 0 || flags.config.empty(); };
  if (given("--rig")) options.rig.type = render::ParseRigType(flags.rig, "--rig");
  if (given("--width")) options.width = flags.width;
  if (given("--height")) options.height = flags.height;
  if (given("--objects-min")) options.placement.objects_min = flags.objects_min;
  if (given("--objects-max")) options.placement.objects_max = flags.objects_max;
  if (given("--view-sets")) options.view_sets = flags.view_sets;
  if (app.count("--depth-noise") > 0) options.noise.enabled = true;
  const io::DatasetFormat format = io::ParseDatasetFormat(flags.format, "--format");
  SYMFM6D_CHECK(flags.first_scene >= 0, "--first-scene must be >= 0, got ", flags.first_scene);
  if (format == io::DatasetFormat::kYcbv) {
    SYMFM6D_CHECK(flags.first_scene + flags.scenes <= 10000,
                  "--format ycbv numbers videos 0000-9999; --first-scene + --scenes is ",
                  flags.first_scene + flags.scenes);
  }
  if (format == io::DatasetFormat::kMvYcb) {
    // MV-YCB's readers assume the SymMovCam camera.
    const geometry::PinholeCamera camera = io::SymMovCamCamera();
    SYMFM6D_CHECK(options.width == camera.width && options.height == camera.height,
                  "--format mvycb needs 640x480 images (the SymMovCam camera), got ", options.width,
                  "x", options.height);
    if (options.fx == 0) {
      options.fx = camera.fx, options.fy = camera.fy, options.cx = camera.cx,
      options.cy = camera.cy;
    }
  }
  options.Check();
  render::BopWriteOptions write_options;
  write_options.png_compression = flags.png_compression;
  write_options.bilevel_masks = flags.mask_1bit;
  write_options.Check();
  const int threads =
      flags.threads > 0 ? flags.threads : std::max(1u, std::thread::hardware_concurrency());

  core::Timer setup_timer;
  render::ObjectSetOptions& objects = options.objects;
  if (flags.extras) objects.extras = true;
  if (app.count("--scans") > 0) objects.scans = flags.scans;
  if (app.count("--scan-size-cm") > 0) {
    SYMFM6D_CHECK(flags.scan_size_cm >= 5 && flags.scan_size_cm <= 20,
                  "--scan-size-cm must be in [5, 20], got ", flags.scan_size_cm);
    objects.scan_size_cm = flags.scan_size_cm;
  }
  if (!flags.objects.empty()) {
    objects.ids.clear();
    for (const std::string& part : core::SplitList(flags.objects)) {
      try {
        objects.ids.push_back(std::stoi(part));
      } catch (const std::exception&) {
        SYMFM6D_THROW("--objects: '", part, "' is not an object id");
      }
    }
    SYMFM6D_CHECK(!objects.ids.empty(), "--objects: empty list");
  }
  const std::vector<render::CatalogueObject> catalogue = render::MakeCatalogue(objects);
  const render::SceneAssets assets = render::MakeSceneAssets(options, common.seed);
  namespace fs = std::filesystem;
  fs::create_directories(flags.out);
  render::YcbWriteOptions ycb_options;
  ycb_options.png_compression = flags.png_compression;
  ycb_options.Check();
  if (format == io::DatasetFormat::kBop) {
    if (!fs::exists(fs::path(flags.out) / "models" / "models_info.json")) {
      render::WriteBopModels(flags.out, catalogue);
    }
    render::WriteBopCameraJson(flags.out, options.Camera(), write_options.depth_scale);
  } else if (format == io::DatasetFormat::kYcbv) {
    render::WriteYcbDatasetFiles(flags.out, catalogue, ycb_options);
  } else {
    render::WriteMvYcbDatasetFiles(flags.out, catalogue, ycb_options);
  }
  const int stale = render::RemoveStaleFormatTemporaries(format, flags.out, flags.split);
  if (stale > 0)
    SYMFM6D_LOG_WARNING("removed {} half-written scene(s) of an interrupted run", stale);
  SYMFM6D_LOG_INFO("{} objects, rig {}, {}x{}, format {}, setup {:.1f} s", catalogue.size(),
                   render::RigTypeName(options.rig.type), options.width, options.height,
                   io::DatasetFormatName(format), setup_timer.ElapsedSeconds());

  std::vector<int> scene_ids, todo;
  for (int i = flags.first_scene; i < flags.first_scene + flags.scenes; ++i) {
    scene_ids.push_back(i);
    std::error_code exists_error;
    if (!fs::is_directory(render::FormatSceneDir(format, flags.out, flags.split, i),
                          exists_error)) {
      todo.push_back(i);
    }
  }
  if (todo.size() < static_cast<size_t>(flags.scenes)) {
    SYMFM6D_LOG_INFO("{} of {} scenes already written; continuing", flags.scenes - todo.size(),
                     flags.scenes);
  }

  std::atomic<size_t> next{0};
  std::atomic<int64_t> views_done{0};
  std::atomic<int64_t> objects_done{0};
  double lost_depth_sum = 0;  // MV-YCB: share of depth pixels beyond its range, summed.
  std::mutex error_mutex;
  std::exception_ptr error;
  std::atomic<bool> failed{false};
  double generate_s = 0, write_s = 0;
  render::SceneTiming stage_s;  // Summed over scenes and threads.
  std::mutex time_mutex;
  core::ProgressBar bar(static_cast<int64_t>(std::max<size_t>(todo.size(), 1)), "generate",
                        "scene");
  core::Timer timer;
  auto worker = [&] {
    double my_generate = 0, my_write = 0, my_lost = 0;
    render::SceneTiming my_stages;
    while (!failed) {
      const size_t k = next++;
      if (k >= todo.size()) break;
      const int scene_id = todo[k];
      try {
        core::Timer step;
        const render::SyntheticScene scene = render::GenerateScene(
            catalogue, assets, options, core::DeriveSeed(common.seed, scene_id));
        my_generate += step.ElapsedSeconds();
        my_stages.placement_s += scene.timing.placement_s;
        my_stages.render_s += scene.timing.render_s;
        my_stages.annotate_s += scene.timing.annotate_s;
        step.Restart();
        double lost = 0;
        if (format == io::DatasetFormat::kBop) {
          render::WriteBopScene(flags.out, flags.split, scene_id, scene, write_options);
        } else if (format == io::DatasetFormat::kYcbv) {
          render::WriteYcbVideo(flags.out, scene_id, scene, ycb_options);
        } else {
          lost = render::WriteMvYcbSequence(flags.out, scene_id, scene, catalogue, ycb_options);
        }
        my_write += step.ElapsedSeconds();
        my_lost += lost;
        views_done += static_cast<int64_t>(scene.views.size());
        objects_done += static_cast<int64_t>(scene.objects.size());
      } catch (...) {
        std::lock_guard<std::mutex> lock(error_mutex);
        if (!error) error = std::current_exception();
        failed = true;
        break;
      }
      bar.Update(1);
    }
    std::lock_guard<std::mutex> lock(time_mutex);
    generate_s += my_generate;
    write_s += my_write;
    stage_s.placement_s += my_stages.placement_s;
    stage_s.render_s += my_stages.render_s;
    stage_s.annotate_s += my_stages.annotate_s;
    lost_depth_sum += my_lost;
  };
  std::vector<std::thread> pool;
  for (int t = 0; t < threads; ++t) pool.emplace_back(worker);
  for (std::thread& thread : pool) thread.join();
  if (todo.empty()) bar.Update(1);
  bar.Finish();
  if (error) std::rethrow_exception(error);
  const double elapsed = timer.ElapsedSeconds();
  if (format == io::DatasetFormat::kYcbv)
    render::WriteYcbItemList(flags.out, flags.split, scene_ids);
  if (format == io::DatasetFormat::kMvYcb) {
    render::WriteMvYcbSplit(flags.out, flags.split, scene_ids);
    if (!todo.empty() && lost_depth_sum / static_cast<double>(todo.size()) > 0.01) {
      SYMFM6D_LOG_WARNING(
          "MV-YCB depth stores at most ~1 m (65536 units per metre): {:.1f} % of the depth "
          "pixels were further and are written as missing; bring the cameras closer (rig "
          "min_distance_m / max_distance_m)",
          100 * lost_depth_sum / static_cast<double>(todo.size()));
    }
  }

  // The preview sheet of scene 0 (regenerated in memory: generation is deterministic).
  const render::SyntheticScene first = render::GenerateScene(
      catalogue, assets, options, core::DeriveSeed(common.seed, flags.first_scene));
  cv::Mat preview_bgr;
  cv::cvtColor(render::MakePreviewSheet(first), preview_bgr, cv::COLOR_RGB2BGR);
  const std::string preview_path = (fs::path(flags.out) / "preview.png").string();
  SYMFM6D_CHECK(cv::imwrite(preview_path, preview_bgr), "cannot write '", preview_path, "'");

  const double views_per_s = elapsed > 0 ? static_cast<double>(views_done) / elapsed : 0.0;
  char line[256];
  std::snprintf(line, sizeof(line),
                "%zu scenes, %lld views, %lld objects in %.2f s: %.1f views/s with PNG writing "
                "(%d threads; per view %.1f ms generate, %.1f ms write, summed over threads)",
                todo.size(), static_cast<long long>(views_done.load()),
                static_cast<long long>(objects_done.load()), elapsed, views_per_s, threads,
                views_done > 0 ? 1000 * generate_s / views_done : 0.0,
                views_done > 0 ? 1000 * write_s / views_done : 0.0);
  SYMFM6D_LOG_INFO("{}", line);
  std::printf("%s\n", line);
  if (!todo.empty() && views_done > 0) {
    std::snprintf(line, sizeof(line),
                  "timing: placement (%s) %.1f ms/scene, render %.1f ms/view, annotate %.1f "
                  "ms/view, write %.1f ms/view (summed over threads)",
                  render::PlacementMethodName(options.placement.method),
                  1000 * stage_s.placement_s / static_cast<double>(todo.size()),
                  1000 * stage_s.render_s / views_done, 1000 * stage_s.annotate_s / views_done,
                  1000 * write_s / views_done);
    SYMFM6D_LOG_INFO("{}", line);
    std::printf("%s\n", line);
  }
  const nlohmann::json info = {{"scenes", flags.scenes},
                               {"first_scene", flags.first_scene},
                               {"format", io::DatasetFormatName(format)},
                               {"split", flags.split},
                               {"seed", common.seed},
                               {"rig", render::RigTypeName(options.rig.type)},
                               {"width", options.width},
                               {"height", options.height},
                               {"objects_min", options.placement.objects_min},
                               {"objects_max", options.placement.objects_max},
                               {"view_sets", options.view_sets},
                               {"depth_noise", options.noise.enabled},
                               {"depth_scale", write_options.depth_scale},
                               {"last_run_views_per_s", views_per_s},
                               {"last_run_threads", threads}};
  WriteFileAtomic((fs::path(flags.out) / "generate_info.json").string(), info.dump(2) + "\n");
}

}  // namespace
}  // namespace symfm6d::apps

int main(int argc, char** argv) {
  using namespace symfm6d::apps;
  CLI::App app(
      "symfm6d_generate: synthetic multi-view scenes of the built-in objects (BOP, YCB-Video or "
      "MV-YCB layout)");
  CommonFlags common;
  GenerateFlags flags;
  common.Add(&app);
  app.add_option("--out", flags.out, "output dataset folder")->required();
  app.add_option("--config", flags.config,
                 "YAML scene options (configs/generate/default.yaml); flags override it");
  app.add_option("--scenes", flags.scenes, "number of scenes (ids 0..N-1)")->capture_default_str();
  app.add_option("--split", flags.split,
                 "split (bop: folder; ycbv: dataset_config/{split}_data_list.txt; mvycb: "
                 "image_sets/{split}.txt)")
      ->capture_default_str();
  app.add_option("--format", flags.format, "output layout: bop, ycbv or mvycb")
      ->capture_default_str();
  app.add_option("--first-scene", flags.first_scene,
                 "id of the first scene (ids first..first+N-1; give each split its own range)")
      ->capture_default_str();
  app.add_option("--rig", flags.rig, "fixcam, wigglecam or symmovcam")->capture_default_str();
  app.add_option("--width", flags.width, "image width, pixels")->capture_default_str();
  app.add_option("--height", flags.height, "image height, pixels")->capture_default_str();
  app.add_option("--objects-min", flags.objects_min, "fewest objects per scene")
      ->capture_default_str();
  app.add_option("--objects-max", flags.objects_max, "most objects per scene")
      ->capture_default_str();
  app.add_option("--view-sets", flags.view_sets, "rig poses per placement")->capture_default_str();
  app.add_option("--threads", flags.threads, "worker threads (0: all cores)")
      ->capture_default_str();
  app.add_flag("--depth-noise", flags.depth_noise, "Kinect-like depth noise");
  app.add_flag("--extras", flags.extras, "also the extra symmetric objects (ids 22-24)");
  app.add_option("--objects", flags.objects,
                 "comma-separated built-in object ids to use (default: all)");
  app.add_option("--scans", flags.scans,
                 "also every mesh of this folder as an object (ids 25+; scripts/fetch_scans.sh)");
  app.add_option("--scan-size-cm", flags.scan_size_cm, "longest side of each scan, 5-20 cm")
      ->capture_default_str();
  app.add_option("--png-compression", flags.png_compression,
                 "zlib level 0-9, -1: OpenCV's fast default")
      ->capture_default_str();
  app.add_flag("--mask-1bit", flags.mask_1bit,
               "masks as 1-bit PNGs (faster; default: 8-bit 0/255 like BOP's files)");
  return RunApp(&app, argc, argv, [&] { RunGenerate(common, flags, app); });
}
