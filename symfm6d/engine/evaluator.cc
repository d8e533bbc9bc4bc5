#include "symfm6d/engine/evaluator.h"

#include "symfm6d/core/check.h"
#include "symfm6d/core/logging.h"
#include "symfm6d/core/progress.h"
#include "symfm6d/core/timer.h"
#include "symfm6d/data/loader.h"
#include "symfm6d/eval/pose_error.h"

#include <limits>

namespace symfm6d::engine {

std::map<int, ClassModel> ClassModels(const data::ObjectModels& models) {
  std::map<int, ClassModel> classes;
  for (const auto& [id, model] : models) {
    ClassModel c;
    c.keypoints_in_obj = model.keypoints_in_obj;
    c.centre_in_obj = model.centre_in_obj;
    c.radius = model.radius_m;
    c.model_points = model.model_points;
    classes[id] = c;
  }
  return classes;
}

std::vector<int> SymmetricClassIds(const data::ObjectModels& models) {
  std::vector<int> ids;
  for (const auto& [id, model] : models) {
    if (model.symmetric()) ids.push_back(id);
  }
  return ids;
}

ClassErrorEvaluators::ClassErrorEvaluators(const data::ObjectModels& models) {
  for (const auto& [id, m] : models) {
    SYMFM6D_CHECK(m.eval_points.cols() > 0, "object ", id, " (", m.name,
                  ") has no points to compute ADD / ADD-S on");
    owned[id] = std::make_unique<eval::AddSEvaluator>(m.eval_points);
    by_class[id] = owned[id].get();
  }
}

std::string EvalPointsSummary(const data::ObjectModels& models) {
  std::map<std::string, std::vector<std::string>> by_source;
  for (const auto& [id, m] : models) {
    by_source[m.eval_points_source].push_back(std::to_string(id) + ": " +
                                              std::to_string(m.eval_points.cols()));
  }
  std::string text;
  for (const auto& [source, counts] : by_source) {
    if (!text.empty()) text += "; ";
    text += source + " (points per class, ";
    for (size_t i = 0; i < counts.size(); ++i) text += (i > 0 ? ", " : "") + counts[i];
    text += ")";
  }
  return text;
}

EvaluationResult Evaluate(models::PoseNet& model,
                          std::shared_ptr<const data::MultiViewDataset> dataset,
                          const EvaluateOptions& options,
                          const SampleCallback& callback) {
  SYMFM6D_CHECK(dataset != nullptr, "Evaluate: no dataset");
  options.config.pose.Check();
  torch::NoGradGuard no_grad;
  const bool was_training = model->is_training();
  model->eval();
  const std::map<int, ClassModel> classes = ClassModels(dataset->models());
  const ClassErrorEvaluators evaluators(dataset->models());

  int64_t n = dataset->size();
  if (options.config.max_samples >= 0) n = std::min<int64_t>(n, options.config.max_samples);
  data::LoaderOptions loader_options;
  loader_options.workers = options.workers;
  loader_options.shuffle = false;
  data::EpochLoader loader(dataset, 0, 0, loader_options);
  core::ProgressOptions progress;
  progress.enabled = options.progress;
  core::ProgressBar bar(std::max<int64_t>(n, 1), options.label, "sample", progress);

  EvaluationResult result;
  int64_t listed_found = 0;
  double loss_sum = 0;
  int64_t num_estimates = 0;
  core::Timer load_timer;
  for (int64_t i = 0; i < n; ++i) {
    std::optional<data::Example> example = loader.Next();
    SYMFM6D_CHECK(example.has_value(), "Evaluate: the loader ended early at ", i);
    const double load_s = load_timer.ElapsedSeconds();
    if (!example->ok()) {
      ++result.skipped;
      SYMFM6D_LOG_WARNING("{}: skipping sample {}: {}", options.label, i, example->error);
      bar.Update(1);
      load_timer.Restart();
      continue;
    }
    const data::LoadedSample& loaded = *example->sample;
    const data::Batch batch = data::ToDevice(*example->batch, options.device);
    SampleResult sample;
    sample.group = loaded.group;
    sample.load_s = load_s;
    core::Timer timer;
    const models::ModelOutput output = model->forward(batch.input);
    sample.loss = losses::ComputeLoss(output, batch.targets, options.loss).total.item<double>();
    sample.forward_s = timer.ElapsedSeconds();
    timer.Restart();
    const models::ModelOutput cpu{output.seg_logits.cpu(), output.kp_offsets.cpu(),
                                  output.ctr_offsets.cpu()};
    const torch::Tensor cloud = batch.input.cld_xyz[0][0].cpu();
    sample.estimates = EstimatePoses(cpu, 0, cloud, classes, options.config.pose);
    if (options.config.icp)
      RefinePosesIcp(sample.estimates, cpu, 0, cloud, classes, options.config.icp_options);
    sample.pose_s = timer.ElapsedSeconds();
    num_estimates += static_cast<int64_t>(sample.estimates.size());

    // Labelled points per class in the fused cloud (the generator places each object once, so a
    // class is an instance; with repeated objects every instance of a class gets the count).
    std::map<int, int64_t> labelled;
    for (int32_t label : loaded.sample.targets.labels) {
      if (label > 0) ++labelled[label];
    }
    std::vector<eval::PoseCandidate> candidates;
    for (const PoseEstimate& estimate : sample.estimates)
      candidates.push_back({estimate.class_id, estimate.cam0_from_obj, estimate.score});
    std::vector<eval::GroundTruthInstance> gts;
    std::map<int, int> occurrences;
    for (const preprocess::ObjectTarget& gt : loaded.objects) {
      const eval::InstanceKey key{loaded.group.scene_id, loaded.group.image_ids[0], gt.class_id,
                                  occurrences[gt.class_id]++};
      const int64_t count = labelled.count(gt.class_id) ? labelled[gt.class_id] : 0;
      if (evaluators.by_class.count(gt.class_id) == 0) continue;
      if (options.instances != nullptr) {
        if (options.instances->count(key) == 0) continue;
        ++listed_found;
      } else if (count < options.config.min_object_points) {
        continue;
      }
      ObjectResult object;
      object.key = key;
      object.class_id = gt.class_id;
      object.cam0_from_obj_gt = gt.cam0_from_obj;
      object.labelled_points = count;
      sample.objects.push_back(object);
      gts.push_back({gt.class_id, gt.cam0_from_obj});
    }
    const std::vector<eval::InstanceMatch> matches =
        eval::MatchImage(gts, candidates, evaluators.by_class, options.matching);
    for (size_t g = 0; g < gts.size(); ++g) {
      ObjectResult& object = sample.objects[g];
      if (matches[g].index >= 0)
        object.estimate = sample.estimates[static_cast<size_t>(matches[g].index)];
      object.add = matches[g].add;
      object.adds = matches[g].adds;
      const data::ObjectModel& model = dataset->models().at(object.class_id);
      object.kp_err_m = object.kp_err_nearest_hyp_m = std::numeric_limits<double>::quiet_NaN();
      if (object.estimate &&
          object.estimate->voted_keypoints.cols() == model.keypoints_in_obj.cols()) {
        const Eigen::Matrix3Xd& voted = object.estimate->voted_keypoints;
        auto error = [&](const geometry::Rigid3d& cam0_from_obj) {
          return (voted - cam0_from_obj * model.keypoints_in_obj).colwise().norm().mean();
        };
        object.kp_err_m = error(object.cam0_from_obj_gt);
        object.kp_err_nearest_hyp_m = object.kp_err_m;
        for (const geometry::Rigid3d& obj_from_obj : model.hypotheses) {
          object.kp_err_nearest_hyp_m =
              std::min(object.kp_err_nearest_hyp_m, error(object.cam0_from_obj_gt * obj_from_obj));
        }
      }
      result.instances.push_back({object.class_id, object.add, object.adds});
      result.records.push_back({object.key, model.symmetric(), object.add, object.adds,
                                object.kp_err_m, object.kp_err_nearest_hyp_m});
    }
    loss_sum += sample.loss;
    result.mean_forward_s += sample.forward_s;
    result.mean_pose_s += sample.pose_s;
    result.mean_load_s += sample.load_s;
    if (callback) callback(loaded, output, sample);
    result.samples.push_back(std::move(sample));
    char postfix[64];
    std::snprintf(postfix, sizeof(postfix), "%zu objects scored", result.instances.size());
    bar.Update(1, postfix);
    load_timer.Restart();
  }
  bar.Finish();
  if (was_training) model->train();
  const double used_samples = static_cast<double>(result.samples.size());
  SYMFM6D_CHECK(used_samples > 0, options.label, ": no usable sample among ", n, " (",
                result.skipped, " skipped)");
  if (options.instances != nullptr &&
      listed_found != static_cast<int64_t>(options.instances->size())) {
    std::set<eval::InstanceKey> missing = *options.instances;
    for (const eval::InstanceRecord& r : result.records) missing.erase(r.key);
    SYMFM6D_THROW(options.label, ": ", missing.size(), " of the ", options.instances->size(),
                  " listed objects are not among the evaluated samples' objects (first: ",
                  missing.empty() ? std::string("?") : missing.begin()->ToString(),
                  "); evaluate the same groups (data.groups_file) and split");
  }
  result.mean_loss = loss_sum / used_samples;
  result.mean_pose_s_per_object =
      num_estimates > 0 ? result.mean_pose_s / static_cast<double>(num_estimates) : 0.0;
  result.mean_forward_s /= used_samples;
  result.mean_pose_s /= used_samples;
  result.mean_load_s /= used_samples;
  if (!result.instances.empty()) {
    result.summary =
        eval::SummarizeMetrics(result.instances, SymmetricClassIds(dataset->models()),
                               options.config.max_threshold_m, options.config.accuracy_threshold_m);
  }
  return result;
}

}  // namespace symfm6d::engine
