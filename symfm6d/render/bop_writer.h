// Writing synthetic scenes in the BOP format (formats_metrics.md §1), readable by io::BopDataset:
//
//   DATASET/camera.json                          fx fy cx cy width height depth_scale
//   DATASET/models/obj_{id:06d}.ply (+ .png)     millimetres, normals, texture_u/v
//   DATASET/models/models_info.json              diameter, bbox, symmetries (mm)
//   DATASET/{split}/{scene:06d}/
//       scene_camera.json    cam_K, depth_scale, cam_R_w2c, cam_t_w2c (mm): the annotated poses
//       scene_camera_true.json   (WiggleCam only) the same with the true poses
//       scene_gt.json        obj_id, cam_R_m2c, cam_t_m2c (mm), one entry per placed object
//       scene_gt_info.json   bbox_obj, bbox_visib, px_count_all/valid/visib, visib_fract
//       rgb/{im:06d}.png  depth/{im:06d}.png (uint16, value · depth_scale = mm; 0 = none or
//       beyond 65535 units)  mask/ and mask_visib/{im:06d}_{gt:06d}.png (8-bit 0/255, or 1-bit
//       with BopWriteOptions::bilevel_masks)
//
// A scene is first written to DATASET/{split}/.{scene:06d}.tmp and renamed when complete, so a
// scene folder that exists is complete; a re-run skips it and removes stale temporaries.
#pragma once

#include "symfm6d/render/generator.h"
#include "symfm6d/render/scene.h"

#include <string>
#include <vector>

namespace symfm6d::render {

struct BopWriteOptions {
  double depth_scale = 0.1;  ///< Millimetres per depth unit (YCB-V BOP: 0.1 mm).
  /// zlib level 0..9 for every PNG, or −1: OpenCV's speed-tuned encoder (SUB filter, zlib level
  /// 1, RLE strategy), about 2× faster than level 1 with adaptive filters for ~8 % larger files.
  int png_compression = -1;
  /// Masks as 1-bit greyscale PNGs (OpenCV and io::ReadMaskPng read them as 0/255; PIL/imageio
  /// give booleans or 0/1, so test `> 0`): about 2× faster to encode than the 8-bit 0/255 PNGs
  /// BOP's own files have (the default).
  bool bilevel_masks = false;
  void Check() const;
};

/// DATASET/{split}/{scene:06d}.
std::string BopSceneDir(const std::string& dataset_dir, const std::string& split, int scene_id);

/// True when the scene folder exists (complete by construction).
bool BopSceneExists(const std::string& dataset_dir, const std::string& split, int scene_id);

/// Removes DATASET/{split}/.*.tmp folders left by an interrupted run; returns how many.
int RemoveStaleSceneTemporaries(const std::string& dataset_dir, const std::string& split);

/// The longest edge of the models_eval meshes, metres (BOP's models_eval are resampled meshes
/// whose vertices ADD / ADD-S average over).
inline constexpr double kModelsEvalMaxEdgeM = 0.005;

/// Writes DATASET/models/ (every catalogue object, atomically per file) with models_info.json and
/// models_names.json ({"obj_id": "name"}: the names reports print, beyond BOP's format), and
/// DATASET/models_eval/: the same surfaces with no edge longer than kModelsEvalMaxEdgeM
/// (mesh::SubdivideLongEdges), untextured.
void WriteBopModels(const std::string& dataset_dir, const std::vector<CatalogueObject>& catalogue);

/// Writes DATASET/camera.json for `camera`.
void WriteBopCameraJson(const std::string& dataset_dir,
                        const geometry::PinholeCamera& camera,
                        double depth_scale);

/// scene_camera.json text for the views (annotated poses, or the true ones when `true_poses`).
std::string BopSceneCameraJson(const SyntheticScene& scene, double depth_scale, bool true_poses);
/// scene_gt.json text.
std::string BopSceneGtJson(const SyntheticScene& scene);
/// scene_gt_info.json text.
std::string BopSceneGtInfoJson(const SyntheticScene& scene);

/// Writes one scene (temporary folder, then rename). Throws core::Error naming the path on any
/// failure, and when the scene folder already exists.
void WriteBopScene(const std::string& dataset_dir,
                   const std::string& split,
                   int scene_id,
                   const SyntheticScene& scene,
                   const BopWriteOptions& options = {});

/// Writes an image with OpenCV; `compression` as BopWriteOptions::png_compression (PNG only),
/// `bilevel`: a 0/255 mask as a 1-bit PNG, `jpeg_quality` > 0 for JPEG files. Throws naming the
/// path when the image cannot be written.
void WriteImage(const std::string& path,
                const cv::Mat& image,
                int compression = -1,
                bool bilevel = false,
                int jpeg_quality = 0);

/// The hidden temporary of a scene folder: PARENT/.{name}.tmp for PARENT/{name}. Creates it
/// afresh (removing an old one) with the given subfolders; throws when `final_dir` exists.
std::string CreateSceneTemporary(const std::string& final_dir,
                                 const std::vector<std::string>& subfolders);
/// Renames a complete temporary to its final name; throws naming both on failure.
void CommitSceneTemporary(const std::string& temp_dir, const std::string& final_dir);
/// Removes the hidden ".*.tmp" folders in `parent_dir`; returns how many.
int RemoveHiddenTemporaries(const std::string& parent_dir);

/// Counts of DepthToUint16: pixels with depth, and those of them beyond the uint16 range.
struct DepthUnitCounts {
  int64_t valid = 0;
  int64_t lost = 0;
};

/// Depth (CV_32FC1 metres) as uint16 units: round(z · units_per_m), where z is the depth, or,
/// with `ray_camera`, z / sqrt(1 + ((u − cx)² + (v − cy)²) / fx²) (MV-YCB's stored "reverse
/// correction"); 0 stays 0 and values beyond 65535 become 0 (unmeasurable). BOP: units_per_m =
/// 1000 / depth_scale; YCB-Video: factor_depth. Adds to `counts` when given.
cv::Mat DepthToUint16(const cv::Mat& depth_m,
                      double units_per_m,
                      const geometry::PinholeCamera* ray_camera = nullptr,
                      DepthUnitCounts* counts = nullptr);

}  // namespace symfm6d::render
