// Multi-view samples from BOP datasets on disk (the layout symfm6d_generate writes and BOP's own
// datasets, formats_metrics.md §1): object models, grouping of views, augmentation, and the
// samples the network trains and is evaluated on.
//
// Frames: every pose here is cam0_from_obj (view 0 of the group), metres. Class ids are BOP
// obj_ids (YCB-Video: 1..21, the network's class 0 is the background).
#pragma once

#include "symfm6d/geometry/rigid3.h"
#include "symfm6d/geometry/symmetry.h"
#include "symfm6d/io/bop.h"
#include "symfm6d/io/dataset_format.h"
#include "symfm6d/models/input_contract.h"
#include "symfm6d/preprocess/augment.h"
#include "symfm6d/preprocess/sample_builder.h"

#include <Eigen/Core>

#include <cstdint>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

namespace symfm6d::data {

class FrameSource;

/// What training, pose fitting and scoring need of one object class.
struct ObjectModel {
  int class_id = 0;  ///< BOP obj_id.
  /// BOP: the name in models/models_names.json, else "obj_000001"; YCB-Video and MV-YCB: the
  /// class name (that of the reference's keypoint files).
  std::string name;
  Eigen::Matrix3Xd keypoints_in_obj;                        ///< 3×K, metres.
  Eigen::Vector3d centre_in_obj = Eigen::Vector3d::Zero();  ///< Bounding-box centre.
  geometry::ObjectSymmetry symmetry;          ///< From models_info.json (empty: none).
  std::vector<geometry::Rigid3d> hypotheses;  ///< geometry::SymmetryHypotheses, identity first.
  Eigen::Matrix3Xd model_points;  ///< 3×P surface samples, metres (ICP, overlays, checks).
  /// 3×E points that ADD and ADD-S average over, metres (ObjectModelOptions::eval_points).
  Eigen::Matrix3Xd eval_points;
  std::string eval_points_source;  ///< Where eval_points come from, e.g. "models_eval vertices".
  double diameter_m = 0;
  double radius_m = 0;  ///< Half the bounding-box diagonal (the pose stage's centre filter).
  bool symmetric() const { return !symmetry.empty(); }
};
using ObjectModels = std::map<int, ObjectModel>;

/// The points ADD and ADD-S average over.
enum class EvalPoints {
  /// The field's toolboxes: bop_toolkit's vertices of models_eval/obj_*.ply (the vertices of
  /// models/obj_*.ply when there is no models_eval), the YCB-Video toolbox's every point of
  /// models/{name}/points.xyz.
  kToolbox,
  /// model_points: num_model_points surface samples (BOP), or as many of points.xyz's points.
  kSamples,
};
/// "toolbox" / "samples"; the parse throws naming `what` and the valid names.
const char* EvalPointsName(EvalPoints points);
EvalPoints ParseEvalPoints(const std::string& name, const std::string& what);

struct ObjectModelOptions {
  int num_keypoints = 8;
  int num_model_points = 2000;  ///< Surface samples of model_points.
  EvalPoints eval_points = EvalPoints::kToolbox;
  int continuous_steps = 16;  ///< Hypotheses per continuous axis (the reference's 16).
  uint64_t seed = 0;          ///< Surface sampling and FPS.
  void Check() const;
};

/// Reads DATASET/models/models_info.json and every obj_{id:06d}.ply it lists (mm → m).
/// Names from DATASET/models/models_names.json when present ({"1": "name"}, written by
/// symfm6d_generate). eval_points (kToolbox): the vertices of DATASET/models_eval/obj_{id:06d}.ply
/// when that file exists, else the vertices of the model itself. Keypoints:
/// DATASET/models/kps/obj_{id:06d}_{K}_kps.txt when present (written by symfm6d_objects), otherwise
/// FPS on the surface (mesh::FpsKeypoints, deterministic). Throws naming the file on a missing or
/// malformed model.
ObjectModels LoadBopObjectModels(const std::string& dataset_dir,
                                 const ObjectModelOptions& options = {});

/// One multi-view group: images of one scene, view 0 first.
struct ViewGroup {
  int scene_id = 0;
  std::vector<int> image_ids;
  bool operator==(const ViewGroup& other) const {
    return scene_id == other.scene_id && image_ids == other.image_ids;
  }
};

/// Saved grouping lists (JSON: [{"scene_id": 0, "image_ids": [0, 1, 2]}, ...]) so evaluation
/// groups are reproducible. Written atomically; reading throws naming the file and the entry.
void WriteViewGroups(const std::string& path, const std::vector<ViewGroup>& groups);
std::vector<ViewGroup> ReadViewGroups(const std::string& path);

/// Camera-pose noise (WiggleCam-style training and robustness tests): every view but view 0 gets
/// its world_from_cam perturbed by a random rotation of angle ~ N(0, rotation_deg) about a random
/// axis and a translation ~ N(0, translation_m) per axis.
struct CameraNoiseOptions {
  double rotation_deg = 0;
  double translation_m = 0;
  bool enabled() const { return rotation_deg > 0 || translation_m > 0; }
  void Check() const;
};

struct DatasetOptions {
  /// The layout of dataset_dir (data/frame_source.h): bop, ycbv or mvycb.
  io::DatasetFormat format = io::DatasetFormat::kBop;
  std::string dataset_dir;  ///< Dataset root (BOP: holds models/ and the split folders).
  /// BOP: the split folder; ycbv: a list (file, or dataset_config/{split}_data_list.txt);
  /// mvycb: image_sets/{split}.txt.
  std::string split = "train";
  int num_views = 3;  ///< Views per sample (1: single-view, every image a sample).
  /// Training grouping, as the reference: every epoch, each scene gives
  /// floor(images / num_views) groups from a random permutation of its images (all images used,
  /// in random combinations). Off (evaluation): fixed groups (consecutive image ids) or
  /// `groups_file`.
  bool random_grouping = false;
  /// Fixed groups to use (ReadViewGroups); empty: consecutive. Groups with more images than
  /// num_views keep their first num_views (view 0 first): a 1-view evaluation of a 3-view run's
  /// groups.json sees the same view-0 images.
  std::string groups_file;
  int max_scenes = -1;         ///< Use only the first N scenes (−1: all).
  std::vector<int> scene_ids;  ///< Use only these scenes (empty: all).
  preprocess::SampleOptions sample;
  /// The network's input contract: the loader's ToBatch checks every sample against it. Build
  /// `sample` for it with ApplyInputContract (engine::ExperimentConfig::DatasetOptionsFor does).
  models::InputContract contract;
  bool augment = false;  ///< Colour augmentation (training only).
  preprocess::AugmentOptions augmentation;
  CameraNoiseOptions camera_noise;
  /// Visible-fraction threshold below which an annotated object is ignored for the targets
  /// (its points become background); BOP's scene_gt_info visib_fract.
  double min_visib_fract = 0.0;
  uint64_t seed = 0;
  void Check() const;
};

/// A sample with its provenance and ground truth.
struct LoadedSample {
  ViewGroup group;
  preprocess::Sample sample;
  std::vector<preprocess::ObjectTarget> objects;   ///< Annotated objects, cam0_from_obj.
  std::vector<geometry::Rigid3d> world_from_cams;  ///< As used (with camera noise when on).
  std::vector<geometry::PinholeCamera> cameras;
};

/// A split of any layout (DatasetOptions::format, data/frame_source.h) read as multi-view samples.
/// Get() is thread-safe (const) and deterministic: its randomness comes from (seed, epoch, index)
/// only.
class MultiViewDataset {
 public:
  /// Opens the split (BOP: reads every scene's JSON files and checks that each annotated obj_id
  /// has a model). Throws naming the file on bad input.
  MultiViewDataset(DatasetOptions options, ObjectModels models);

