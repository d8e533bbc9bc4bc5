// Writing synthetic scenes in the two layouts of the reference's datasets, so that the readers
// (io/ycb.h, io/mvycb.h, data/frame_source.h) are tested on files in each real format:
//
// YCB-Video (formats_metrics.md §4, docs/method.md §7), one video per scene:
//   ROOT/data/{video:04d}/{frame:06d}-color.png    RGB, frames numbered from 000001
//                         {frame:06d}-depth.png    uint16, raw / factor_depth = metres
//                         {frame:06d}-label.png    uint8 class id per pixel (visible parts)
//                         {frame:06d}-meta.mat     factor_depth, cls_indexes, poses (3×4×N),
//                                                  intrinsic_matrix, rotation_translation_matrix
//                                                  (world → camera, the annotated pose), center
//   ROOT/models/{name}/points.xyz                  surface samples, metres
//   ROOT/models/models_info.json                   BOP form keyed by class id (symfm6d's
//                                                  addition: the exact symmetries)
//   ROOT/dataset_config/classes.txt                line c = name of class id c
//   ROOT/dataset_config/{split}_data_list.txt      "data/XXXX/YYYYYY" per frame
//   ROOT/dataset_config/ycb_kps/{name}_8_kps.txt, {name}_corners.txt
// cls_indexes lists the objects with visible pixels in that frame, as YCB-Video's files do.
//
// MV-YCB SymMovCam (docs/method.md §2, §7), one sequence per scene:
//   ROOT/data/sequence{%09d}/images/frame{%04d}.jpg   frames numbered from 0050
//                           /depth/depth{%04d}.png     uint16 = z · cos(atan(r / f)) · 65536
//                                                      (the inverse of the reverse correction);
//                                                      0 where that exceeds 65535 (z ≳ 1 m)
//                           /segment/segment{%04d}.png class id per pixel
//                           /poses/pose{%04d}.yaml     `cam`: the Blender camera's camera →
//                                                      world (OpenCV columns 1, 2 negated); per
//                                                      object `{short name}.{k:03d}`: `matrix`
//                                                      = cam_from_obj with row 1 negated,
//                                                      `in_frame`
//   ROOT/dataset_config/classes_with_numbers.txt, ROOT/image_sets/{split}.txt (sequence ids)
//   ROOT/obj_kps/{short name}_8_kps.txt, {short name}_corners.txt; ROOT/models/ as above.
// The camera must be io::SymMovCamCamera() (640×480, f = 497.7778).
//
// Each video / sequence is written to a hidden temporary folder and renamed when complete, as
// the BOP writer does.
#pragma once

#include "symfm6d/io/dataset_format.h"
#include "symfm6d/render/generator.h"
#include "symfm6d/render/scene.h"

#include <string>
#include <vector>

namespace symfm6d::render {

struct YcbWriteOptions {
  double factor_depth = 10000.0;  ///< YCB-Video: raw depth units per metre.
  int png_compression = -1;       ///< As BopWriteOptions::png_compression.
  bool compress_meta = false;     ///< zlib-compressed meta.mat variables.
  int jpeg_quality = 95;          ///< MV-YCB colour images.
  int model_points = 2620;        ///< Points per points.xyz.
  void Check() const;
};

/// Class names by id for the class list files: names[id − 1]; ids without a catalogue object
/// get "unused_{id:03d}" so the line numbers stay the class ids.
std::vector<std::string> ClassNamesById(const std::vector<CatalogueObject>& catalogue);

/// ROOT/models/ (points.xyz per object and models_info.json) shared by both layouts.
void WriteYcbStyleModels(const std::string& root,
                         const std::vector<CatalogueObject>& catalogue,
                         const YcbWriteOptions& options = {});

// ---- YCB-Video.

/// Models, dataset_config/classes.txt and dataset_config/ycb_kps/ (FPS keypoints and corners).
void WriteYcbDatasetFiles(const std::string& root,
                          const std::vector<CatalogueObject>& catalogue,
                          const YcbWriteOptions& options = {});
/// ROOT/data/{video:04d}.
std::string YcbVideoDir(const std::string& root, int video);
/// The frame items "data/{video:04d}/{frame:06d}" of a written video, sorted (empty when the
/// video folder does not exist).
std::vector<std::string> YcbVideoItems(const std::string& root, int video);
/// Writes one scene as video `video` (temporary folder, then rename). Throws naming the path on
/// failure and when the video exists.
void WriteYcbVideo(const std::string& root,
                   int video,
                   const SyntheticScene& scene,
                   const YcbWriteOptions& options = {});
/// Writes dataset_config/{split}_data_list.txt listing every frame of `videos` (atomically).
void WriteYcbItemList(const std::string& root,
                      const std::string& split,
                      const std::vector<int>& videos);

// ---- MV-YCB SymMovCam.

/// Models, dataset_config/classes_with_numbers.txt and obj_kps/.
void WriteMvYcbDatasetFiles(const std::string& root,
                            const std::vector<CatalogueObject>& catalogue,
                            const YcbWriteOptions& options = {});
/// ROOT/data/sequence{%09d}.
std::string MvYcbSequenceDir(const std::string& root, int sequence);
/// Writes one scene as `sequence`; returns the share of valid depth pixels lost because they
/// exceed the format's range (about 1 m). Throws naming the path on failure, when the sequence
/// exists, and when a view's camera is not io::SymMovCamCamera().
double WriteMvYcbSequence(const std::string& root,
                          int sequence,
                          const SyntheticScene& scene,
                          const std::vector<CatalogueObject>& catalogue,
                          const YcbWriteOptions& options = {});
/// Writes image_sets/{split}.txt, one sequence id per line (atomically).
void WriteMvYcbSplit(const std::string& root,
                     const std::string& split,
                     const std::vector<int>& sequences);

/// The scene folder of `scene_id` in `format` (BOP: DATASET/{split}/{scene:06d}).
std::string FormatSceneDir(io::DatasetFormat format,
                           const std::string& root,
                           const std::string& split,
                           int scene_id);
/// Removes the hidden temporaries an interrupted run left in `format`; returns how many.
int RemoveStaleFormatTemporaries(io::DatasetFormat format,
                                 const std::string& root,
                                 const std::string& split);

/// Class id image (CV_8UC1, or CV_16UC1 when an id exceeds 255) of a view: the obj_id of the
/// object seen at each pixel, 0 for table and background.
cv::Mat ClassLabelImage(const SceneView& view);

}  // namespace symfm6d::render
