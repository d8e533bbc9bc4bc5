#include "symfm6d/io/bop.h"

#include "symfm6d/core/check.h"
#include "symfm6d/core/logging.h"
#include "symfm6d/geometry/depth.h"
#include "symfm6d/io/image_io.h"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <limits>

namespace symfm6d::io {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

json ParseJsonFile(const std::string& path) {
  std::error_code error;
  SYMFM6D_CHECK(fs::is_regular_file(path, error), "JSON file '", path, "' does not exist");
  std::ifstream stream(path);
  SYMFM6D_CHECK(stream.good(), "JSON file '", path, "' cannot be opened for reading");
  try {
    return json::parse(stream);
  } catch (const json::exception& e) {
    SYMFM6D_THROW("JSON file '", path, "' is not valid JSON: ", e.what());
  }
}

// Names the place of a value in errors: "file 'F' image 3 gt 1 key 'cam_R_m2c'".
struct Where {
  std::string path;
  int im_id = -1;
  int gt_id = -1;

  std::string operator()(const std::string& key) const {
    std::string text = "file '" + path + "'";
    if (im_id >= 0) text += " image " + std::to_string(im_id);
    if (gt_id >= 0) text += " gt " + std::to_string(gt_id);
    return text + " key '" + key + "'";
  }
};

const json& Get(const json& object, const std::string& key, const Where& where) {
  SYMFM6D_CHECK(object.is_object(), where(key), ": the enclosing value is not a JSON object");
  const auto it = object.find(key);
  SYMFM6D_CHECK(it != object.end(), where(key), ": missing");
  return *it;
}

double Number(const json& value, const std::string& key, const Where& where) {
  SYMFM6D_CHECK(value.is_number(), where(key), ": expected a number, got ", value.type_name());
  const double x = value.get<double>();
  SYMFM6D_CHECK(std::isfinite(x), where(key), ": not finite");
  return x;
}

int Integer(const json& value, const std::string& key, const Where& where) {
  SYMFM6D_CHECK(
      value.is_number_integer() ||
          (value.is_number_float() && value.get<double>() == std::floor(value.get<double>())),
      where(key), ": expected an integer, got ", value.dump());
  const double x = value.get<double>();
  // Checked before the cast: converting a double outside int's range is undefined behaviour.
  SYMFM6D_CHECK(std::abs(x) <= std::numeric_limits<int>::max(), where(key), ": integer ",
                value.dump(), " is out of range");
  return static_cast<int>(x);
}

std::vector<double> Numbers(const json& object,
                            const std::string& key,
                            size_t n,
                            const Where& where) {
  const json& value = Get(object, key, where);
  SYMFM6D_CHECK(value.is_array(), where(key), ": expected an array of ", n, " numbers, got ",
                value.type_name());
  SYMFM6D_CHECK(value.size() == n, where(key), ": expected ", n, " numbers, got ", value.size());
  std::vector<double> numbers;
  for (const json& element : value) numbers.push_back(Number(element, key, where));
  return numbers;
}

Eigen::Matrix3d RowMajor3x3(const std::vector<double>& v) {
  Eigen::Matrix3d m;
  m << v[0], v[1], v[2], v[3], v[4], v[5], v[6], v[7], v[8];
  return m;
}

Eigen::Vector3d Vector3(const std::vector<double>& v) { return Eigen::Vector3d(v[0], v[1], v[2]); }

// The top-level object of a scene_*.json: image id (a decimal string) → value.
std::map<int, const json*> ImageEntries(const json& root, const std::string& path) {
  SYMFM6D_CHECK(root.is_object(), "JSON file '", path,
                "': expected an object mapping image ids to records, got ", root.type_name());
  std::map<int, const json*> entries;
  for (auto it = root.begin(); it != root.end(); ++it) {
    const std::string& key = it.key();
    const bool digits =
        !key.empty() && key.size() < 10 &&
        std::all_of(key.begin(), key.end(), [](unsigned char c) { return std::isdigit(c) != 0; });
    SYMFM6D_CHECK(digits, "JSON file '", path, "': key '", key, "' is not an image id");
    entries[std::stoi(key)] = &it.value();
  }
  return entries;
}

Eigen::Vector4i Box(const json& object, const std::string& key, const Where& where) {
  const std::vector<double> v = Numbers(object, key, 4, where);
  Eigen::Vector4i box;
  for (int i = 0; i < 4; ++i) {
    SYMFM6D_CHECK(v[i] == std::floor(v[i]) && std::abs(v[i]) <= std::numeric_limits<int>::max(),
                  where(key), ": expected integers in the range of int");
    box[i] = static_cast<int>(v[i]);
  }
  return box;
}

std::string FirstExisting(const std::vector<std::string>& candidates, const std::string& what) {
  std::error_code error;
  for (const std::string& path : candidates) {
    if (fs::is_regular_file(path, error)) return path;
  }
  std::string tried;
  for (const std::string& path : candidates) tried += (tried.empty() ? "" : ", ") + path;
  SYMFM6D_THROW(what, " not found (tried ", tried, ")");
}

}  // namespace