  const DatasetOptions& options() const { return options_; }
  const ObjectModels& models() const { return models_; }
  /// Samples per epoch.
  int64_t size() const;
  /// The groups of epoch `epoch` (random grouping changes them per epoch, seeded).
  std::vector<ViewGroup> Groups(int64_t epoch) const;

  /// Sample `index` of epoch `epoch`. nullopt when a view has too few valid points
  /// (preprocess::BuildSample). Throws core::Error naming the file on unreadable or malformed
  /// input (the trainer counts it and skips the sample with a warning).
  std::optional<LoadedSample> Get(int64_t epoch, int64_t index) const;

  /// Reads the views of one group (images, cameras, poses, instance labels) without sampling.
  std::vector<preprocess::ViewInput> ReadViews(const ViewGroup& group,
                                               std::vector<preprocess::ObjectTarget>* objects,
                                               uint64_t seed) const;

  /// Group `index` of epoch `epoch` (Groups(epoch)[index], without building the other scenes'
  /// groups). Throws when index is out of range.
  ViewGroup Group(int64_t epoch, int64_t index) const;

 private:
  /// The random groups of one scene in epoch `epoch`.
  std::vector<ViewGroup> SceneRandomGroups(int64_t epoch, int scene_id) const;

  DatasetOptions options_;
  ObjectModels models_;
  std::shared_ptr<const FrameSource> source_;
  std::vector<ViewGroup> fixed_groups_;
  std::map<int, std::vector<int>> scene_images_;  ///< Images usable in groups, per scene.
  int64_t random_group_count_ = 0;                ///< Groups per epoch with random grouping.
};

}  // namespace symfm6d::data
