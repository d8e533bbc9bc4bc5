// symfm6d_generate: synthetic multi-view RGB-D scenes of the built-in objects, in BOP format.
//
//   symfm6d_generate --out data/mv_fixcam --scenes 100 --seed 0 --rig fixcam|wigglecam|symmovcam
//       [--config configs/generate/default.yaml] [--width 640 --height 480]
//       [--objects-min 8 --objects-max 16] [--view-sets 1] [--threads 2] [--depth-noise]
//       [--objects 1,2,13] [--split train]
//
// Writes OUT/models/ (PLY in mm, models_info.json with the exact symmetries), OUT/camera.json,
// OUT/{split}/{scene:06d}/ (see symfm6d/render/bop_writer.h), OUT/preview.png (RGB, coloured
// depth and instance labels of every view of scene 0) and OUT/generate_info.json. Scenes already
// on disk are kept, so an interrupted run continues where it stopped; scene i is generated from
// core::DeriveSeed(seed, i), whatever the thread count or the order.
#include "symfm6d/core/check.h"
#include "symfm6d/core/logging.h"
#include "symfm6d/core/progress.h"
#include "symfm6d/core/random.h"
#include "symfm6d/core/text.h"
#include "symfm6d/core/timer.h"
#include "symfm6d/render/bop_writer.h"
#include "symfm6d/render/generator.h"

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
  std::string rig = "fixcam";
  int width = 640, height = 480;
  int objects_min = 8, objects_max = 16;
  int view_sets = 1;
  int threads = 0;
  bool depth_noise = false;
  bool extras = false;
  std::string objects;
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
  options.Check();
  render::BopWriteOptions write_options;
  write_options.png_compression = flags.png_compression;
  write_options.bilevel_masks = flags.mask_1bit;
  write_options.Check();
  const int threads =
      flags.threads > 0 ? flags.threads : std::max(1u, std::thread::hardware_concurrency());

  core::Timer setup_timer;
  std::vector<render::CatalogueObject> catalogue = render::BuiltinCatalogue(flags.extras);
  if (!flags.objects.empty()) {
    std::vector<render::CatalogueObject> chosen;
    for (const std::string& part : core::SplitList(flags.objects)) {
      int id = 0;
      try {
        id = std::stoi(part);
      } catch (const std::exception&) {
        SYMFM6D_THROW("--objects: '", part, "' is not an object id");
      }
      auto it = std::find_if(catalogue.begin(), catalogue.end(),
                             [&](const render::CatalogueObject& o) { return o.obj_id == id; });
      SYMFM6D_CHECK(it != catalogue.end(), "--objects: no built-in object ", id, " (1-21",
                    flags.extras ? ", 22-24" : "; 22-24 with --extras", ")");
      chosen.push_back(*it);
    }
    SYMFM6D_CHECK(!chosen.empty(), "--objects: empty list");
    catalogue = std::move(chosen);
  }
  const render::SceneAssets assets = render::MakeSceneAssets(options, common.seed);
  namespace fs = std::filesystem;
  fs::create_directories(flags.out);
  if (!fs::exists(fs::path(flags.out) / "models" / "models_info.json")) {
    render::WriteBopModels(flags.out, catalogue);
  }
  render::WriteBopCameraJson(flags.out, options.Camera(), write_options.depth_scale);
  const int stale = render::RemoveStaleSceneTemporaries(flags.out, flags.split);
  if (stale > 0)
    SYMFM6D_LOG_WARNING("removed {} half-written scene(s) of an interrupted run", stale);
  SYMFM6D_LOG_INFO("{} objects, rig {}, {}x{}, setup {:.1f} s", catalogue.size(),
                   render::RigTypeName(options.rig.type), options.width, options.height,
                   setup_timer.ElapsedSeconds());

  std::vector<int> todo;
  for (int i = 0; i < flags.scenes; ++i) {
    if (!render::BopSceneExists(flags.out, flags.split, i)) todo.push_back(i);
  }
  if (todo.size() < static_cast<size_t>(flags.scenes)) {
    SYMFM6D_LOG_INFO("{} of {} scenes already written; continuing", flags.scenes - todo.size(),
                     flags.scenes);
  }

  std::atomic<size_t> next{0};
  std::atomic<int64_t> views_done{0};
  std::atomic<int64_t> objects_done{0};
  std::mutex error_mutex;
  std::exception_ptr error;
  std::atomic<bool> failed{false};
  double generate_s = 0, write_s = 0;
  std::mutex time_mutex;
  core::ProgressBar bar(static_cast<int64_t>(std::max<size_t>(todo.size(), 1)), "generate",
                        "scene");
  core::Timer timer;
  auto worker = [&] {
    double my_generate = 0, my_write = 0;
    while (!failed) {
      const size_t k = next++;
      if (k >= todo.size()) break;
      const int scene_id = todo[k];
      try {
        core::Timer step;
        const render::SyntheticScene scene = render::GenerateScene(
            catalogue, assets, options, core::DeriveSeed(common.seed, scene_id));
        my_generate += step.ElapsedSeconds();
        step.Restart();
        render::WriteBopScene(flags.out, flags.split, scene_id, scene, write_options);
        my_write += step.ElapsedSeconds();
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
  };
  std::vector<std::thread> pool;
  for (int t = 0; t < threads; ++t) pool.emplace_back(worker);
  for (std::thread& thread : pool) thread.join();
  if (todo.empty()) bar.Update(1);
  bar.Finish();
  if (error) std::rethrow_exception(error);
  const double elapsed = timer.ElapsedSeconds();

  // The preview sheet of scene 0 (regenerated in memory: generation is deterministic).
  const render::SyntheticScene first =
      render::GenerateScene(catalogue, assets, options, core::DeriveSeed(common.seed, 0));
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
  const nlohmann::json info = {{"scenes", flags.scenes},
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
      "symfm6d_generate: synthetic multi-view scenes of the built-in objects (BOP format)");
  CommonFlags common;
  GenerateFlags flags;
  common.Add(&app);
  app.add_option("--out", flags.out, "output dataset folder")->required();
  app.add_option("--config", flags.config,
                 "YAML scene options (configs/generate/default.yaml); flags override it");
  app.add_option("--scenes", flags.scenes, "number of scenes (ids 0..N-1)")->capture_default_str();
  app.add_option("--split", flags.split, "split folder")->capture_default_str();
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
  app.add_option("--png-compression", flags.png_compression,
                 "zlib level 0-9, -1: OpenCV's fast default")
      ->capture_default_str();
  app.add_flag("--mask-1bit", flags.mask_1bit,
               "masks as 1-bit PNGs (faster; default: 8-bit 0/255 like BOP's files)");
  return RunApp(&app, argc, argv, [&] { RunGenerate(common, flags, app); });
}
