// symfm6d_dataset: is my copy of a dataset sound, and what does a sample look like?
//
//   symfm6d_dataset check DIR [--format bop|ycbv|mvycb] [--split train] [--list FILE]
//   symfm6d_dataset show DIR [--format bop|ycbv|mvycb] [--split train] [--scene 0]
//       [--images 0,1,2] [--out sample.png] [--points-per-view 2048]
//
// check reads every frame a training or evaluation run would read and verifies what can be
// verified: files present and decodable, image sizes agree, rotations orthonormal, object ids
// known, each annotated pose projects the model onto the object's visible mask, depth present.
// It prints a summary (scenes, frames, objects per class, visible fractions) and every problem
// found, one line each naming the file; the exit code is 1 when there is a problem.
// show writes a PNG of one multi-view sample: each view with the sampled points coloured
// by their class, and every object's keypoint targets and centre drawn in.
#include "symfm6d/data/dataset.h"

#include "symfm6d/core/check.h"
#include "symfm6d/core/logging.h"
#include "symfm6d/core/progress.h"
#include "symfm6d/core/text.h"
#include "symfm6d/data/frame_source.h"
#include "symfm6d/engine/visualize.h"
#include "symfm6d/io/bop.h"
#include "symfm6d/io/dataset_format.h"
#include "symfm6d/io/image_io.h"

#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <filesystem>
#include <map>
#include <random>

#include "apps/common/app.h"

