#include "symfm6d/engine/trainer.h"

#include "symfm6d/core/check.h"
#include "symfm6d/core/logging.h"
#include "symfm6d/core/progress.h"
#include "symfm6d/core/timer.h"
#include "symfm6d/engine/lr_schedule.h"

#include <nlohmann/json.hpp>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <set>

namespace symfm6d::engine {

void TrainerOptions::Check() const {
  SYMFM6D_CHECK(epochs >= 1, "train.epochs must be >= 1, got ", epochs);
  SYMFM6D_CHECK(batch_size >= 1, "train.batch_size must be >= 1, got ", batch_size);
  SYMFM6D_CHECK(lr > 0, "train.lr must be > 0, got ", lr);
  SYMFM6D_CHECK(schedule != Schedule::kCyclic || cyclic_max_lr >= lr,
                "train.cyclic_max_lr must be >= train.lr");
  SYMFM6D_CHECK(clip_grad_norm >= 0, "train.clip_grad_norm must be >= 0");
  SYMFM6D_CHECK(!run_dir.empty(), "train.run_dir must be set");
  loss.Check();
}

std::vector<torch::Tensor> UniqueParameters(const torch::nn::Module& module) {
  std::vector<torch::Tensor> unique;
  std::set<const void*> seen;
  for (const torch::Tensor& p : module.parameters()) {
    if (seen.insert(p.unsafeGetTensorImpl()).second) unique.push_back(p);
  }
  return unique;
}

std::vector<EpochSummary> Train(models::PoseNet& model,
                                BatchSource& source,
                                const TrainerOptions& options,
                                const ValidateFn& validate) {
  options.Check();
  namespace fs = std::filesystem;
  fs::create_directories(options.run_dir);
  const std::string last_path = options.run_dir + "/last.pt",
                    best_path = options.run_dir + "/best.pt";
  torch::optim::Adam optimizer(UniqueParameters(*model), torch::optim::AdamOptions(options.lr));
  ReduceOnPlateau::Options plateau_options;
  plateau_options.initial_lr = options.lr;
  plateau_options.factor = options.plateau_factor;
  plateau_options.patience = options.plateau_patience;
  ReduceOnPlateau plateau(plateau_options);
  CyclicLr cyclic{options.lr, options.cyclic_max_lr, options.cyclic_step_size,
                  options.cyclic_step_size};

  TrainingState state;
  state.architecture = options.architecture;
  if (options.resume) {
    SYMFM6D_CHECK(fs::exists(last_path), last_path, ": no checkpoint to resume from");
    LoadCheckpoint(last_path, *model, &optimizer, &state, options.architecture);
    RestoreRngState(state);
    if (options.schedule == TrainerOptions::Schedule::kPlateau && !state.schedule.empty()) {
      plateau.FromJson(state.schedule);
    }
    SYMFM6D_LOG_INFO("resumed {} at epoch {}, step {}, sample {}", last_path, state.epoch,
                     state.step, state.data_position);
  }
  const int64_t per_epoch = source.size();
  SYMFM6D_CHECK(per_epoch >= options.batch_size, "the training set has ", per_epoch,
                " samples, fewer than train.batch_size = ", options.batch_size);
  const int64_t batches_per_epoch = per_epoch / options.batch_size;
  std::ofstream metrics(options.run_dir + "/metrics.jsonl", std::ios::app);

  std::vector<EpochSummary> summaries;
  for (int64_t epoch = state.epoch; epoch < options.epochs; ++epoch) {
    model->train();
    core::ProgressOptions progress;
    progress.enabled = options.progress;
    core::ProgressBar bar(
        batches_per_epoch,
        "epoch " + std::to_string(epoch + 1) + "/" + std::to_string(options.epochs), "batch",
        progress);
    bar.Update(state.data_position / options.batch_size);
    EpochSummary summary;
    summary.epoch = epoch;
    double loss_sum = 0;
    int64_t loss_count = 0;
    core::Timer timer;
    double data_s = 0, compute_s = 0;
    for (int64_t position = state.data_position; position + options.batch_size <= per_epoch;
         position += options.batch_size) {
      if (options.max_steps >= 0 && state.step >= options.max_steps) break;
      core::Timer step_timer;
      std::vector<data::Batch> parts;
      for (int64_t i = position; i < position + options.batch_size; ++i) {
        std::optional<data::Batch> batch = source.Get(epoch, i);
        if (!batch.has_value()) {
          ++summary.skipped;
          SYMFM6D_LOG_WARNING("skipped training sample {} of epoch {} ({} skipped so far)", i,
                              epoch, summary.skipped);
          continue;
        }
        parts.push_back(std::move(*batch));
      }
      state.data_position = position + options.batch_size;
      if (parts.empty()) continue;
      const data::Batch batch = data::Collate(parts);
      data_s += step_timer.ElapsedSeconds();
      step_timer.Restart();
      if (options.schedule == TrainerOptions::Schedule::kCyclic)
        SetLearningRate(optimizer, cyclic.At(state.step));
      optimizer.zero_grad();
      const models::ModelOutput output = model->forward(batch.input);
      const double forward_s = step_timer.ElapsedSeconds();
      const losses::LossTerms terms = losses::ComputeLoss(output, batch.targets, options.loss);
      const double loss = terms.total.item<double>();
      const double loss_s = step_timer.ElapsedSeconds();
      SYMFM6D_CHECK(std::isfinite(loss), "training stopped: the loss is ", loss, " at epoch ",
                    epoch, ", step ", state.step, " (seg ", terms.seg.item<double>(), ", kp ",
                    terms.kp.item<double>(), ", ctr ", terms.ctr.item<double>(),
                    "); the last good checkpoint is ", last_path);
      terms.total.backward();
      if (options.clip_grad_norm > 0)
        torch::nn::utils::clip_grad_norm_(UniqueParameters(*model), options.clip_grad_norm);
      const double backward_s = step_timer.ElapsedSeconds();
      optimizer.step();
      SYMFM6D_LOG_DEBUG(
          "step {}: forward {:.3f} s, loss {:.3f} s, backward {:.3f} s, optimiser "
          "{:.3f} s",
          state.step + 1, forward_s, loss_s - forward_s, backward_s - loss_s,
          step_timer.ElapsedSeconds() - backward_s);
      compute_s += step_timer.ElapsedSeconds();
      ++state.step;
      loss_sum += loss;
      ++loss_count;
      char postfix[96];
      std::snprintf(postfix, sizeof(postfix), "loss %.4f  %.2f samples/s", loss,
                    static_cast<double>(loss_count * options.batch_size) /
                        std::max(timer.ElapsedSeconds(), 1e-9));
      bar.Update(1, postfix);
      metrics << nlohmann::json{{"epoch", epoch},
                                {"step", state.step},
                                {"loss", loss},
                                {"seg", terms.seg.item<double>()},
                                {"kp", terms.kp.item<double>()},
                                {"ctr", terms.ctr.item<double>()}}
                     .dump()
              << "\n";
    }
    bar.Finish();
    metrics.flush();
    if (loss_count > 0) {
      SYMFM6D_LOG_INFO(
          "epoch {}: {} steps, {:.2f} s per step computing, {:.2f} s per step "
          "waiting for data",
          epoch + 1, loss_count, compute_s / static_cast<double>(loss_count),
          data_s / static_cast<double>(loss_count));
    }
    const bool epoch_done = state.data_position + options.batch_size > per_epoch;
    summary.train_loss = loss_count > 0 ? loss_sum / static_cast<double>(loss_count) : 0.0;
    if (epoch_done) {
      if (validate) {
        model->eval();
        std::tie(summary.validation_loss, summary.validation_metric) = validate(model);
        model->train();
        if (options.schedule == TrainerOptions::Schedule::kPlateau) {
          SetLearningRate(optimizer, plateau.Update(summary.validation_loss));
        }
        metrics << nlohmann::json{{"epoch", epoch},
                                  {"validation_loss", summary.validation_loss},
                                  {"validation_metric", summary.validation_metric}}
                       .dump()
                << "\n";
        metrics.flush();
      }
      state.epoch = epoch + 1;
      state.data_position = 0;
    }
    state.schedule = plateau.ToJson();
    CaptureRngState(&state);
    const bool best = validate && epoch_done && summary.validation_metric > state.best_metric;
    if (best) state.best_metric = summary.validation_metric;
    SaveCheckpoint(last_path, *model, &optimizer, state);
    if (best) SaveCheckpoint(best_path, *model, &optimizer, state);
    summaries.push_back(summary);
    SYMFM6D_LOG_INFO(
        "epoch {}: train loss {:.4f}, validation loss {:.4f}, metric {:.2f}, {} skipped", epoch + 1,
        summary.train_loss, summary.validation_loss, summary.validation_metric, summary.skipped);
    if (!epoch_done) break;  // max_steps reached mid-epoch.
  }
  return summaries;
}

}  // namespace symfm6d::engine
