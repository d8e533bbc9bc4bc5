#include "symfm6d/data/frame_source.h"

#include "symfm6d/core/check.h"
#include "symfm6d/core/logging.h"
#include "symfm6d/core/random.h"
#include "symfm6d/geometry/synthetic.h"
#include "symfm6d/io/bop.h"
#include "symfm6d/io/mvycb.h"
#include "symfm6d/io/text_io.h"
#include "symfm6d/io/ycb.h"
#include "symfm6d/mesh/keypoints.h"
#include "symfm6d/mesh/mesh.h"

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <map>
#include <random>

namespace symfm6d::data {
namespace {

namespace fs = std::filesystem;

bool IsFile(const fs::path& path) {
  std::error_code error;
  return fs::is_regular_file(path, error);
}

cv::Mat ClassMask(const cv::Mat& label, int class_id) {
  cv::Mat mask = label == class_id;  // CV_8UC1 0/255 for CV_8U and CV_16U labels alike.
  return mask;
}

// ---------------------------------------------------------------------------------------------
// BOP.

class BopFrameSource final : public FrameSource {
 public:
  BopFrameSource(const std::string& dataset_dir, const std::string& split)
      : dataset_(dataset_dir, split) {
    for (const int scene_id : dataset_.SceneIds()) {
      scenes_.emplace(scene_id, dataset_.ReadScene(scene_id));
    }
  }
  io::DatasetFormat format() const override { return io::DatasetFormat::kBop; }
  std::vector<int> SceneIds() const override {
    std::vector<int> ids;
    for (const auto& [id, scene] : scenes_) ids.push_back(id);
    return ids;
  }
  std::vector<int> ImageIds(int scene_id, bool multi_view) const override {
    const io::BopScene& scene = Scene(scene_id);
    return multi_view ? scene.ImagesWithCameraPoses() : scene.ImageIds();
  }
  SourceFrame ReadFrame(int scene_id, int image_id) const override {
    const io::BopScene& scene = Scene(scene_id);
    io::BopFrame frame = scene.ReadFrame(image_id, /*read_masks_visib=*/true);
    SourceFrame out;
    out.where = scene.dir() + " image " + std::to_string(image_id);
    out.rgb = std::move(frame.color);
    out.depth = std::move(frame.depth);
    out.camera = frame.camera;
    out.world_from_cam = frame.annotation.world_from_cam;
    for (size_t k = 0; k < frame.annotation.gt.size(); ++k) {
      FrameObject object;
      object.obj_id = frame.annotation.gt[k].obj_id;
      object.cam_from_obj = frame.annotation.gt[k].cam_from_obj;
      if (k < frame.annotation.gt_info.size()) {
        object.visib_fract = frame.annotation.gt_info[k].visib_fract;
      }
      object.mask_visib = std::move(frame.masks_visib[k]);
      out.objects.push_back(std::move(object));
    }
    return out;
  }
  std::string SceneName(int scene_id) const override { return dataset_.SceneDir(scene_id); }
  void CheckObjectIds(int scene_id, const std::set<int>& known) const override {
    Scene(scene_id).CheckObjectIds(known);
  }

