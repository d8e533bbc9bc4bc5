// Evaluation of a model on a dataset: forward pass, pose stage, matching to the ground truth,
// ADD / ADD-S per object and the YCB-Video summary (per class, pooled "All", mean over classes).
// Shared by symfm6d_train (validation each epoch) and symfm6d_eval.
#pragma once

#include "symfm6d/data/dataset.h"
#include "symfm6d/engine/experiment.h"
#include "symfm6d/engine/pose_estimation.h"
#include "symfm6d/eval/auc.h"
#include "symfm6d/eval/instances.h"
#include "symfm6d/eval/matching.h"
#include "symfm6d/losses/losses.h"
#include "symfm6d/models/network.h"

#include <torch/torch.h>

#include <functional>
#include <map>
#include <memory>
#include <set>
#include <vector>

namespace symfm6d::engine {

/// The pose stage's view of the object models.
std::map<int, ClassModel> ClassModels(const data::ObjectModels& models);

/// The symmetric classes of `models` (ADD-S in ADD(-S)).
std::vector<int> SymmetricClassIds(const data::ObjectModels& models);

/// One ADD-S evaluator (a k-d tree) per class over its eval_points, and the per-class view of
/// them that eval::MatchImage takes. Not copyable: `by_class` points into `owned`.
struct ClassErrorEvaluators {
  explicit ClassErrorEvaluators(const data::ObjectModels& models);
  ClassErrorEvaluators(const ClassErrorEvaluators&) = delete;
  ClassErrorEvaluators& operator=(const ClassErrorEvaluators&) = delete;
  std::map<int, std::unique_ptr<eval::AddSEvaluator>> owned;
  std::map<int, const eval::AddSEvaluator*> by_class;
};

/// What ADD / ADD-S were averaged over, for reports: each source with the point count per class,
/// e.g. "models_eval vertices (points per class, 1: 21057, 2: 10042)".
std::string EvalPointsSummary(const data::ObjectModels& models);

/// One scored ground-truth object of a sample.
struct ObjectResult {
  eval::InstanceKey key;  ///< Names the object in every evaluation of the same groups.
  int class_id = 0;
  geometry::Rigid3d cam0_from_obj_gt;
  std::optional<PoseEstimate> estimate;  ///< Empty: missed (errors are +inf).
  int64_t labelled_points = 0;           ///< Its points in the fused cloud.
  double add = 0, adds = 0;              ///< Metres.
  /// Mean distance of the estimate's voted keypoints to the ground truth's, for the annotated
  /// pose and for the nearest symmetry hypothesis (eval/instances.h); NaN when missed.
  double kp_err_m = 0, kp_err_nearest_hyp_m = 0;
};

struct SampleResult {
  data::ViewGroup group;
  std::vector<PoseEstimate> estimates;  ///< Every pose the stage returned.
  std::vector<ObjectResult> objects;    ///< Scored ground truth.
  double loss = 0;
  double load_s = 0, forward_s = 0, pose_s = 0;
};

struct EvaluationResult {
  std::vector<SampleResult> samples;
  std::vector<eval::InstanceErrors> instances;
  std::vector<eval::InstanceRecord> records;  ///< The same objects, in the same order.
  eval::MetricSummary summary;
  double mean_loss = 0;
  int64_t skipped = 0;  ///< Unusable samples (too few points, unreadable files).
  double mean_forward_s = 0, mean_pose_s = 0, mean_load_s = 0;
  double mean_pose_s_per_object = 0;
};

/// Called for every evaluated sample (overlays, result files).
using SampleCallback =
    std::function<void(const data::LoadedSample&, const models::ModelOutput&, const SampleResult&)>;

struct EvaluateOptions {
  EvalConfig config;
  eval::Matching matching = eval::Matching::kBop;  ///< ExperimentConfig::Matching().
  /// When set, exactly these objects are scored (whatever their points in the cloud; a miss is an
  /// infinite error), and each must be among the evaluated samples' objects: the common list
  /// of a paired comparison (eval.instances_file).
  std::shared_ptr<const std::set<eval::InstanceKey>> instances;
  losses::LossOptions loss;
  torch::Device device = torch::kCPU;
  int workers = 2;
  bool progress = true;
  std::string label = "eval";
};

/// Evaluates `model` (switched to eval mode, no gradients) on every sample of `dataset` (epoch 0,
/// in order; at most config.max_samples when >= 0). Ground-truth objects with at least
/// config.min_object_points labelled points (or those of `instances`) are scored, matched to the
/// estimates by `matching` (eval::MatchImage). Throws when no sample is usable, or when a listed
/// instance is not found.
EvaluationResult Evaluate(models::PoseNet& model,
                          std::shared_ptr<const data::MultiViewDataset> dataset,
                          const EvaluateOptions& options,
                          const SampleCallback& callback = nullptr);

}  // namespace symfm6d::engine