std::string BopId(int id) {
  char text[32];
  std::snprintf(text, sizeof(text), "%06d", id);
  return text;
}

BopScene::BopScene(std::string scene_dir, int scene_id)
    : dir_(std::move(scene_dir)), scene_id_(scene_id) {
  std::error_code error;
  SYMFM6D_CHECK(fs::is_directory(dir_, error), "BOP scene folder '", dir_, "' does not exist");

  const std::string camera_path = (fs::path(dir_) / "scene_camera.json").string();
  const json cameras = ParseJsonFile(camera_path);
  geometry::RotationRepairs camera_repairs;
  for (const auto& [im_id, entry] : ImageEntries(cameras, camera_path)) {
    const Where where{camera_path, im_id};
    BopImage image;
    image.im_id = im_id;
    SYMFM6D_CHECK(entry->is_object(), where("cam_K"), ": the image record is not an object");
    SYMFM6D_CHECK(entry->contains("cam_K") || !entry->contains("cam_model"), where("cam_model"),
                  ": BOP24 camera models are not supported, only the pinhole cam_K");
    image.camera = geometry::PinholeCamera::FromMatrix(
        RowMajor3x3(Numbers(*entry, "cam_K", 9, where)), 0, 0, where("cam_K"));
    image.depth_scale = Number(Get(*entry, "depth_scale", where), "depth_scale", where);
    SYMFM6D_CHECK(image.depth_scale > 0, where("depth_scale"), ": must be positive, got ",
                  image.depth_scale);
    const bool has_r = entry->contains("cam_R_w2c");
    const bool has_t = entry->contains("cam_t_w2c");
    SYMFM6D_CHECK(has_r == has_t, where(has_r ? "cam_t_w2c" : "cam_R_w2c"),
                  ": missing (cam_R_w2c and cam_t_w2c come together)");
    if (has_r) {
      const geometry::Rigid3d cam_from_world(
          geometry::RotationFromFile(RowMajor3x3(Numbers(*entry, "cam_R_w2c", 9, where)),
                                     where("cam_R_w2c"), &camera_repairs),
          Vector3(Numbers(*entry, "cam_t_w2c", 3, where)) / 1000.0, where("cam_R_w2c"));
      image.world_from_cam = cam_from_world.Inverse();
    }
    images_.emplace(im_id, std::move(image));
  }

  if (camera_repairs.projected > 0) {
    SYMFM6D_LOG_WARNING("{}: {}", camera_path, camera_repairs.Summary());
  }

  const std::string gt_path = (fs::path(dir_) / "scene_gt.json").string();
  geometry::RotationRepairs gt_repairs;
  if (fs::is_regular_file(gt_path, error)) {
    const json gts = ParseJsonFile(gt_path);
    for (const auto& [im_id, entry] : ImageEntries(gts, gt_path)) {
      const auto image = images_.find(im_id);
      SYMFM6D_CHECK(image != images_.end(), "file '", gt_path, "' image ", im_id,
                    ": not in scene_camera.json");
      SYMFM6D_CHECK(entry->is_array(), "file '", gt_path, "' image ", im_id,
                    ": expected a list of annotations, got ", entry->type_name());
      int gt_id = 0;
      for (const json& record : *entry) {
        const Where where{gt_path, im_id, gt_id++};
        BopGt gt;
        gt.obj_id = Integer(Get(record, "obj_id", where), "obj_id", where);
        SYMFM6D_CHECK(gt.obj_id >= 0, where("obj_id"), ": negative object id ", gt.obj_id);
        gt.cam_from_obj = geometry::Rigid3d(
            geometry::RotationFromFile(RowMajor3x3(Numbers(record, "cam_R_m2c", 9, where)),
                                       where("cam_R_m2c"), &gt_repairs),
            Vector3(Numbers(record, "cam_t_m2c", 3, where)) / 1000.0, where("cam_R_m2c"));
        image->second.gt.push_back(gt);
      }
    }
  }

  if (gt_repairs.projected > 0) SYMFM6D_LOG_WARNING("{}: {}", gt_path, gt_repairs.Summary());
  rotation_repairs_ = camera_repairs;
  rotation_repairs_.Merge(gt_repairs);

  const std::string info_path = (fs::path(dir_) / "scene_gt_info.json").string();
  if (fs::is_regular_file(info_path, error)) {
    const json infos = ParseJsonFile(info_path);
    for (const auto& [im_id, entry] : ImageEntries(infos, info_path)) {
      const auto image = images_.find(im_id);
      SYMFM6D_CHECK(image != images_.end(), "file '", info_path, "' image ", im_id,
                    ": not in scene_camera.json");
      SYMFM6D_CHECK(entry->is_array(), "file '", info_path, "' image ", im_id,
                    ": expected a list of records, got ", entry->type_name());
      SYMFM6D_CHECK(entry->size() == image->second.gt.size(), "file '", info_path, "' image ",
                    im_id, ": ", entry->size(), " records but scene_gt.json has ",
                    image->second.gt.size(), " annotations");
      int gt_id = 0;
      for (const json& record : *entry) {
        const Where where{info_path, im_id, gt_id++};
        BopGtInfo info;
        info.bbox_obj = Box(record, "bbox_obj", where);
        info.bbox_visib = Box(record, "bbox_visib", where);
        info.px_count_all = Integer(Get(record, "px_count_all", where), "px_count_all", where);
        info.px_count_valid =
            Integer(Get(record, "px_count_valid", where), "px_count_valid", where);
        info.px_count_visib =
            Integer(Get(record, "px_count_visib", where), "px_count_visib", where);
        info.visib_fract = Number(Get(record, "visib_fract", where), "visib_fract", where);
        SYMFM6D_CHECK(info.visib_fract >= 0 && info.visib_fract <= 1 + 1e-9, where("visib_fract"),
                      ": expected a value in [0, 1], got ", info.visib_fract);
        image->second.gt_info.push_back(info);
      }
    }
    for (const auto& [im_id, image] : images_) {
      SYMFM6D_CHECK(image.gt_info.size() == image.gt.size(), "file '", info_path, "' image ", im_id,
                    ": missing, but scene_gt.json has ", image.gt.size(), " annotations for it");
    }
  }
}