 private:
  const io::BopScene& Scene(int scene_id) const {
    const auto it = scenes_.find(scene_id);
    SYMFM6D_CHECK(it != scenes_.end(), "scene folder '", dataset_.SceneDir(scene_id),
                  "' is not in the dataset");
    return it->second;
  }
  io::BopDataset dataset_;
  std::map<int, io::BopScene> scenes_;
};

// ---------------------------------------------------------------------------------------------
// YCB-Video.

// The list file of a YCB-Video split: `split` itself when it is a file, else
// ROOT/dataset_config/{split}_data_list.txt, else ROOT/image_sets/{split}.txt.
std::optional<std::string> YcbListOfSplit(const std::string& root, const std::string& split) {
  if (IsFile(split)) return split;
  const fs::path config = fs::path(root) / "dataset_config" / (split + "_data_list.txt");
  if (IsFile(config)) return config.string();
  const fs::path sets = fs::path(root) / "image_sets" / (split + ".txt");
  if (IsFile(sets)) return sets.string();
  return std::nullopt;
}

class YcbFrameSource final : public FrameSource {
 public:
  YcbFrameSource(const std::string& root, const std::string& split) : root_(root) {
    std::error_code error;
    SYMFM6D_CHECK(fs::is_directory(root, error), "dataset folder '", root, "' does not exist");
    std::vector<std::string> items;
    if (split.empty()) {
      list_ = (fs::path(root) / "data").string() + " and data_syn/";
      items = ScanItems(root);
    } else {
      list_ = ResolveList(root, split);
      items = io::ReadYcbItemList(list_);
    }
    for (const std::string& item : items) {
      // "data/XXXX/YYYYYY" or "data_syn/NNNNNN".
      if (item.rfind("data_syn/", 0) == 0) {
        frames_[kYcbSyntheticScene].push_back(std::stoi(item.substr(9)));
      } else {
        frames_[std::stoi(item.substr(5, 4))].push_back(std::stoi(item.substr(10)));
      }
      widths_[item.rfind("data_syn/", 0) == 0 ? kYcbSyntheticScene : std::stoi(item.substr(5, 4))] =
          static_cast<int>(item.size() - item.rfind('/') - 1);
    }
    for (auto& [scene, frames] : frames_) {
      std::sort(frames.begin(), frames.end());
      frames.erase(std::unique(frames.begin(), frames.end()), frames.end());
    }
    SYMFM6D_CHECK(!frames_.empty(), "YCB-Video list '", list_, "' names no frame");
  }
  io::DatasetFormat format() const override { return io::DatasetFormat::kYcbv; }
  std::vector<int> SceneIds() const override {
    std::vector<int> ids;
    for (const auto& [id, frames] : frames_) ids.push_back(id);
    return ids;
  }
  std::vector<int> ImageIds(int scene_id, bool multi_view) const override {
    // data_syn frames are unrelated single views; every data/ frame has a camera pose in the
    // released meta files (checked when read).
    if (multi_view && scene_id == kYcbSyntheticScene) return {};
    const auto it = frames_.find(scene_id);
    return it == frames_.end() ? std::vector<int>{} : it->second;
  }
  SourceFrame ReadFrame(int scene_id, int image_id) const override {
    const std::string item = Item(scene_id, image_id);
    const io::YcbFrame frame = io::ReadYcbFrame(root_, item);
    SourceFrame out;
    out.where = io::YcbItemPrefix(root_, item);
    out.rgb = frame.color;
    out.depth = frame.depth;
    out.camera = frame.camera;
    if (frame.meta.cam_from_world.has_value()) {
      out.world_from_cam = frame.meta.cam_from_world->Inverse();
    }
    for (int k = 0; k < frame.meta.num_objects(); ++k) {
      FrameObject object;
      object.obj_id = frame.meta.cls_indexes[static_cast<size_t>(k)];
      object.cam_from_obj = frame.meta.cam_from_obj[static_cast<size_t>(k)];
      object.mask_visib = ClassMask(frame.label, object.obj_id);
      out.objects.push_back(std::move(object));
    }
    return out;
  }
  std::string SceneName(int scene_id) const override {
    return scene_id == kYcbSyntheticScene ? (fs::path(root_) / "data_syn").string()
                                          : io::YcbItemPrefix(root_, Item(scene_id, -1, false));
  }

