#include "symfm6d/data/dataset.h"

#include "symfm6d/core/check.h"
#include "symfm6d/core/file_io.h"
#include "symfm6d/core/logging.h"
#include "symfm6d/core/random.h"
#include "symfm6d/data/frame_source.h"
#include "symfm6d/io/image_io.h"
#include "symfm6d/mesh/keypoints.h"
#include "symfm6d/mesh/mesh.h"
#include "symfm6d/mesh/mesh_io.h"

#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <limits>
#include <set>
#include <sstream>

namespace symfm6d::data {

namespace fs = std::filesystem;
using json = nlohmann::json;

// ---------------------------------------------------------------------------------------------
// Options.

void ObjectModelOptions::Check() const {
  SYMFM6D_CHECK(num_keypoints >= 1, "ObjectModelOptions.num_keypoints must be >= 1, got ",
                num_keypoints);
  SYMFM6D_CHECK(num_model_points >= 1, "ObjectModelOptions.num_model_points must be >= 1, got ",
                num_model_points);
  SYMFM6D_CHECK(continuous_steps >= 1, "ObjectModelOptions.continuous_steps must be >= 1, got ",
                continuous_steps);
}

const char* EvalPointsName(EvalPoints points) {
  return points == EvalPoints::kToolbox ? "toolbox" : "samples";
}

EvalPoints ParseEvalPoints(const std::string& name, const std::string& what) {
  if (name == "toolbox") return EvalPoints::kToolbox;
  if (name == "samples") return EvalPoints::kSamples;
  SYMFM6D_THROW(what, " must be toolbox (the toolboxes' point sets) or samples (the ",
                "surface samples), got '", name, "'");
}

void CameraNoiseOptions::Check() const {
  SYMFM6D_CHECK(std::isfinite(rotation_deg) && rotation_deg >= 0,
                "CameraNoiseOptions.rotation_deg must be finite and >= 0, got ", rotation_deg);
  SYMFM6D_CHECK(std::isfinite(translation_m) && translation_m >= 0,
                "CameraNoiseOptions.translation_m must be finite and >= 0, got ", translation_m);
}

void DatasetOptions::Check() const {
  SYMFM6D_CHECK(!dataset_dir.empty(), "DatasetOptions.dataset_dir must not be empty");
  SYMFM6D_CHECK(!split.empty(), "DatasetOptions.split must not be empty");
  SYMFM6D_CHECK(num_views >= 1, "DatasetOptions.num_views must be >= 1, got ", num_views);
  SYMFM6D_CHECK(max_scenes == -1 || max_scenes >= 1,
                "DatasetOptions.max_scenes must be -1 (all) or >= 1, got ", max_scenes);
  SYMFM6D_CHECK(!(random_grouping && !groups_file.empty()),
                "DatasetOptions.random_grouping and DatasetOptions.groups_file ('", groups_file,
                "') exclude each other");
  SYMFM6D_CHECK(std::isfinite(min_visib_fract) && min_visib_fract >= 0 && min_visib_fract <= 1,
                "DatasetOptions.min_visib_fract must be in [0, 1], got ", min_visib_fract);
  sample.Check();
  augmentation.Check();
  camera_noise.Check();
}

// ---------------------------------------------------------------------------------------------
// Object models.

ObjectModels LoadBopObjectModels(const std::string& dataset_dir,
                                 const ObjectModelOptions& options) {
  options.Check();
  const fs::path models_dir = fs::path(dataset_dir) / "models";
  const fs::path info_path = models_dir / "models_info.json";
  std::error_code error;
  SYMFM6D_CHECK(fs::is_regular_file(info_path, error), "models file '", info_path.string(),
                "' does not exist");
  const std::map<int, geometry::BopModelInfo> infos =
      geometry::ReadBopModelsInfo(info_path.string());
  // Optional names of the objects (symfm6d_generate writes them; BOP datasets have none).
  std::map<int, std::string> names;
  const fs::path names_path = models_dir / "models_names.json";
  if (fs::is_regular_file(names_path, error)) {
    const std::vector<unsigned char> bytes = io::ReadFileBytes(names_path.string());
    try {
      const json root = json::parse(bytes.begin(), bytes.end());
      SYMFM6D_CHECK(root.is_object(), "is not a JSON object");
      for (const auto& [key, value] : root.items())
        names[std::stoi(key)] = value.get<std::string>();
    } catch (const std::exception& e) {
      SYMFM6D_THROW("object names file '", names_path.string(),
                    "' must map obj_ids to names ({\"1\": \"002_master_chef_can\"}): ", e.what());
    }
  }
  ObjectModels models;
  for (const auto& [obj_id, info] : infos) {
    ObjectModel model;
    model.class_id = obj_id;
    const std::string file_name = "obj_" + io::BopId(obj_id);
    model.name = names.count(obj_id) > 0 ? names.at(obj_id) : file_name;
    const fs::path ply = models_dir / (file_name + ".ply");
    SYMFM6D_CHECK(fs::is_regular_file(ply, error), "model file '", ply.string(), "' (obj_id ",
                  obj_id, " of '", info_path.string(), "') does not exist");
    const mesh::Mesh mesh = mesh::ReadBopPly(ply.string());
    const uint64_t seed = core::DeriveSeed(options.seed, static_cast<uint64_t>(obj_id));
    const mesh::BoundingBox box = mesh::ComputeBoundingBox(mesh);
    const fs::path kps_path =
        models_dir / "kps" / (file_name + "_" + std::to_string(options.num_keypoints) + "_kps.txt");
    if (fs::is_regular_file(kps_path, error)) {
      model.keypoints_in_obj = mesh::ReadPointsTxt(kps_path.string());
      SYMFM6D_CHECK(model.keypoints_in_obj.cols() == options.num_keypoints, "keypoint file '",
                    kps_path.string(), "' has ", model.keypoints_in_obj.cols(),
                    " points, expected ", options.num_keypoints);
    } else {
      model.keypoints_in_obj =
          mesh::FpsKeypoints(mesh, options.num_keypoints, 10000, seed).keypoints;
    }
    model.centre_in_obj = box.centre();
    model.symmetry = info.symmetry;
    model.hypotheses = geometry::SymmetryHypotheses(info.symmetry, options.continuous_steps);
    model.model_points =
        mesh::SampleSurface(mesh, options.num_model_points, core::DeriveSeed(seed, 1)).points;
    if (options.eval_points == EvalPoints::kSamples) {
      model.eval_points = model.model_points;
      model.eval_points_source = "surface samples";
    } else if (const fs::path eval_ply =
                   fs::path(dataset_dir) / "models_eval" / (file_name + ".ply");
               fs::is_regular_file(eval_ply, error)) {
      model.eval_points = mesh::ReadBopPly(eval_ply.string()).vertices;
      model.eval_points_source = "models_eval vertices";
    } else {
      model.eval_points = mesh.vertices;
      model.eval_points_source = "model vertices";
    }
    model.radius_m = 0.5 * box.size().norm();
    model.diameter_m = info.diameter_mm > 0 ? info.diameter_mm / 1000.0 : mesh::Diameter(mesh);
    models.emplace(obj_id, std::move(model));
  }
  SYMFM6D_CHECK(!models.empty(), "models file '", info_path.string(), "' lists no object");
  return models;
}

// ---------------------------------------------------------------------------------------------
// Group files.

void WriteViewGroups(const std::string& path, const std::vector<ViewGroup>& groups) {
  json out = json::array();
  for (const ViewGroup& group : groups) {
    out.push_back({{"scene_id", group.scene_id}, {"image_ids", group.image_ids}});
  }
  core::WriteFileAtomic(path, out.dump(1) + "\n");
}

std::vector<ViewGroup> ReadViewGroups(const std::string& path) {
  const std::vector<unsigned char> bytes = io::ReadFileBytes(path);
  json root;
  try {
    root = json::parse(bytes.begin(), bytes.end());
  } catch (const json::exception& e) {
    SYMFM6D_THROW("view groups file '", path, "' is not valid JSON: ", e.what());
  }
  SYMFM6D_CHECK(root.is_array(), "view groups file '", path, "' must hold a JSON array");
  std::vector<ViewGroup> groups;
  for (size_t i = 0; i < root.size(); ++i) {
    const json& entry = root[i];
    SYMFM6D_CHECK(entry.is_object() && entry.contains("scene_id") &&
                      entry["scene_id"].is_number_integer() && entry.contains("image_ids") &&
                      entry["image_ids"].is_array() && !entry["image_ids"].empty(),
                  "view groups file '", path, "' entry ", i,
                  ": expected {\"scene_id\": int, \"image_ids\": [int, ...]} (non-empty)");
    ViewGroup group;
    group.scene_id = entry["scene_id"].get<int>();
    for (const json& id : entry["image_ids"]) {
      SYMFM6D_CHECK(id.is_number_integer(), "view groups file '", path, "' entry ", i,
                    ": image_ids must be integers");
      group.image_ids.push_back(id.get<int>());
    }
    groups.push_back(std::move(group));
  }
  return groups;
}

// ---------------------------------------------------------------------------------------------
// The dataset.

namespace {

// Stream ids of the seeds derived from DatasetOptions::seed.
constexpr uint64_t kGroupingStream = 0x67726f7570ULL;  // "group"
constexpr uint64_t kSampleStream = 0x73616d706cULL;    // "sampl"

std::string GroupText(const ViewGroup& group) {
  std::ostringstream text;
  text << "scene " << group.scene_id << " images [";
  for (size_t i = 0; i < group.image_ids.size(); ++i) text << (i ? ", " : "") << group.image_ids[i];
  text << "]";
  return text.str();
}

// Perturbs a camera pose about its own centre: world_from_cam · [R | t], R a rotation by
// N(0, rotation_deg) about a random axis, t ~ N(0, translation_m) per axis (camera frame).
geometry::Rigid3d PerturbCamera(const geometry::Rigid3d& world_from_cam,
                                const CameraNoiseOptions& noise,
                                std::mt19937_64& rng) {
  std::normal_distribution<double> normal(0.0, 1.0);
  Eigen::Vector3d axis(normal(rng), normal(rng), normal(rng));
  if (axis.norm() < 1e-12) axis = Eigen::Vector3d::UnitZ();
  const double angle = noise.rotation_deg * normal(rng) * M_PI / 180.0;
  const Eigen::Vector3d shift(normal(rng), normal(rng), normal(rng));
  const geometry::Rigid3d delta = geometry::Rigid3d::Unchecked(
      Eigen::AngleAxisd(angle, axis.normalized()).toRotationMatrix(), noise.translation_m * shift);
  return world_from_cam * delta;
}

// For each object of view v, the index into view 0's objects of the same physical object, or
// −1. Generator data annotates every object in every view in the same order: then the position
// matches. Otherwise (real data) objects are matched by obj_id; several instances of one obj_id
// are told apart by their world positions (world_from_cam · cam_from_obj translation) when both
// views have camera poses, else by their order among that obj_id's instances.
std::vector<int> MatchObjects(const SourceFrame& view0, const SourceFrame& view) {
  const size_t n0 = view0.objects.size(), n = view.objects.size();
  std::vector<int> match(n, -1);
  bool same_order = n0 == n;
  for (size_t k = 0; same_order && k < n; ++k) {
    same_order = view0.objects[k].obj_id == view.objects[k].obj_id;
  }
  if (same_order) {
    for (size_t k = 0; k < n; ++k) match[k] = static_cast<int>(k);
    return match;
  }
  const bool posed = view0.world_from_cam.has_value() && view.world_from_cam.has_value();
  std::vector<bool> used(n0, false);
  std::map<int, int> rank_of_obj;  // Without poses: the k-th instance of an obj_id in each view.
  for (size_t k = 0; k < n; ++k) {
    const int obj_id = view.objects[k].obj_id;
    const int rank = rank_of_obj[obj_id]++;
    std::vector<int> candidates;
    for (size_t j = 0; j < n0; ++j) {
      if (view0.objects[j].obj_id == obj_id) candidates.push_back(static_cast<int>(j));
    }
    int best = -1;
    if (posed) {
      const Eigen::Vector3d b = (*view.world_from_cam * view.objects[k].cam_from_obj).translation();
      double best_distance = std::numeric_limits<double>::infinity();
      for (const int j : candidates) {
        if (used[static_cast<size_t>(j)]) continue;
        const Eigen::Vector3d a =
            (*view0.world_from_cam * view0.objects[static_cast<size_t>(j)].cam_from_obj)
                .translation();
        if ((a - b).norm() < best_distance) {
          best_distance = (a - b).norm();
          best = j;
        }
      }
    } else if (rank < static_cast<int>(candidates.size())) {
      best = candidates[static_cast<size_t>(rank)];
    }
    if (best >= 0) {
      match[k] = best;
      used[static_cast<size_t>(best)] = true;
    }
  }
  return match;
}

}  // namespace

MultiViewDataset::MultiViewDataset(DatasetOptions options, ObjectModels models)
    : options_(std::move(options)), models_(std::move(models)) {
  options_.Check();
  std::error_code error;
  SYMFM6D_CHECK(fs::is_directory(options_.dataset_dir, error), "dataset folder '",
                options_.dataset_dir, "' does not exist");
  SYMFM6D_CHECK(!models_.empty(), "MultiViewDataset: no object models for '", options_.dataset_dir,
                "'");
  std::set<int> known;
  for (const auto& [obj_id, model] : models_) known.insert(obj_id);
  source_ = OpenFrameSource(options_.format, options_.dataset_dir, options_.split);
  std::vector<int> scene_ids = source_->SceneIds();
  if (!options_.scene_ids.empty()) {
    for (const int id : options_.scene_ids) {
      SYMFM6D_CHECK(std::find(scene_ids.begin(), scene_ids.end(), id) != scene_ids.end(),
                    "DatasetOptions.scene_ids: scene '", source_->SceneName(id),
                    "' is not in the split");
    }
    scene_ids = options_.scene_ids;
    std::sort(scene_ids.begin(), scene_ids.end());
    scene_ids.erase(std::unique(scene_ids.begin(), scene_ids.end()), scene_ids.end());
  }
  if (options_.max_scenes >= 0 && static_cast<int>(scene_ids.size()) > options_.max_scenes) {
    scene_ids.resize(static_cast<size_t>(options_.max_scenes));
  }
  SYMFM6D_CHECK(!scene_ids.empty(), "no scenes in '",
                options_.format == io::DatasetFormat::kBop
                    ? (fs::path(options_.dataset_dir) / options_.split).string()
                    : options_.dataset_dir + "' split '" + options_.split,
                "'");
  const int v = options_.num_views;
  for (const int scene_id : scene_ids) {
    source_->CheckObjectIds(scene_id, known);
    std::vector<int> images = source_->ImageIds(scene_id, v > 1);
    random_group_count_ += static_cast<int64_t>(images.size()) / v;
    if (options_.groups_file.empty()) {
      for (ViewGroup& group : source_->FixedGroups(scene_id, images, v)) {
        fixed_groups_.push_back(std::move(group));
      }
    }
    scene_images_.emplace(scene_id, std::move(images));
  }
  if (!options_.groups_file.empty()) {
    fixed_groups_ = ReadViewGroups(options_.groups_file);
    int64_t shortened = 0;
    for (size_t i = 0; i < fixed_groups_.size(); ++i) {
      ViewGroup& group = fixed_groups_[i];
      const auto scene = scene_images_.find(group.scene_id);
      SYMFM6D_CHECK(scene != scene_images_.end(), "view groups file '", options_.groups_file,
                    "' entry ", i, ": scene ", group.scene_id, " is not in the dataset");
      SYMFM6D_CHECK(static_cast<int>(group.image_ids.size()) >= v, "view groups file '",
                    options_.groups_file, "' entry ", i, ": ", group.image_ids.size(),
                    " images, DatasetOptions.num_views is ", v);
      if (static_cast<int>(group.image_ids.size()) > v) {
        group.image_ids.resize(static_cast<size_t>(v));
        ++shortened;
      }
      for (const int im_id : group.image_ids) {
        const bool usable =
            std::find(scene->second.begin(), scene->second.end(), im_id) != scene->second.end();
        if (usable) continue;
        const std::vector<int> all = source_->ImageIds(group.scene_id, false);
        SYMFM6D_CHECK(std::find(all.begin(), all.end(), im_id) != all.end(), "view groups file '",
                      options_.groups_file, "' entry ", i, ": scene ", group.scene_id,
                      " has no image ", im_id);
        SYMFM6D_THROW("view groups file '", options_.groups_file, "' entry ", i, ": image ", im_id,
                      " of '", source_->SceneName(group.scene_id), "' has no camera pose");
      }
    }
    if (shortened > 0) {
      SYMFM6D_LOG_INFO("{}: {} of {} groups keep their first {} view(s)", options_.groups_file,
                       shortened, fixed_groups_.size(), v);
    }
  }
}

int64_t MultiViewDataset::size() const {
  return options_.random_grouping ? random_group_count_
                                  : static_cast<int64_t>(fixed_groups_.size());
}

std::vector<ViewGroup> MultiViewDataset::SceneRandomGroups(int64_t epoch, int scene_id) const {
  const uint64_t epoch_seed = core::DeriveSeed(core::DeriveSeed(options_.seed, kGroupingStream),
                                               static_cast<uint64_t>(epoch));
  std::vector<int> order = scene_images_.at(scene_id);
  std::mt19937_64 rng(core::DeriveSeed(epoch_seed, static_cast<uint64_t>(scene_id)));
  std::shuffle(order.begin(), order.end(), rng);
  const size_t v = static_cast<size_t>(options_.num_views);
  std::vector<ViewGroup> groups;
  for (size_t start = 0; start + v <= order.size(); start += v) {
    groups.push_back(
        {scene_id, std::vector<int>(order.begin() + static_cast<std::ptrdiff_t>(start),
                                    order.begin() + static_cast<std::ptrdiff_t>(start + v))});
  }
  return groups;
}

std::vector<ViewGroup> MultiViewDataset::Groups(int64_t epoch) const {
  if (!options_.random_grouping) return fixed_groups_;
  std::vector<ViewGroup> groups;
  groups.reserve(static_cast<size_t>(random_group_count_));
  for (const auto& [scene_id, images] : scene_images_) {
    for (ViewGroup& group : SceneRandomGroups(epoch, scene_id)) groups.push_back(std::move(group));
  }
  return groups;
}

ViewGroup MultiViewDataset::Group(int64_t epoch, int64_t index) const {
  SYMFM6D_CHECK(index >= 0 && index < size(), "MultiViewDataset: sample index ", index,
                " out of range [0, ", size(), ")");
  if (!options_.random_grouping) return fixed_groups_[static_cast<size_t>(index)];
  // Only the scene holding `index` is shuffled (groups per scene do not depend on the epoch).
  int64_t first = 0;
  for (const auto& [scene_id, images] : scene_images_) {
    const int64_t count = static_cast<int64_t>(images.size()) / options_.num_views;
    if (index < first + count) {
      return SceneRandomGroups(epoch, scene_id)[static_cast<size_t>(index - first)];
    }
    first += count;
  }
  SYMFM6D_THROW("MultiViewDataset: sample index ", index, " not found");
}

std::vector<preprocess::ViewInput> MultiViewDataset::ReadViews(
    const ViewGroup& group, std::vector<preprocess::ObjectTarget>* objects, uint64_t seed) const {
  SYMFM6D_CHECK(scene_images_.count(group.scene_id) > 0, "MultiViewDataset: scene ", group.scene_id,
                " is not in the dataset '", options_.dataset_dir, "'");
  SYMFM6D_CHECK(!group.image_ids.empty(), "MultiViewDataset: empty view group of scene ",
                group.scene_id);
  std::mt19937_64 rng(seed);
  const size_t num_views = group.image_ids.size();
  std::vector<SourceFrame> frames(num_views);
  frames[0] = source_->ReadFrame(group.scene_id, group.image_ids[0]);

  // View 0's annotations define the objects of the sample.
  const SourceFrame& frame0 = frames[0];
  std::vector<int> target_of_object0(frame0.objects.size(), -1);
  std::vector<preprocess::ObjectTarget> targets;
  for (size_t k = 0; k < frame0.objects.size(); ++k) {
    const FrameObject& object = frame0.objects[k];
    const auto model = models_.find(object.obj_id);
    SYMFM6D_CHECK(model != models_.end(), frame0.where, ": object ", k, " has class id ",
                  object.obj_id, ", which has no object model");
    if (object.visib_fract >= 0 && object.visib_fract < options_.min_visib_fract) continue;
    preprocess::ObjectTarget target;
    target.class_id = object.obj_id;
    target.cam0_from_obj = object.cam_from_obj;
    target.keypoints_in_obj = model->second.keypoints_in_obj;
    target.centre_in_obj = model->second.centre_in_obj;
    target.symmetries = model->second.hypotheses;
    target_of_object0[k] = static_cast<int>(targets.size());
    targets.push_back(std::move(target));
  }

  std::vector<preprocess::ViewInput> views(num_views);
  for (size_t v = 0; v < num_views; ++v) {
    if (v > 0) frames[v] = source_->ReadFrame(group.scene_id, group.image_ids[v]);
    SourceFrame& frame = frames[v];
    preprocess::ViewInput& view = views[v];
    view.rgb = std::move(frame.rgb);
    view.depth = std::move(frame.depth);
    view.camera = frame.camera;
    if (frame.world_from_cam.has_value()) {
      view.world_from_cam = *frame.world_from_cam;
    } else {
      SYMFM6D_CHECK(num_views == 1, frame.where, ": no camera pose, needed for multi-view groups");
    }
    if (v > 0 && options_.camera_noise.enabled()) {
      view.world_from_cam = PerturbCamera(view.world_from_cam, options_.camera_noise, rng);
    }
    const std::vector<int> match = v == 0 ? std::vector<int>() : MatchObjects(frame0, frame);
    view.object_index = cv::Mat(view.depth.size(), CV_32SC1, cv::Scalar(-1));
    for (size_t k = 0; k < frame.objects.size(); ++k) {
      const int object0 = v == 0 ? static_cast<int>(k) : match[k];
      if (object0 < 0) continue;
      const int target = target_of_object0[static_cast<size_t>(object0)];
      if (target < 0 || frame.objects[k].mask_visib.empty()) continue;
      view.object_index.setTo(cv::Scalar(target), frame.objects[k].mask_visib);
    }
    if (options_.augment) {
      preprocess::AugmentRgb(view.rgb, options_.augmentation, rng);
      preprocess::AugmentDepth(view.depth, options_.augmentation, rng);
    }
  }
  if (objects != nullptr) *objects = std::move(targets);
  return views;
}

std::optional<LoadedSample> MultiViewDataset::Get(int64_t epoch, int64_t index) const {
  LoadedSample loaded;
  loaded.group = Group(epoch, index);
  const uint64_t sample_seed =
      core::DeriveSeed(core::DeriveSeed(core::DeriveSeed(options_.seed, kSampleStream),
                                        static_cast<uint64_t>(epoch)),
                       static_cast<uint64_t>(index));
  const std::vector<preprocess::ViewInput> views =
      ReadViews(loaded.group, &loaded.objects, sample_seed);
  for (const preprocess::ViewInput& view : views) {
    loaded.world_from_cams.push_back(view.world_from_cam);
    loaded.cameras.push_back(view.camera);
  }
  std::mt19937_64 rng(core::DeriveSeed(sample_seed, 1));
  std::optional<preprocess::Sample> sample;
  try {
    sample = preprocess::BuildSample(views, loaded.objects, options_.sample, rng);
  } catch (const core::Error& error) {
    SYMFM6D_THROW("building the sample of ", GroupText(loaded.group), " of '",
                  source_->SceneName(loaded.group.scene_id), "': ", error.what());
  }
  if (!sample.has_value()) return std::nullopt;
  loaded.sample = std::move(*sample);
  return loaded;
}

}  // namespace symfm6d::data