std::vector<int> BopScene::ImageIds() const {
  std::vector<int> ids;
  for (const auto& [im_id, image] : images_) ids.push_back(im_id);
  return ids;
}

const BopImage& BopScene::image(int im_id) const {
  const auto it = images_.find(im_id);
  SYMFM6D_CHECK(it != images_.end(), "BOP scene '", dir_, "' has no image ", im_id);
  return it->second;
}

std::string BopScene::ColorPath(int im_id) const {
  const fs::path dir(dir_);
  const std::string name = BopId(im_id);
  return FirstExisting(
      {(dir / "rgb" / (name + ".png")).string(), (dir / "rgb" / (name + ".jpg")).string(),
       (dir / "gray" / (name + ".png")).string(), (dir / "gray" / (name + ".tif")).string()},
      "colour image of image " + std::to_string(im_id));
}

std::string BopScene::DepthPath(int im_id) const {
  const fs::path dir(dir_);
  const std::string name = BopId(im_id);
  return FirstExisting(
      {(dir / "depth" / (name + ".png")).string(), (dir / "depth" / (name + ".tif")).string()},
      "depth image of image " + std::to_string(im_id));
}

std::string BopScene::MaskVisibPath(int im_id, int gt_id) const {
  return (fs::path(dir_) / "mask_visib" / (BopId(im_id) + "_" + BopId(gt_id) + ".png")).string();
}