 private:
  // Every {item}-meta.mat under data/XXXX/ and data_syn/, sorted.
  static std::vector<std::string> ScanItems(const std::string& root) {
    std::vector<std::string> items;
    std::error_code error;
    const fs::path data = fs::path(root) / "data";
    if (fs::is_directory(data, error)) {
      for (const fs::directory_entry& video : fs::directory_iterator(data)) {
        const std::string name = video.path().filename().string();
        if (video.is_directory() && name.size() == 4 && name[0] != '.') {
          for (std::string& item : io::ListYcbFolderItems(root, "data/" + name)) {
            items.push_back(std::move(item));
          }
        }
      }
    }
    for (std::string& item : io::ListYcbFolderItems(root, "data_syn")) {
      items.push_back(std::move(item));
    }
    std::sort(items.begin(), items.end());
    return items;
  }
  static std::string ResolveList(const std::string& root, const std::string& split) {
    if (const std::optional<std::string> list = YcbListOfSplit(root, split)) return *list;
    SYMFM6D_THROW("YCB-Video split '", split, "': neither '",
                  (fs::path(root) / "dataset_config" / (split + "_data_list.txt")).string(),
                  "' nor '", (fs::path(root) / "image_sets" / (split + ".txt")).string(),
                  "' exists (give a list file as the split)");
  }
  // "data/XXXX/YYYYYY" (the frame number with the list's digit count) or "data_syn/NNNNNN".
  std::string Item(int scene_id, int image_id, bool with_frame = true) const {
    char video[16];
    std::snprintf(video, sizeof(video), "%04d", scene_id);
    std::string item = scene_id == kYcbSyntheticScene ? "data_syn" : "data/" + std::string(video);
    if (!with_frame) return item;
    const auto width = widths_.find(scene_id);
    char frame[32];
    std::snprintf(frame, sizeof(frame), "%0*d", width == widths_.end() ? 6 : width->second,
                  image_id);
    return item + "/" + frame;
  }
  std::string root_;
  std::string list_;
  std::map<int, std::vector<int>> frames_;
  std::map<int, int> widths_;  ///< Digits of the frame numbers per scene, as listed.
};

// ---------------------------------------------------------------------------------------------
// MV-YCB.

class MvYcbFrameSource final : public FrameSource {
 public:
  MvYcbFrameSource(const std::string& root, const std::string& split) : dataset_(root) {
    for (const int sequence : dataset_.ReadSplit(split)) {
      std::vector<int> frames;
      std::error_code error;
      const fs::path poses = fs::path(dataset_.SequenceDir(sequence)) / "poses";
      SYMFM6D_CHECK(fs::is_directory(poses, error), "MV-YCB sequence '",
                    dataset_.SequenceDir(sequence), "' (image_sets/", split,
                    ".txt) has no poses/ folder");
      for (const fs::directory_entry& entry : fs::directory_iterator(poses)) {
        const std::string name = entry.path().filename().string();
        // pose{NNNN}.yaml
        if (name.size() > 9 && name.rfind("pose", 0) == 0 &&
            name.compare(name.size() - 5, 5, ".yaml") == 0) {
          try {
            frames.push_back(std::stoi(name.substr(4, name.size() - 9)));
          } catch (const std::exception&) {
            SYMFM6D_THROW("MV-YCB pose file '", entry.path().string(),
                          "' is not named pose{NNNN}.yaml");
          }
        }
      }
      std::sort(frames.begin(), frames.end());
      frames_[sequence] = std::move(frames);
    }
    SYMFM6D_CHECK(!frames_.empty(), "MV-YCB split '", split, "' of '", root, "' names no sequence");
  }
  io::DatasetFormat format() const override { return io::DatasetFormat::kMvYcb; }
  std::vector<int> SceneIds() const override {
    std::vector<int> ids;
    for (const auto& [id, frames] : frames_) ids.push_back(id);
    return ids;
  }
  std::vector<int> ImageIds(int scene_id, bool /*multi_view*/) const override {
    const auto it = frames_.find(scene_id);
    return it == frames_.end() ? std::vector<int>{} : it->second;
  }
  SourceFrame ReadFrame(int scene_id, int image_id) const override {
    const io::MvYcbFrame frame = dataset_.ReadFrame(scene_id, image_id);
    SourceFrame out;
    out.where = dataset_.PosePath(scene_id, image_id);
    out.rgb = frame.color;
    out.depth = frame.depth;
    out.camera = frame.camera;
    out.world_from_cam = frame.pose.world_from_cam;
    for (const io::MvYcbObject& pose_object : frame.pose.objects) {
      FrameObject object;
      object.obj_id = pose_object.cls_id;
      object.cam_from_obj = pose_object.cam_from_obj;
      object.mask_visib = ClassMask(frame.label, object.obj_id);
      out.objects.push_back(std::move(object));
    }
    return out;
  }
  std::string SceneName(int scene_id) const override { return dataset_.SequenceDir(scene_id); }
  std::vector<ViewGroup> FixedGroups(int scene_id,
                                     const std::vector<int>& images,
                                     int num_views) const override {
    std::vector<ViewGroup> groups;
    if (static_cast<int>(images.size()) < num_views) return groups;
    for (const std::vector<int>& frames :
         io::MvYcbViewGroups(num_views, std::min(3, num_views), images.front())) {
      const bool present = std::all_of(frames.begin(), frames.end(), [&](int frame) {
        return std::binary_search(images.begin(), images.end(), frame);
      });
      if (present) groups.push_back({scene_id, frames});
    }
    return groups;
  }