namespace symfm6d::apps {
namespace {

namespace fs = std::filesystem;

struct DatasetFlags {
  std::string dir;
  std::string format = "bop";
  std::string split;
  std::string list;
  int scene = 0;
  std::string images = "0,1,2";
  std::string out = "sample.png";
  int points_per_view = 2048;
  int max_problems = 50;
};

// What a check found.
struct Report {
  int64_t scenes = 0, frames = 0;
  std::map<int, int64_t> instances;    ///< Per class.
  std::map<int, double> visib_sum;     ///< Per class, sum of the known visible fractions.
  std::map<int, int64_t> visib_known;  ///< Per class, instances whose visible fraction is known.
  std::vector<std::string> problems;
  void Problem(const std::string& p) { problems.push_back(p); }
};

// Share of the visible mask's pixels inside the box of the projected model (grown by 3 px) of
// any of `cam_from_objs` (several for a class label mask that covers every instance of the
// class): a wrong pose, a wrong model unit or a swapped mask leaves most of the mask outside.
double MaskInsideProjection(const cv::Mat& mask,
                            const geometry::PinholeCamera& camera,
                            const std::vector<geometry::Rigid3d>& cam_from_objs,
                            const Eigen::Matrix3Xd& model_points) {
  std::vector<cv::Rect2d> boxes;
  for (const geometry::Rigid3d& cam_from_obj : cam_from_objs) {
    double u0 = 1e9, v0 = 1e9, u1 = -1e9, v1 = -1e9;
    for (Eigen::Index i = 0; i < model_points.cols(); ++i) {
      const Eigen::Vector3d p = cam_from_obj * Eigen::Vector3d(model_points.col(i));
      if (p.z() <= 1e-6) continue;
      const double u = camera.fx * p.x() / p.z() + camera.cx,
                   v = camera.fy * p.y() / p.z() + camera.cy;
      u0 = std::min(u0, u), u1 = std::max(u1, u), v0 = std::min(v0, v), v1 = std::max(v1, v);
    }
    boxes.emplace_back(u0 - 3, v0 - 3, u1 - u0 + 6, v1 - v0 + 6);
  }
  int64_t inside = 0, total = 0;
  for (int y = 0; y < mask.rows; ++y) {
    const uint8_t* row = mask.ptr<uint8_t>(y);
    for (int x = 0; x < mask.cols; ++x) {
      if (row[x] == 0) continue;
      ++total;
      inside += std::any_of(boxes.begin(), boxes.end(), [&](const cv::Rect2d& box) {
        return x >= box.x && x <= box.x + box.width && y >= box.y && y <= box.y + box.height;
      });
    }
  }
  return total > 0 ? static_cast<double>(inside) / static_cast<double>(total) : 1.0;
}

void CheckBop(const DatasetFlags& flags, Report& report) {
  const data::ObjectModels models = data::LoadBopObjectModels(flags.dir);
  std::set<int> ids;
  for (const auto& [id, m] : models) ids.insert(id);
  std::vector<std::string> splits;
  if (!flags.split.empty()) {
    splits.push_back(flags.split);
  } else {
    for (const auto& entry : fs::directory_iterator(flags.dir)) {
      const std::string name = entry.path().filename().string();
      if (entry.is_directory() && name != "models" &&
          !io::BopDataset(flags.dir, name).SceneIds().empty())
        splits.push_back(name);
    }
    std::sort(splits.begin(), splits.end());
  }
  SYMFM6D_CHECK(!splits.empty(), flags.dir, ": no split folder with scenes");
  for (const std::string& split : splits) {
    const io::BopDataset dataset(flags.dir, split);
    const std::vector<int> scene_ids = dataset.SceneIds();
    core::ProgressBar bar(std::max<int64_t>(1, static_cast<int64_t>(scene_ids.size())),
                          "check " + split, "scene");
    for (int scene_id : scene_ids) {
      ++report.scenes;
      std::optional<io::BopScene> scene;
      try {
        scene.emplace(dataset.ReadScene(scene_id));
        scene->CheckObjectIds(ids);
      } catch (const std::exception& e) {
        report.Problem(e.what());
        bar.Update(1);
        continue;
      }
      for (int im_id : scene->ImageIds()) {
        ++report.frames;
        try {
          const io::BopFrame frame = scene->ReadFrame(im_id, true);
          const io::BopImage& image = frame.annotation;
          if (cv::countNonZero(frame.depth > 0) == 0)
            report.Problem(scene->DepthPath(im_id) + ": depth is all zero");
          for (size_t g = 0; g < image.gt.size(); ++g) {
            const int id = image.gt[g].obj_id;
            ++report.instances[id];
            if (g < image.gt_info.size()) {  // Without scene_gt_info.json it is unknown.
              report.visib_sum[id] += image.gt_info[g].visib_fract;
              ++report.visib_known[id];
            }
            if (g >= frame.masks_visib.size() || frame.masks_visib[g].empty()) continue;
            const double share =
                MaskInsideProjection(frame.masks_visib[g], frame.camera, {image.gt[g].cam_from_obj},
                                     models.at(id).model_points);
            if (share < 0.9) {
              char line[160];
              std::snprintf(line, sizeof(line),
                            ": gt %zu (obj_id %d): only %.0f %% of its visible mask lies where "
                            "the annotated pose projects the model",
                            g, id, 100 * share);
              report.Problem(scene->MaskVisibPath(im_id, static_cast<int>(g)) + line);
            }
          }
        } catch (const std::exception& e) {
          report.Problem(e.what());
        }
      }
      bar.Update(1);
    }
    bar.Finish();
  }
}

// YCB-Video and MV-YCB through data::FrameSource: every frame of the split (ycbv: of the list,
// or every frame under data/ and data_syn/; mvycb: of image_sets/{split}.txt, or of every
// image_sets/*.txt).
void CheckFrames(const DatasetFlags& flags, io::DatasetFormat format, Report& report) {
  const data::ObjectModels models = data::LoadObjectModels(format, flags.dir);
  std::vector<std::string> splits;
  if (!flags.list.empty()) {
    splits.push_back(flags.list);
  } else if (!flags.split.empty() || format == io::DatasetFormat::kYcbv) {
    splits.push_back(flags.split);
  } else {
    const fs::path sets = fs::path(flags.dir) / "image_sets";
    SYMFM6D_CHECK(fs::is_directory(sets), flags.dir, ": no image_sets/ folder (give --split)");
    for (const auto& entry : fs::directory_iterator(sets)) {
      if (entry.path().extension() == ".txt") splits.push_back(entry.path().stem().string());
    }
    std::sort(splits.begin(), splits.end());
  }
  for (const std::string& split : splits) {
    const std::shared_ptr<const data::FrameSource> source =
        data::OpenFrameSource(format, flags.dir, split);
    const std::vector<int> scene_ids = source->SceneIds();
    core::ProgressBar bar(std::max<int64_t>(1, static_cast<int64_t>(scene_ids.size())),
                          "check " + (split.empty() ? std::string("all") : split), "scene");
    for (const int scene_id : scene_ids) {
      ++report.scenes;
      for (const int image_id : source->ImageIds(scene_id, false)) {
        ++report.frames;
        try {
          const data::SourceFrame frame = source->ReadFrame(scene_id, image_id);
          if (cv::countNonZero(frame.depth > 0) == 0)
            report.Problem(frame.where + ": depth is all zero");
          for (size_t k = 0; k < frame.objects.size(); ++k) {
            const data::FrameObject& object = frame.objects[k];
            ++report.instances[object.obj_id];
            const bool visible = cv::countNonZero(object.mask_visib) > 0;
            // YCB-Video and MV-YCB frames carry no visible fraction (a label image, not the
            // object's full projection): it is reported as unknown, not made up.
            if (object.visib_fract >= 0) {
              report.visib_sum[object.obj_id] += object.visib_fract;
              ++report.visib_known[object.obj_id];
            }
            const auto model = models.find(object.obj_id);
            if (model == models.end()) {
              report.Problem(frame.where + ": object " + std::to_string(k) + " has class id " +
                             std::to_string(object.obj_id) + ", which has no object model");
              continue;
            }
            if (!visible) continue;
            // Class label masks cover every instance of the class.
            std::vector<geometry::Rigid3d> poses;
            for (const data::FrameObject& other : frame.objects) {
              if (other.obj_id == object.obj_id) poses.push_back(other.cam_from_obj);
            }
            const double share = MaskInsideProjection(object.mask_visib, frame.camera, poses,
                                                      model->second.model_points);
            if (share < 0.9) {
              char line[200];
              std::snprintf(line, sizeof(line),
                            ": object %zu (class %d): only %.0f %% of its labelled pixels lie "
                            "where the annotated pose projects the model",
                            k, object.obj_id, 100 * share);
              report.Problem(frame.where + line);
            }
          }
        } catch (const std::exception& e) {
          report.Problem(e.what());
        }
      }
      bar.Update(1);
    }
    bar.Finish();
  }
}

int RunCheck(const DatasetFlags& flags) {
  Report report;
  if (io::ParseDatasetFormat(flags.format, "--format") == io::DatasetFormat::kBop) {
    CheckBop(flags, report);
  } else {
    CheckFrames(flags, io::ParseDatasetFormat(flags.format, "--format"), report);
  }
  std::printf("%s (%s): %lld scenes, %lld frames\n", flags.dir.c_str(), flags.format.c_str(),
              static_cast<long long>(report.scenes), static_cast<long long>(report.frames));
  std::printf("| class | instances | mean visible fraction |\n|--:|--:|--:|\n");
  for (const auto& [id, n] : report.instances) {
    const int64_t known = report.visib_known[id];
    char visib[32] = "n/a";
    if (known > 0) {
      std::snprintf(visib, sizeof(visib), "%.2f",
                    report.visib_sum[id] / static_cast<double>(known));
    }
    std::printf("| %d | %lld | %s |\n", id, static_cast<long long>(n), visib);
  }
  if (std::any_of(report.instances.begin(), report.instances.end(),
                  [&](const auto& item) { return report.visib_known[item.first] < item.second; })) {
    std::printf(
        "n/a or partial: this layout has no visible fraction for some objects (BOP: no "
        "scene_gt_info.json; YCB-Video and MV-YCB: label images only)\n");
  }
  if (report.problems.empty()) {
    std::printf("no problems found\n");
    return 0;
  }
  std::printf("%zu problem(s):\n", report.problems.size());
  for (size_t i = 0; i < report.problems.size() && static_cast<int>(i) < flags.max_problems; ++i)
    std::printf("  %s\n", report.problems[i].c_str());
  if (static_cast<int>(report.problems.size()) > flags.max_problems)
    std::printf("  ... and %zu more\n", report.problems.size() - flags.max_problems);
  return 1;
}

void RunShow(const CommonFlags& common, const DatasetFlags& flags) {
  data::DatasetOptions options;
  options.format = io::ParseDatasetFormat(flags.format, "--format");
  options.dataset_dir = flags.dir;
  options.split = flags.split.empty() ? "train" : flags.split;
  options.scene_ids = {flags.scene};
  options.num_views = 1;
  options.sample.sampling.points_per_view = flags.points_per_view;
  options.sample.sampling.min_points = 1;
  options.seed = common.seed;
  const data::MultiViewDataset dataset(options, data::LoadObjectModels(options.format, flags.dir));
  data::ViewGroup group{flags.scene, {}};
  for (const std::string& id : core::SplitList(flags.images))
    group.image_ids.push_back(std::stoi(id));
  // The RandLA-Net pyramid keeps a quarter per layer; its last layer needs knn points.
  const int needed = (16 * 64 + static_cast<int>(group.image_ids.size()) - 1) /
                     static_cast<int>(group.image_ids.size());
  SYMFM6D_CHECK(flags.points_per_view >= needed, "--points-per-view ", flags.points_per_view,
                " is too few for ", group.image_ids.size(), " view(s); use at least ", needed);
  std::vector<preprocess::ObjectTarget> objects;
  const std::vector<preprocess::ViewInput> views = dataset.ReadViews(group, &objects, common.seed);
  std::mt19937_64 rng(common.seed);
  preprocess::SampleOptions sample_options = options.sample;
  const std::optional<preprocess::Sample> sample =
      preprocess::BuildSample(views, objects, sample_options, rng);
  SYMFM6D_CHECK(sample.has_value(), "a view has too few pixels with depth");
  std::vector<cv::Mat> tiles;
  const int n = sample->points_per_view;
  for (size_t v = 0; v < views.size(); ++v) {
    cv::Mat bgr;
    cv::cvtColor(views[v].rgb, bgr, cv::COLOR_RGB2BGR);
    bgr = bgr * 0.5;
    const int scale = std::max(1, bgr.cols / 320);
    for (int i = 0; i < n; ++i) {
      const int p = sample->choose[v][i];
      const int label = sample->targets.labels[v * n + i];
      const cv::Scalar colour = label > 0 ? engine::ClassColour(label) : cv::Scalar(140, 140, 140);
      cv::circle(bgr, {p % bgr.cols, p / bgr.cols}, scale, colour, cv::FILLED);
    }
    // Keypoint targets (crosses) and centres (circles) in view v.
    const geometry::Rigid3d camv_from_cam0 =
        views[v].world_from_cam.Inverse() * views[0].world_from_cam;
    for (const preprocess::ObjectTarget& o : objects) {
      const cv::Scalar colour = engine::ClassColour(o.class_id);
      auto project = [&](const Eigen::Vector3d& p_obj) {
        const Eigen::Vector3d p = camv_from_cam0 * (o.cam0_from_obj * p_obj);
        return cv::Point(static_cast<int>(views[v].camera.fx * p.x() / p.z() + views[v].camera.cx),
                         static_cast<int>(views[v].camera.fy * p.y() / p.z() + views[v].camera.cy));
      };
      for (Eigen::Index k = 0; k < o.keypoints_in_obj.cols(); ++k)
        cv::drawMarker(bgr, project(o.keypoints_in_obj.col(k)), colour, cv::MARKER_CROSS, 6 * scale,
                       scale);
      cv::circle(bgr, project(o.centre_in_obj), 4 * scale, colour, scale);
    }
    tiles.push_back(bgr);
  }
  cv::Mat sheet;
  cv::hconcat(tiles, sheet);
  io::WriteImageAtomic(flags.out, sheet);
  std::printf("scene %d images %s: %zu objects, %d points per view; wrote %s\n", flags.scene,
              flags.images.c_str(), objects.size(), n, flags.out.c_str());
}

}  // namespace
}  // namespace symfm6d::apps