std::string BopScene::MaskPath(int im_id, int gt_id) const {
  return (fs::path(dir_) / "mask" / (BopId(im_id) + "_" + BopId(gt_id) + ".png")).string();
}

BopFrame BopScene::ReadFrame(int im_id, bool read_masks_visib) const {
  BopFrame frame;
  frame.annotation = image(im_id);
  const std::string color_path = ColorPath(im_id);
  const std::string depth_path = DepthPath(im_id);
  frame.color = ReadColor(color_path);
  frame.depth = ReadDepthPng(depth_path, frame.annotation.depth_scale / 1000.0);
  std::vector<NamedImage> named = {{color_path, &frame.color}, {depth_path, &frame.depth}};
  if (read_masks_visib) {
    frame.masks_visib.reserve(frame.annotation.gt.size());
    for (size_t gt_id = 0; gt_id < frame.annotation.gt.size(); ++gt_id) {
      frame.masks_visib.push_back(ReadMaskPng(MaskVisibPath(im_id, static_cast<int>(gt_id))));
    }
    for (size_t gt_id = 0; gt_id < frame.masks_visib.size(); ++gt_id) {
      named.push_back({MaskVisibPath(im_id, static_cast<int>(gt_id)), &frame.masks_visib[gt_id]});
    }
  }
  CheckSameSize(named);
  frame.camera = frame.annotation.camera;
  frame.camera.width = frame.color.cols;
  frame.camera.height = frame.color.rows;
  return frame;
}

void BopScene::CheckObjectIds(const std::set<int>& known_obj_ids) const {
  const std::string gt_path = (fs::path(dir_) / "scene_gt.json").string();
  for (const auto& [im_id, image] : images_) {
    for (size_t gt_id = 0; gt_id < image.gt.size(); ++gt_id) {
      const int obj_id = image.gt[gt_id].obj_id;
      SYMFM6D_CHECK(known_obj_ids.count(obj_id) > 0, "file '", gt_path, "' image ", im_id, " gt ",
                    gt_id, " key 'obj_id': unknown object id ", obj_id);
    }
  }
}

std::vector<int> BopScene::ImagesWithCameraPoses() const {
  std::vector<int> ids;
  for (const auto& [im_id, image] : images_) {
    if (image.world_from_cam) ids.push_back(im_id);
  }
  return ids;
}

std::vector<geometry::Rigid3d> BopScene::Cam0FromCams(const std::vector<int>& group) const {
  SYMFM6D_CHECK(!group.empty(), "BOP scene '", dir_, "': empty multi-view group");
  std::vector<geometry::Rigid3d> world_from_cams;
  for (int im_id : group) {
    const BopImage& view = image(im_id);
    SYMFM6D_CHECK(view.world_from_cam.has_value(), "BOP scene '", dir_, "' image ", im_id,
                  ": scene_camera.json has no cam_R_w2c/cam_t_w2c, so it cannot join a "
                  "multi-view group");
    world_from_cams.push_back(*view.world_from_cam);
  }
  return geometry::Cam0FromCams(world_from_cams);
}

BopDataset::BopDataset(std::string dataset_dir, std::string split)
    : dataset_dir_(std::move(dataset_dir)), split_(std::move(split)) {
  std::error_code error;
  const fs::path split_dir = fs::path(dataset_dir_) / split_;
  SYMFM6D_CHECK(fs::is_directory(split_dir, error), "BOP split folder '", split_dir.string(),
                "' does not exist");
}

std::string BopDataset::SceneDir(int scene_id) const {
  return (fs::path(dataset_dir_) / split_ / BopId(scene_id)).string();
}

std::vector<int> BopDataset::SceneIds() const {
  std::vector<int> ids;
  for (const fs::directory_entry& entry : fs::directory_iterator(fs::path(dataset_dir_) / split_)) {
    const std::string name = entry.path().filename().string();
    if (!entry.is_directory() || name.size() != 6 ||
        !std::all_of(name.begin(), name.end(), [](unsigned char c) { return std::isdigit(c); })) {
      continue;
    }
    ids.push_back(std::stoi(name));
  }
  std::sort(ids.begin(), ids.end());
  return ids;
}

}  // namespace symfm6d::io
