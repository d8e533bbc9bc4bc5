// YCB-Video on disk (formats_metrics.md §4, docs/method.md §7):
//   ROOT/data/XXXX/YYYYYY-{color.png, depth.png, label.png, meta.mat}   real videos
//   ROOT/data_syn/NNNNNN-{color.png, depth.png, label.png, meta.mat}    synthetic frames
//   ROOT/models/{cls}/points.xyz                                        model points, metres
// and the reference's dataset_config/ files: train_data_list.txt, test_data_list.txt
// ("data/0048/000001"), keyframe.txt ("0048/000001"), classes.txt, ycb_kps/{cls}_8_kps.txt and
// {cls}_corners.txt.
#pragma once

#include "symfm6d/geometry/camera.h"
#include "symfm6d/io/ycb_meta.h"

#include <Eigen/Core>
#include <opencv2/core.hpp>

#include <string>
#include <vector>

namespace symfm6d::io {

/// Where the camera of a YCB-Video frame comes from.
enum class YcbCameraSource {
  /// meta.mat's intrinsic_matrix when the file has one, else K by video number. In the released
  /// data both agree (K1/K2); a user's own data with other intrinsics is then read correctly.
  kMetaIfPresent,
  /// K1/K2 by video number (YcbCameraForItem), exactly as the reference (FFB6D/SyMFM6D
  /// ycb_dataset.py) does, ignoring intrinsic_matrix.
  kByVideoNumber,
};

struct YcbReadOptions {
  YcbCameraSource camera_source = YcbCameraSource::kMetaIfPresent;
  /// When > 0, class ids in meta.mat and label.png must be <= num_classes (21 in YCB-Video), so
  /// an unknown object id is an error naming the file.
  int num_classes = 0;
};

/// One YCB-Video frame, all images 640×480 in the released data (sizes are checked to agree).
struct YcbFrame {
  std::string item;                ///< The list item, e.g. "data/0048/000001".
  cv::Mat color;                   ///< CV_8UC3, RGB.
  cv::Mat depth;                   ///< CV_32FC1, metres (raw / factor_depth), 0 = missing.
  cv::Mat label;                   ///< CV_8UC1 or CV_16UC1 class ids, 0 = background.
  YcbMeta meta;                    ///< Poses (cam_from_obj), class ids, optional camera motion.
  geometry::PinholeCamera camera;  ///< Intrinsics (see YcbCameraSource), image size set.
};

/// The file prefix of a list item: ROOT/item, to which "-color.png" etc. are appended.
std::string YcbItemPrefix(const std::string& root, const std::string& item);

/// Reads colour, depth (metres via meta's factor_depth), label and meta of `item`
/// ("data/XXXX/YYYYYY" or "data_syn/NNNNNN") under `root`. Throws core::Error naming the file
/// and the problem on any missing or malformed file, when the image sizes disagree, or when the
/// item is neither form, or (with options.num_classes) a class id is unknown.
YcbFrame ReadYcbFrame(const std::string& root,
                      const std::string& item,
                      const YcbReadOptions& options = {});

/// Multi-view: cam0_from_camv (metres) for the frames of one video (views[0] is view 0), from
/// each meta's rotation_translation_matrix (world → camera): T_w2c(0) · T_w2c(v)⁻¹, as the
/// reference's transform_sample. Throws naming the item when a meta has no camera pose.
std::vector<geometry::Rigid3d> YcbCam0FromCams(const std::vector<YcbFrame>& views);

/// A list of items (train_data_list.txt, test_data_list.txt, train_data_list_real_only.txt), one
/// "data/XXXX/YYYYYY" or "data_syn/NNNNNN" per line. Throws naming the file and line on a
/// malformed item.
std::vector<std::string> ReadYcbItemList(const std::string& path);

/// The items of one folder of ROOT on disk, `folder` being "data/XXXX" or "data_syn": every
/// {frame}-meta.mat with an all-digit frame number, as "folder/frame", sorted. Empty when the
/// folder does not exist.
std::vector<std::string> ListYcbFolderItems(const std::string& root, const std::string& folder);

/// keyframe.txt ("0048/000001" per line), returned as items "data/0048/000001". Also reads the
/// dataset's image_sets/*.txt lists, which use the same "XXXX/YYYYYY" form.
std::vector<std::string> ReadYcbKeyframes(const std::string& path);

/// classes.txt: one class name per line; class id = line number (1-based), so the name of id c is
/// names[c − 1].
std::vector<std::string> ReadYcbClasses(const std::string& path);

/// models/{cls}/points.xyz (N lines of x y z in metres, object frame) as 3×N.
Eigen::Matrix3Xd ReadXyzPoints(const std::string& path);

/// A keypoint file such as ycb_kps/{cls}_8_kps.txt: K lines of x y z (metres, object frame) as
/// 3×K. `expected_count` > 0 checks K.
Eigen::Matrix3Xd ReadKeypoints(const std::string& path, int expected_count = 0);

/// {cls}_corners.txt (8 bounding-box corners, metres, object frame): the centre keypoint, the
/// mean of the corners, as the reference.
Eigen::Vector3d ReadCenterFromCorners(const std::string& path);

}  // namespace symfm6d::io
