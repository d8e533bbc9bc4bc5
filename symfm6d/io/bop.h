// BOP datasets (formats_metrics.md §1, §5):
//   DATASET/{split}/{scene:06d}/scene_camera.json, scene_gt.json, scene_gt_info.json,
//   rgb|gray/{im:06d}.png|jpg|tif, depth/{im:06d}.png|tif, mask[_visib]/{im:06d}_{gt:06d}.png.
// Files are in millimetres; everything returned here is in metres.
#pragma once

#include "symfm6d/geometry/camera.h"
#include "symfm6d/geometry/rigid3.h"

#include <Eigen/Core>
#include <opencv2/core.hpp>

#include <map>
#include <optional>
#include <set>
#include <string>
#include <vector>

namespace symfm6d::io {

/// One annotated object instance of an image (scene_gt.json).
struct BopGt {
  int obj_id = 0;
  geometry::Rigid3d cam_from_obj;  ///< cam_R_m2c, cam_t_m2c converted to metres.
};

/// scene_gt_info.json record of one instance; boxes are [x, y, w, h] pixels ([-1 -1 -1 -1] when
/// nothing is visible).
struct BopGtInfo {
  Eigen::Vector4i bbox_obj = Eigen::Vector4i::Constant(-1);
  Eigen::Vector4i bbox_visib = Eigen::Vector4i::Constant(-1);
  int px_count_all = 0;
  int px_count_valid = 0;
  int px_count_visib = 0;
  double visib_fract = 0;
};

/// The annotations of one image of a scene.
struct BopImage {
  int im_id = 0;
  geometry::PinholeCamera camera;  ///< cam_K; width/height 0 until an image is read.
  double depth_scale = 1.0;        ///< Millimetres per raw depth unit.
  /// Inverse of cam_R_w2c / cam_t_w2c (metres), when scene_camera.json has them.
  std::optional<geometry::Rigid3d> world_from_cam;
  std::vector<BopGt> gt;           ///< Empty when the scene has no scene_gt.json.
  std::vector<BopGtInfo> gt_info;  ///< Same order as gt; empty without scene_gt_info.json.
};

/// The pixels of one image of a scene.
struct BopFrame {
  BopImage annotation;               ///< A copy of the image's annotations.
  geometry::PinholeCamera camera;    ///< annotation.camera with the image size set.
  cv::Mat color;                     ///< CV_8UC3 RGB (grey images expanded).
  cv::Mat depth;                     ///< CV_32FC1 metres (raw · depth_scale / 1000), 0 = none.
  std::vector<cv::Mat> masks_visib;  ///< CV_8UC1 0/255 per gt (when requested).
};

/// One scene folder with its JSON files parsed.
class BopScene {
 public:
  /// Parses scene_camera.json (required), scene_gt.json and scene_gt_info.json (optional) in
  /// `scene_dir`. Rotations rounded in the file are projected onto the nearest rotation
  /// (geometry::RotationFromFile), with a warning per file that counts them. Throws core::Error
  /// naming the file, the image id, the gt index and the key on a missing key, a wrong type or
  /// length, a matrix that cannot be a rotation, or gt / gt_info lists that disagree.
  BopScene(std::string scene_dir, int scene_id);

  int scene_id() const { return scene_id_; }
  /// The rotations of scene_camera.json and scene_gt.json, and how many were projected.
  const geometry::RotationRepairs& rotation_repairs() const { return rotation_repairs_; }
  const std::string& dir() const { return dir_; }
  /// Image ids in increasing order.
  std::vector<int> ImageIds() const;
  /// Throws when the scene has no image `im_id`.
  const BopImage& image(int im_id) const;

  /// rgb/{im:06d}.png or .jpg (or gray/ .png/.tif), whichever exists; throws naming the tried
  /// paths.
  std::string ColorPath(int im_id) const;
  std::string DepthPath(int im_id) const;
  std::string MaskVisibPath(int im_id, int gt_id) const;
  std::string MaskPath(int im_id, int gt_id) const;

  /// Reads colour, depth in metres and (optionally) every visible mask of image `im_id`; checks
  /// that all sizes agree.
  BopFrame ReadFrame(int im_id, bool read_masks_visib = true) const;

  /// Throws naming scene_gt.json, the image and the gt index when an annotation's obj_id is not in
  /// `known_obj_ids` (for example the keys of geometry::ReadBopModelsInfo).
  void CheckObjectIds(const std::set<int>& known_obj_ids) const;

  /// Multi-view: the ids of all images whose camera pose is known (cam_R_w2c/cam_t_w2c), sorted.
  std::vector<int> ImagesWithCameraPoses() const;
  /// cam0_from_camv (metres) for each image of `group` (group[0] is view 0):
  /// cam0_from_world · world_from_camv = T_w2c(0) · T_w2c(v)⁻¹. Throws when an image is unknown or
  /// has no camera pose.
  std::vector<geometry::Rigid3d> Cam0FromCams(const std::vector<int>& group) const;

 private:
  std::string dir_;
  int scene_id_ = 0;
  std::map<int, BopImage> images_;
  geometry::RotationRepairs rotation_repairs_;
};

/// DATASET/{split}/ of a BOP dataset, e.g. BopDataset("/data/ycbv", "test").
class BopDataset {
 public:
  /// Throws when DATASET/{split} is not a folder.
  BopDataset(std::string dataset_dir, std::string split);

  const std::string& dataset_dir() const { return dataset_dir_; }
  const std::string& split() const { return split_; }
  /// DATASET/{split}/{scene:06d}.
  std::string SceneDir(int scene_id) const;
  /// Ids of the six-digit scene folders of the split, sorted.
  std::vector<int> SceneIds() const;
  BopScene ReadScene(int scene_id) const { return BopScene(SceneDir(scene_id), scene_id); }

 private:
  std::string dataset_dir_;
  std::string split_;
};

/// "%06d".
std::string BopId(int id);

}  // namespace symfm6d::io