int main(int argc, char** argv) {
  using namespace symfm6d::apps;
  CLI::App app("symfm6d_dataset: check a dataset, or draw one multi-view sample");
  app.require_subcommand(1);
  CommonFlags common;
  DatasetFlags flags;
  common.Add(&app);
  CLI::App* check = app.add_subcommand("check", "verify every frame a run would read");
  check->add_option("dir", flags.dir, "dataset root")->required();
  check->add_option("--format", flags.format, "bop, ycbv or mvycb")->capture_default_str();
  check->add_option("--split", flags.split,
                    "one split (default: every split; ycbv: every frame under data/ and "
                    "data_syn/)");
  check->add_option("--list", flags.list, "ycbv: an image-set list file");
  check->add_option("--max-problems", flags.max_problems, "problems printed")
      ->capture_default_str();
  CLI::App* show = app.add_subcommand("show", "draw one multi-view sample to a PNG");
  show->add_option("dir", flags.dir, "dataset root")->required();
  show->add_option("--format", flags.format, "bop, ycbv or mvycb")->capture_default_str();
  show->add_option("--split", flags.split, "split (default train)");
  show->add_option("--scene", flags.scene, "scene id")->capture_default_str();
  show->add_option("--images", flags.images, "image ids, view 0 first")->capture_default_str();
  show->add_option("--points-per-view", flags.points_per_view, "sampled points per view")
      ->capture_default_str();
  show->add_option("--out", flags.out, "PNG to write")->capture_default_str();
  int code = 0;
  const int status = RunApp(&app, argc, argv, [&] {
    symfm6d::core::SetLogLevel(symfm6d::core::ParseLogLevel(common.log_level));
    if (check->parsed()) {
      code = RunCheck(flags);
    } else {
      RunShow(common, flags);
    }
  });
  return status != 0 ? status : code;
}
