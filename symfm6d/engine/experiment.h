// Experiment configuration: one YAML file (configs/train/*.yaml) for symfm6d_train,
// symfm6d_eval and symfm6d_infer, with sections model, data, train, loss and eval. Every key is
// optional and documented in configs/train/default.yaml; `--set section.key=value` overrides a
// file value (the value is parsed as YAML). An unknown key is an error that names the nearest
// valid key; a wrong type or a value out of range names the key and the source.
#pragma once

#include "symfm6d/data/dataset.h"
#include "symfm6d/engine/pose_estimation.h"
#include "symfm6d/engine/trainer.h"
#include "symfm6d/eval/matching.h"
#include "symfm6d/models/config.h"

#include <string>
#include <vector>

namespace symfm6d::engine {

struct DataConfig {
  std::string dataset;         ///< Dataset root (BOP: models/, train/, val/ ...).
  std::string format = "bop";  ///< bop, ycbv or mvycb (data/frame_source.h).
  std::string train_split = "train";
  std::string val_split = "val";
  std::string test_split = "test";
  int num_views = 3;
  int max_train_scenes = -1;  ///< −1: all.
  int max_val_scenes = -1;
  int workers = 2;          ///< Loader threads building samples ahead of the trainer.
  std::string groups_file;  ///< Fixed evaluation groups; empty: consecutive image ids.
  bool augment = true;      ///< Training only.
  preprocess::AugmentOptions augmentation;
  data::CameraNoiseOptions camera_noise;  ///< Training and evaluation (robustness runs).
  double min_visib_fract = 0.0;
  preprocess::SampleOptions sample;  ///< points_per_view, min_points, fill_depth, hypotheses.
  data::ObjectModelOptions objects;
};

struct EvalConfig {
  PoseEstimationOptions pose;
  bool icp =
      false;  ///< Refine every pose with ICP against its segmented points (not in the reference).
  geometry::IcpOptions icp_options;
  /// Ground-truth objects with fewer labelled points in the fused cloud are not scored.
  int min_object_points = 20;
  double max_threshold_m = 0.1;        ///< AUC range (YCB-Video: 10 cm).
  double accuracy_threshold_m = 0.02;  ///< "< 2 cm".
  int max_samples = -1;                ///< Validation during training: at most this many.
  int overlays = 4;                    ///< symfm6d_eval: overlay images of the first N samples.
  /// How estimates are matched to ground truth (eval/matching.h): bop, ycbv,
  /// optimistic-lowest-error, or auto (ycbv for data.format ycbv, bop otherwise).
  std::string matching = "auto";
  /// symfm6d_eval: score exactly the objects of this instances.csv (another evaluation's), the
  /// common list of a paired comparison; empty: objects with min_object_points.
  std::string instances_file;
};

struct ExperimentConfig {
  models::ModelConfig model;
  DataConfig data;
  TrainerOptions train;            ///< run_dir and architecture are set by the app.
  std::string init_checkpoint;     ///< Start from these weights (e.g. a single-view run's best.pt).
  int threads = 0;                 ///< torch intra-op threads (0: all cores).
  distributed::GroupOptions dist;  ///< train.dist_backend, train.dist_timeout_s.
  EvalConfig eval;
  std::vector<std::string> source;  ///< Where the values came from (file, --set lines).

  /// eval.matching resolved against data.format.
  eval::Matching Matching() const;
  /// Everything resolved as YAML text (readable by ParseExperimentConfig); the model inline.
  std::string ToYaml() const;
  /// Data options of a split: training (random grouping, augmentation) or evaluation (fixed).
  data::DatasetOptions DatasetOptionsFor(const std::string& split,
                                         bool training,
                                         uint64_t seed) const;
  void Check() const;
  /// Throws naming data.points_per_view when `num_views` views of it leave fewer points in the
  /// last RandLA-Net layer than the model's knn (Check does this for data.num_views; inference
  /// may run on fewer views).
  void CheckPointsForViews(int num_views) const;
  /// Throws naming the key to change when an object of `models` cannot be trained or scored with
  /// this configuration: an id not below model.n_classes, or more symmetry hypotheses than
  /// data.num_hypotheses slots. `dataset` names the models' folder in the message.
  void CheckObjects(const data::ObjectModels& models, const std::string& dataset) const;
};

/// The architecture string written into checkpoints: the registry name and every option that
/// shapes a parameter, e.g. "symfm6d n_classes=22 n_keypoints=8 resnet_depth=18 ...".
std::string ArchitectureString(const models::ModelConfig& model);

/// Every valid dotted key ("train.lr", "data.num_views", ...); "model" takes a path or a mapping.
std::vector<std::string> ExperimentConfigKeys();

/// Parses YAML text into `config` (keys absent keep their values). `source` names the text in
/// errors; a relative model path is resolved against `base_dir`.
void ParseExperimentConfig(const std::string& yaml_text,
                           const std::string& source,
                           const std::string& base_dir,
                           ExperimentConfig& config);

/// Applies "section.key=value" overrides (value as YAML).
void ApplyOverrides(const std::vector<std::string>& overrides, ExperimentConfig& config);

/// Reads `path` (empty: defaults only), applies `overrides`, checks the result.
ExperimentConfig LoadExperimentConfig(const std::string& path,
                                      const std::vector<std::string>& overrides = {});

}  // namespace symfm6d::engine