 private:
  io::MvYcbDataset dataset_;
  std::map<int, std::vector<int>> frames_;
};

}  // namespace

std::vector<ViewGroup> FrameSource::FixedGroups(int scene_id,
                                                const std::vector<int>& images,
                                                int num_views) const {
  std::vector<ViewGroup> groups;
  const size_t v = static_cast<size_t>(num_views);
  for (size_t start = 0; start + v <= images.size(); start += v) {
    groups.push_back(
        {scene_id, std::vector<int>(images.begin() + static_cast<std::ptrdiff_t>(start),
                                    images.begin() + static_cast<std::ptrdiff_t>(start + v))});
  }
  return groups;
}

void FrameSource::CheckObjectIds(int /*scene_id*/, const std::set<int>& /*known*/) const {}

std::shared_ptr<const FrameSource> OpenFrameSource(io::DatasetFormat format,
                                                   const std::string& dataset_dir,
                                                   const std::string& split) {
  switch (format) {
    case io::DatasetFormat::kBop:
      return std::make_shared<BopFrameSource>(dataset_dir, split);
    case io::DatasetFormat::kYcbv:
      return std::make_shared<YcbFrameSource>(dataset_dir, split);
    case io::DatasetFormat::kMvYcb:
      return std::make_shared<MvYcbFrameSource>(dataset_dir, split);
  }
  SYMFM6D_THROW("OpenFrameSource: unknown format");
}

bool SplitExists(io::DatasetFormat format,
                 const std::string& dataset_dir,
                 const std::string& split) {
  std::error_code error;
  switch (format) {
    case io::DatasetFormat::kBop:
      return fs::is_directory(fs::path(dataset_dir) / split, error);
    case io::DatasetFormat::kYcbv:
      return split.empty() || YcbListOfSplit(dataset_dir, split).has_value();
    case io::DatasetFormat::kMvYcb:
      return IsFile(fs::path(dataset_dir) / "image_sets" / (split + ".txt"));
  }
  return false;
}

ObjectModels LoadYcbStyleObjectModels(io::DatasetFormat format,
                                      const std::string& dataset_dir,
                                      const ObjectModelOptions& options) {
  options.Check();
  SYMFM6D_CHECK(format != io::DatasetFormat::kBop,
                "LoadYcbStyleObjectModels: use LoadBopObjectModels for BOP datasets");
  const fs::path root(dataset_dir);
  std::error_code error;
  SYMFM6D_CHECK(fs::is_directory(root, error), "dataset folder '", dataset_dir, "' does not exist");
  const bool ycbv = format == io::DatasetFormat::kYcbv;
  fs::path classes_path;
  if (ycbv) {
    classes_path = root / "dataset_config" / "classes.txt";
    if (!IsFile(classes_path) && IsFile(root / "image_sets" / "classes.txt")) {
      classes_path = root / "image_sets" / "classes.txt";
    }
  } else {
    classes_path = root / "dataset_config" / "classes_with_numbers.txt";
  }
  SYMFM6D_CHECK(IsFile(classes_path), "class list '", classes_path.string(), "' does not exist");
  const std::vector<std::string> names = io::ReadNonEmptyLines(classes_path.string());

  std::map<int, geometry::BopModelInfo> infos;
  std::map<std::string, geometry::ObjectSymmetry> reference_symmetries;
  const fs::path info_path = root / "models" / "models_info.json";
  const fs::path symmetries_path = root / "dataset_config" / "symmetries.txt";
  if (IsFile(info_path)) {
    infos = geometry::ReadBopModelsInfo(info_path.string());
  } else if (IsFile(symmetries_path)) {
    reference_symmetries = geometry::ReadReferenceSymmetries(symmetries_path.string());
  } else {
    SYMFM6D_LOG_WARNING("{}: neither {} nor {}: every object is treated as non-symmetric",
                        dataset_dir, info_path.string(), symmetries_path.string());
  }

  const std::string kps_name = "_" + std::to_string(options.num_keypoints) + "_kps.txt";
  ObjectModels models;
  for (size_t line = 0; line < names.size(); ++line) {
    const int class_id = static_cast<int>(line) + 1;
    const std::string& name = names[line];
    const std::string short_name = io::MvYcbClasses::ShortName(name);
    const fs::path points_path = root / "models" / name / "points.xyz";
    if (!IsFile(points_path)) continue;
    std::vector<fs::path> kps_dirs;
    std::string file_name = name;
    if (ycbv) {
      kps_dirs = {root / "dataset_config" / "ycb_kps", root / "ycb_kps"};
    } else {
      kps_dirs = {root / "obj_kps"};
      file_name = short_name;
    }
    ObjectModel model;
    model.class_id = class_id;
    model.name = name;
    const Eigen::Matrix3Xd points = io::ReadXyzPoints(points_path.string());
    SYMFM6D_CHECK(points.cols() >= options.num_keypoints, "model points '", points_path.string(),
                  "' hold ", points.cols(), " points, fewer than ", options.num_keypoints,
                  " keypoints");
    const mesh::BoundingBox box = mesh::ComputeBoundingBox(points);
    model.centre_in_obj = box.centre();
    bool have_keypoints = false;
    for (const fs::path& dir : kps_dirs) {
      if (!have_keypoints && IsFile(dir / (file_name + kps_name))) {
        model.keypoints_in_obj =
            io::ReadKeypoints((dir / (file_name + kps_name)).string(), options.num_keypoints);
        have_keypoints = true;
        if (IsFile(dir / (file_name + "_corners.txt"))) {
          model.centre_in_obj =
              io::ReadCenterFromCorners((dir / (file_name + "_corners.txt")).string());
        }
      }
    }
    if (!have_keypoints) {
      model.keypoints_in_obj = geometry::FarthestPointSample(points, options.num_keypoints);
    }
    if (const auto info = infos.find(class_id); info != infos.end()) {
      model.symmetry = info->second.symmetry;
      model.diameter_m = info->second.diameter_mm / 1000.0;
    } else if (const auto sym = reference_symmetries.find(name);
               sym != reference_symmetries.end()) {
      model.symmetry = sym->second;
    } else if (const auto short_sym = reference_symmetries.find(short_name);
               short_sym != reference_symmetries.end()) {
      model.symmetry = short_sym->second;
    }
    model.hypotheses = geometry::SymmetryHypotheses(model.symmetry, options.continuous_steps);
    // A deterministic subset of the points for ICP and drawing.
    if (points.cols() > options.num_model_points) {
      std::vector<Eigen::Index> order(static_cast<size_t>(points.cols()));
      for (size_t i = 0; i < order.size(); ++i) order[i] = static_cast<Eigen::Index>(i);
      std::mt19937_64 rng(core::DeriveSeed(options.seed, static_cast<uint64_t>(class_id)));
      std::shuffle(order.begin(), order.end(), rng);
      model.model_points.resize(3, options.num_model_points);
      for (int i = 0; i < options.num_model_points; ++i) {
        model.model_points.col(i) = points.col(order[static_cast<size_t>(i)]);
      }
    } else {
      model.model_points = points;
    }
    if (options.eval_points == EvalPoints::kSamples) {
      model.eval_points = model.model_points;
      model.eval_points_source = "a subset of points.xyz";
    } else {
      model.eval_points = points;  // The YCB-Video toolbox averages over every point.
      model.eval_points_source = "points.xyz, all points";
    }
    model.radius_m = 0.5 * box.size().norm();
    if (model.diameter_m <= 0) model.diameter_m = mesh::Diameter(points);
    models.emplace(class_id, std::move(model));
  }
  SYMFM6D_CHECK(!models.empty(), "no object models: none of the ", names.size(), " classes of '",
                classes_path.string(), "' has a models/{name}/points.xyz under '", dataset_dir,
                "'");
  return models;
}

ObjectModels LoadObjectModels(io::DatasetFormat format,
                              const std::string& dataset_dir,
                              const ObjectModelOptions& options) {
  if (format == io::DatasetFormat::kBop) return LoadBopObjectModels(dataset_dir, options);
  return LoadYcbStyleObjectModels(format, dataset_dir, options);
}

}  // namespace symfm6d::data
