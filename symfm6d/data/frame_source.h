// The three dataset layouts read as one interface of scenes and frames: BOP (any dataset and
// split), YCB-Video (data/XXXX videos, data_syn frames, image-set lists) and MV-YCB SymMovCam
// (sequences of views). MultiViewDataset builds its multi-view samples on a FrameSource, and
// `symfm6d_dataset check` reads every frame through it.
//
// Scenes and images per layout:
//   bop    scene = DATASET/{split}/{scene:06d}, image = im_id.
//   ycbv   scene = video XXXX of data/XXXX, image = frame YYYYYY; the frames of data_syn/ form
//          the pseudo-scene kYcbSyntheticScene (single-view only: their frames are unrelated).
//          The split is a list file: `split` itself when it names a file, else
//          ROOT/dataset_config/{split}_data_list.txt, else ROOT/image_sets/{split}.txt; an empty
//          split is every frame on disk.
//   mvycb  scene = sequence, image = frame number (from 50); the split is image_sets/{split}.txt.
// Frames: every pose is cam_from_obj of the frame's own camera, metres; world_from_cam from the
// layout's camera poses (BOP cam_R_w2c/cam_t_w2c, YCB rotation_translation_matrix, MV-YCB cam).
#pragma once

#include "symfm6d/data/dataset.h"
#include "symfm6d/geometry/camera.h"
#include "symfm6d/geometry/rigid3.h"

#include <opencv2/core.hpp>

#include <memory>
#include <optional>
#include <set>
#include <string>
#include <vector>

namespace symfm6d::data {

/// The scene id of YCB-Video's data_syn/ frames.
inline constexpr int kYcbSyntheticScene = -1;

/// One annotated object of a frame.
struct FrameObject {
  int obj_id = 0;  ///< Class id (BOP obj_id; YCB / MV-YCB: line number of the class list).
  geometry::Rigid3d cam_from_obj;
  double visib_fract = -1;  ///< BOP scene_gt_info visib_fract; −1 when the layout has none.
  cv::Mat mask_visib;       ///< CV_8UC1 0/255 visible pixels (YCB, MV-YCB: label == obj_id).
};

/// One frame with its annotations.
struct SourceFrame {
  std::string where;  ///< The frame's files for messages, e.g. "ROOT/data/0048/000001".
  cv::Mat rgb;        ///< CV_8UC3 RGB.
  cv::Mat depth;      ///< CV_32FC1 metres, 0 = none.
  geometry::PinholeCamera camera;                   ///< Image size set.
  std::optional<geometry::Rigid3d> world_from_cam;  ///< When the layout has camera poses.
  std::vector<FrameObject> objects;
};

class FrameSource {
 public:
  virtual ~FrameSource() = default;
  virtual io::DatasetFormat format() const = 0;
  /// Scenes of the split, sorted.
  virtual std::vector<int> SceneIds() const = 0;
  /// The scene's images usable in multi-view groups (`multi_view`: with camera poses), sorted.
  virtual std::vector<int> ImageIds(int scene_id, bool multi_view) const = 0;
  /// Reads one frame; throws core::Error naming the file and the problem.
  virtual SourceFrame ReadFrame(int scene_id, int image_id) const = 0;
  /// The scene's folder (or list) for messages.
  virtual std::string SceneName(int scene_id) const = 0;
  /// Fixed (evaluation) groups of `num_views` images of one scene, view 0 first. Default: the
  /// images in consecutive chunks. MV-YCB: the reference's groups (frames 50..50+n−1 and their
  /// cyclic rotations, MvYcbViewGroups).
  virtual std::vector<ViewGroup> FixedGroups(int scene_id,
                                             const std::vector<int>& images,
                                             int num_views) const;
  /// Throws naming the annotation file when an annotated class id is not in `known` (BOP checks
  /// every scene up front; the other layouts check each frame as it is read).
  virtual void CheckObjectIds(int scene_id, const std::set<int>& known) const;
};

/// Opens `dataset_dir` / `split` in `format`. Throws naming the folder or file when it is missing.
std::shared_ptr<const FrameSource> OpenFrameSource(io::DatasetFormat format,
                                                   const std::string& dataset_dir,
                                                   const std::string& split);

/// True when `split` of `dataset_dir` exists in `format` (BOP: the folder; ycbv: its list;
/// mvycb: image_sets/{split}.txt).
bool SplitExists(io::DatasetFormat format,
                 const std::string& dataset_dir,
                 const std::string& split);

/// Object models of the YCB-Video or MV-YCB layout:
///   classes   ycbv: dataset_config/classes.txt or image_sets/classes.txt;
///             mvycb: dataset_config/classes_with_numbers.txt (class id = line number);
///   points    models/{name}/points.xyz (metres; classes without one are skipped); eval_points
///             (kToolbox) are all of them, model_points at most num_model_points of them;
///   keypoints ycbv: dataset_config/ycb_kps/ or ycb_kps/{name}_{K}_kps.txt; mvycb:
///             obj_kps/{short name}_{K}_kps.txt; else FPS on the points (deterministic);
///   centre    the matching {name}_corners.txt (mean of the corners), else the points' box centre;
///   symmetry  models/models_info.json (BOP form keyed by class id) when present, else
///             dataset_config/symmetries.txt (the reference's CSV, keyed by name), else none.
/// Throws naming the file on a malformed file and when no class has points.
ObjectModels LoadYcbStyleObjectModels(io::DatasetFormat format,
                                      const std::string& dataset_dir,
                                      const ObjectModelOptions& options = {});

/// The object models of any layout (LoadBopObjectModels for BOP).
ObjectModels LoadObjectModels(io::DatasetFormat format,
                              const std::string& dataset_dir,
                              const ObjectModelOptions& options = {});

}  // namespace symfm6d::data
