#include "symfm6d/engine/trainer.h"

#include "symfm6d/core/check.h"
#include "symfm6d/core/logging.h"
#include "symfm6d/core/progress.h"
#include "symfm6d/core/timer.h"
#include "symfm6d/distributed/gradient_sync.h"
#include "symfm6d/engine/lr_schedule.h"
#include "symfm6d/models/sync_batch_norm.h"
#include "symfm6d/tensor/autocast.h"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>

namespace symfm6d::engine {

void TrainerOptions::Check() const {
  SYMFM6D_CHECK(epochs >= 1, "train.epochs must be >= 1, got ", epochs);
  SYMFM6D_CHECK(batch_size >= 1, "train.batch_size must be >= 1, got ", batch_size);
  SYMFM6D_CHECK(lr > 0, "train.lr must be > 0, got ", lr);
  SYMFM6D_CHECK(schedule != Schedule::kCyclic || cyclic_max_lr >= lr,
                "train.cyclic_max_lr must be >= train.lr");
  SYMFM6D_CHECK(clip_grad_norm >= 0, "train.clip_grad_norm must be >= 0");
  SYMFM6D_CHECK(warmup_steps >= 0, "train.warmup_steps must be >= 0, got ", warmup_steps);
  SYMFM6D_CHECK(min_lr >= 0 && min_lr <= lr, "train.min_lr must be in [0, train.lr], got ", min_lr);
  SYMFM6D_CHECK(precise_bn_samples >= 0, "train.precise_bn_samples must be >= 0, got ",
                precise_bn_samples);
  SYMFM6D_CHECK(!run_dir.empty(), "train.run_dir must be set");
  SYMFM6D_CHECK(bucket_mb > 0, "train.bucket_mb must be > 0, got ", bucket_mb);
  SYMFM6D_CHECK(momentum >= 0 && momentum < 1, "train.momentum must be in [0, 1), got ", momentum);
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

namespace {

// Gradient L2 norms of the three heads and of everything else (the two-stream encoder-decoder
// and the fusion blocks), before clipping: metrics.jsonl's grad_* fields. Parameter names are
// the reference's (models/network.cc): rgbd_seg_layer, kp_ofst_layer, ctr_ofst_layer.
std::map<std::string, double> GradientNorms(const torch::nn::Module& module) {
  std::map<std::string, double> squares = {
      {"grad_seg_head", 0}, {"grad_kp_head", 0}, {"grad_ctr_head", 0}, {"grad_trunk", 0}};
  std::set<const void*> seen;
  for (const auto& item : module.named_parameters()) {
    const torch::Tensor& grad = item.value().grad();
    if (!grad.defined() || !seen.insert(item.value().unsafeGetTensorImpl()).second) continue;
    const std::string& name = item.key();
    const char* group = name.rfind("rgbd_seg_layer", 0) == 0   ? "grad_seg_head"
                        : name.rfind("kp_ofst_layer", 0) == 0  ? "grad_kp_head"
                        : name.rfind("ctr_ofst_layer", 0) == 0 ? "grad_ctr_head"
                                                               : "grad_trunk";
    const double norm = grad.norm().item<double>();
    squares[group] += norm * norm;
  }
  for (auto& [group, value] : squares) value = std::sqrt(value);
  return squares;
}

// The optimiser's state as bytes (broadcast from rank 0 on resume) and back.
std::string OptimizerBytes(torch::optim::Optimizer& optimizer) {
  torch::serialize::OutputArchive archive;
  optimizer.save(archive);
  std::ostringstream out;
  archive.save_to(out);
  return out.str();
}

void LoadOptimizerBytes(torch::optim::Optimizer& optimizer, const std::string& bytes) {
  torch::serialize::InputArchive archive;
  archive.load_from(bytes.data(), bytes.size());
  optimizer.load(archive);
}

std::string StateJson(const TrainingState& s) {
  return nlohmann::json{{"epoch", s.epoch},
                        {"step", s.step},
                        {"data_position", s.data_position},
                        {"best_metric", s.best_metric},
                        {"schedule", s.schedule}}
      .dump();
}

void StateFromJson(const std::string& text, TrainingState* s) {
  const nlohmann::json j = nlohmann::json::parse(text);
  s->epoch = j["epoch"].get<int64_t>();
  s->step = j["step"].get<int64_t>();
  s->data_position = j["data_position"].get<int64_t>();
  s->best_metric = j["best_metric"].get<double>();
  s->schedule = j["schedule"].get<std::string>();
}

// Every batch norm of a module, 1-d and 2-d (the network's SyncBatchNorms derive from them).
template <typename Fn>
void ForEachBatchNorm(torch::nn::Module& module, Fn&& fn) {
  for (const std::shared_ptr<torch::nn::Module>& m : module.modules()) {
    if (auto* bn = dynamic_cast<torch::nn::BatchNorm1dImpl*>(m.get())) fn(*bn);
    if (auto* bn = dynamic_cast<torch::nn::BatchNorm2dImpl*>(m.get())) fn(*bn);
  }
}

}  // namespace

int64_t RecomputeBatchNormStatistics(models::PoseNet& model,
                                     BatchSource& source,
                                     int64_t epoch,
                                     int64_t samples) {
  SYMFM6D_CHECK(samples >= 1, "RecomputeBatchNormStatistics: samples must be >= 1, got ", samples);
  const torch::Device device = model->parameters().front().device();
  std::vector<c10::optional<double>> momenta;
  ForEachBatchNorm(*model, [&](auto& bn) {
    momenta.push_back(bn.options.momentum());
    bn.options.momentum(c10::nullopt);  // Cumulative average: factor 1 / batches seen.
    bn.reset_running_stats();
  });
  model->train();
  // The cumulative averages give the mean of the samples' means and of their variances. The
  // variance of all samples' values together also has the spread of the samples' means (law of
  // total variance), which matters where a sample has few values per channel (one view: 4 points
  // in RandLA-Net's last layer). Each sample's mean is recovered from the cumulative average.
  std::vector<torch::Tensor> previous_mean, sum_of_squared_means;
  ForEachBatchNorm(*model, [&](auto& bn) {
    previous_mean.push_back(bn.running_mean.clone());
    sum_of_squared_means.push_back(torch::zeros_like(bn.running_mean));
  });
  int64_t used = 0;
  {
    torch::NoGradGuard no_grad;
    const int64_t n = std::min<int64_t>(samples, source.size());
    for (int64_t i = 0; i < n; ++i) {
      std::optional<data::Batch> batch = source.Get(epoch, i);
      if (!batch.has_value()) continue;
      model->forward(data::ToDevice(*batch, device).input);
      ++used;
      size_t j = 0;
      ForEachBatchNorm(*model, [&](auto& bn) {
        const double k = static_cast<double>(bn.num_batches_tracked.template item<int64_t>());
        if (k >= 1) {
          const torch::Tensor mean = bn.running_mean * k - previous_mean[j] * (k - 1);
          sum_of_squared_means[j] += mean * mean;
          previous_mean[j] = bn.running_mean.clone();
        }
        ++j;
      });
    }
    size_t j = 0;
    ForEachBatchNorm(*model, [&](auto& bn) {
      const double k = static_cast<double>(bn.num_batches_tracked.template item<int64_t>());
      if (k >= 2) {
        const torch::Tensor spread =
            (sum_of_squared_means[j] / k - bn.running_mean * bn.running_mean).clamp_min(0);
        bn.running_var.add_(spread);
      }
      ++j;
    });
  }
  size_t next = 0;
  ForEachBatchNorm(*model, [&](auto& bn) { bn.options.momentum(momenta[next++]); });
  return used;
}

std::vector<EpochSummary> Train(models::PoseNet& model,
                                BatchSource& source,
                                const TrainerOptions& options,
                                const ValidateFn& validate,
                                TrainReport* report) {
  options.Check();
  namespace fs = std::filesystem;
  distributed::ProcessGroup* const group = options.group.get();
  const int world = group != nullptr ? group->world_size() : 1;
  const int rank = group != nullptr ? group->rank() : 0;
  const bool lead = rank == 0;
  const torch::Device device = model->parameters().front().device();
  if (options.amp) {
    SYMFM6D_CHECK(device.is_cuda(),
                  "train.amp (bfloat16 autocast) needs the model on a CUDA device (--device cuda)");
  }
  if (lead) fs::create_directories(options.run_dir);
  const std::string last_path = options.run_dir + "/last.pt",
                    best_path = options.run_dir + "/best.pt";
  std::unique_ptr<torch::optim::Optimizer> optimizer_holder;
  if (options.optimizer == TrainerOptions::Optimizer::kSgd) {
    optimizer_holder = std::make_unique<torch::optim::SGD>(
        UniqueParameters(*model), torch::optim::SGDOptions(options.lr).momentum(options.momentum));
  } else {
    optimizer_holder = std::make_unique<torch::optim::Adam>(UniqueParameters(*model),
                                                            torch::optim::AdamOptions(options.lr));
  }
  torch::optim::Optimizer& optimizer = *optimizer_holder;
  ReduceOnPlateau::Options plateau_options;
  plateau_options.initial_lr = options.lr;
  plateau_options.factor = options.plateau_factor;
  plateau_options.patience = options.plateau_patience;
  ReduceOnPlateau plateau(plateau_options);
  CyclicLr cyclic{options.lr, options.cyclic_max_lr, options.cyclic_step_size,
                  options.cyclic_step_size};

  TrainingState state;
  state.architecture = options.architecture;
  if (options.resume && lead) {
    bool ok = false;
    try {
      SYMFM6D_CHECK(fs::exists(last_path), last_path, ": no checkpoint to resume from");
      LoadCheckpoint(last_path, *model, &optimizer, &state, options.architecture);
      RestoreRngState(state);
      ok = true;
    } catch (...) {
      if (group != nullptr) group->AgreeOrThrow(false, "resuming");
      throw;
    }
    if (group != nullptr) group->AgreeOrThrow(ok, "resuming");
  } else if (options.resume) {
    group->AgreeOrThrow(true, "resuming (rank 0 reads the checkpoint)");
  }
  if (options.resume && lead && options.schedule == TrainerOptions::Schedule::kPlateau &&
      !state.schedule.empty()) {
    plateau.FromJson(state.schedule);
  }

  // Data parallelism: one model on every rank (rank 0's), a second group for the gradients.
  std::shared_ptr<distributed::ProcessGroup> gradient_group;
  std::unique_ptr<distributed::GradientSync> sync;
  int64_t sync_bn_layers = 0;
  models::StatsReducer bn_reducer;  // Synchronised batch norm over several processes.
  // However Train() ends, the model's batch norms are LibTorch's again afterwards.
  struct SyncBnOff {
    torch::nn::Module& module;
    ~SyncBnOff() { models::EnableSyncBatchNorm(module, nullptr); }
  } sync_bn_off{*model};
  if (group != nullptr && world > 1) {
    std::vector<torch::Tensor> everything = model->parameters();
    for (const torch::Tensor& b : model->buffers()) everything.push_back(b);
    group->BroadcastAll(everything, 0);
    if (options.resume) {
      std::string bytes = lead ? OptimizerBytes(optimizer) : std::string();
      group->BroadcastString(&bytes, 0);
      if (!lead) LoadOptimizerBytes(optimizer, bytes);
      std::string text = lead ? StateJson(state) : std::string();
      group->BroadcastString(&text, 0);
      if (!lead) {
        StateFromJson(text, &state);
        if (options.schedule == TrainerOptions::Schedule::kPlateau && !state.schedule.empty())
          plateau.FromJson(state.schedule);
      }
    }
    gradient_group = group->NewGroup("gradients");
    distributed::GradientSyncOptions sync_options;
    sync_options.bucket_mb = options.bucket_mb;
    sync = std::make_unique<distributed::GradientSync>(UniqueParameters(*model), gradient_group,
                                                       sync_options);
    if (options.sync_bn) {
      std::shared_ptr<distributed::ProcessGroup> bn_group = options.group;
      bn_reducer = [bn_group](torch::Tensor& t) { bn_group->AllReduce(t); };
      sync_bn_layers = models::EnableSyncBatchNorm(*model, bn_reducer);
    }
    SYMFM6D_LOG_INFO(
        "data-parallel training on {} processes ({}): {} gradient bucket(s) of {:.1f} MiB in "
        "all, batch {} per process = {} per step, {}",
        world, group->backend(), sync->num_buckets(),
        static_cast<double>(sync->num_bytes()) / (1024.0 * 1024.0), options.batch_size,
        options.batch_size * world,
        sync_bn_layers > 0 ? std::to_string(sync_bn_layers) + " synchronised batch norms"
                           : std::string("batch norm per process (train.sync_bn: false)"));
  }
  if (options.sync_bn && world == 1) {
    // One process: the statistics of its whole batch, with the same arithmetic as several
    // processes (models::SyncBatchNormForward, the reduction over a group of one). LibTorch's
    // own kernel computes x·(γ/σ) + (β − μγ/σ), which cancels catastrophically in channels
    // whose mean is large against their spread, and the network amplifies that rounding (by
    // 1/σ in the backward pass): its gradients differ from the centred formula's by up to 15 %
    // after one step (measured 2026-12-17 on a tiny network; the parity test is not committed
    // yet, see the README's distributed section), so runs on 1 and N processes could not agree
    // if they used different kernels.
    sync_bn_layers = models::EnableSyncBatchNorm(*model, [](torch::Tensor&) {});
    SYMFM6D_LOG_INFO(
        "train.sync_bn: {} batch norms compute their statistics as synchronised "
        "batch norm does (one process)",
        sync_bn_layers);
  }
  if (options.resume) {
    SYMFM6D_LOG_INFO("resumed {} at epoch {}, step {}, sample {}", last_path, state.epoch,
                     state.step, state.data_position);
  }
  const int64_t per_epoch = source.size();
  const int64_t global_batch = static_cast<int64_t>(options.batch_size) * world;
  SYMFM6D_CHECK(per_epoch >= global_batch, "the training set has ", per_epoch,
                " samples, fewer than train.batch_size = ", options.batch_size,
                world > 1 ? " times " + std::to_string(world) + " processes" : std::string());
  const int64_t batches_per_epoch = per_epoch / global_batch;
  WarmupCosineLr cosine;
  cosine.peak_lr = options.lr;
  cosine.min_lr = options.min_lr;
  cosine.warmup_steps = options.warmup_steps;
  cosine.total_steps = batches_per_epoch * options.epochs;
  if (options.max_steps >= 0) cosine.total_steps = std::min(cosine.total_steps, options.max_steps);
  cosine.total_steps = std::max<int64_t>(cosine.total_steps, 1);
  std::ofstream metrics;
  if (lead) metrics.open(options.run_dir + "/metrics.jsonl", std::ios::app);

  TrainReport local_report;
  local_report.world_size = world;
  double wait_s_sum = 0;
  std::vector<EpochSummary> summaries;
  for (int64_t epoch = state.epoch; epoch < options.epochs; ++epoch) {
    model->train();
    core::ProgressOptions progress;
    progress.enabled = options.progress && lead;
    core::ProgressBar bar(
        batches_per_epoch,
        "epoch " + std::to_string(epoch + 1) + "/" + std::to_string(options.epochs), "batch",
        progress);
    bar.Update(state.data_position / global_batch);
    if (world > 1) {
      // This rank's shard of the epoch, in the order it asks for it.
      std::vector<int64_t> mine;
      for (int64_t p = state.data_position; p + global_batch <= per_epoch; p += global_batch) {
        for (int64_t i = 0; i < options.batch_size; ++i)
          mine.push_back(p + rank * options.batch_size + i);
      }
      source.Plan(epoch, mine);
    }
    EpochSummary summary;
    summary.epoch = epoch;
    double loss_sum = 0;
    int64_t loss_count = 0;
    core::Timer timer;
    double data_s = 0, compute_s = 0;
    for (int64_t position = state.data_position; position + global_batch <= per_epoch;
         position += global_batch) {
      if (options.max_steps >= 0 && state.step >= options.max_steps) break;
      core::Timer step_timer;
      std::vector<data::Batch> parts;
      const int64_t first = position + rank * options.batch_size;
      for (int64_t i = first; i < first + options.batch_size; ++i) {
        std::optional<data::Batch> batch = source.Get(epoch, i);
        if (!batch.has_value()) {
          ++summary.skipped;
          SYMFM6D_LOG_WARNING("skipped training sample {} of epoch {} ({} skipped so far)", i,
                              epoch, summary.skipped);
          continue;
        }
        parts.push_back(std::move(*batch));
      }
      state.data_position = position + global_batch;
      if (world > 1) {
        // Every rank runs the step or none does (the collectives must match).
        torch::Tensor empty = torch::full({1}, parts.empty() ? 1.0f : 0.0f,
                                          torch::TensorOptions().device(group->device()));
        group->AllReduce(empty);
        if (empty.cpu().item<float>() > 0) {
          SYMFM6D_LOG_WARNING(
              "step at sample {} of epoch {} skipped: a process has no usable "
              "sample",
              position, epoch);
          continue;
        }
      } else if (parts.empty()) {
        continue;
      }
      // On CUDA: pinned host memory and asynchronous copies (data::ToDevice); on the CPU the
      // tensors stay where they are.
      const data::Batch batch =
          data::ToDevice(parts.size() == 1 ? parts[0] : data::Collate(parts), device);
      data_s += step_timer.ElapsedSeconds();
      const double data_end = step_timer.ElapsedSeconds();
      if (options.schedule == TrainerOptions::Schedule::kCyclic)
        SetLearningRate(optimizer, cyclic.At(state.step));
      if (options.schedule == TrainerOptions::Schedule::kCosine)
        SetLearningRate(optimizer, cosine.At(state.step));
      optimizer.zero_grad();
      models::ModelOutput output;
      {
        tensor::CudaAutocast autocast(options.amp);
        output = model->forward(batch.input);
      }
      if (options.amp) {
        output.seg_logits = output.seg_logits.to(torch::kFloat);
        output.kp_offsets = output.kp_offsets.to(torch::kFloat);
        output.ctr_offsets = output.ctr_offsets.to(torch::kFloat);
      }
      const double forward_s = step_timer.ElapsedSeconds() - data_end;
      const losses::LossTerms terms = losses::ComputeLoss(output, batch.targets, options.loss);
      double loss = 0, seg = 0, kp = 0, ctr = 0;
      distributed::Work terms_work;
      torch::Tensor global_terms;
      if (world == 1) {
        loss = terms.total.item<double>();
        seg = terms.seg.item<double>();
        kp = terms.kp.item<double>();
        ctr = terms.ctr.item<double>();
        SYMFM6D_CHECK(std::isfinite(loss), "training stopped: the loss is ", loss, " at epoch ",
                      epoch, ", step ", state.step, " (seg ", seg, ", kp ", kp, ", ctr ", ctr,
                      "); the last good checkpoint is ", last_path);
      } else {
        global_terms = torch::stack({terms.seg.detach(), terms.kp.detach(), terms.ctr.detach()})
                           .to(torch::kDouble)
                           .contiguous();
        terms_work = group->AllReduceAsync(global_terms, "the all-reduce of the loss");
      }
      const double loss_s = step_timer.ElapsedSeconds() - data_end;
      if (sync) sync->Prepare();
      (world > 1 ? losses::ShardLoss(terms, options.loss, world) : terms.total).backward();
      if (sync) {
        sync->Finish();
        wait_s_sum += sync->last_wait_s();
        terms_work.Wait();
        const torch::Tensor t = global_terms.cpu();
        // The loss of the global batch: the focal term is a mean, the offset terms are sums.
        seg = t[0].item<double>() / world;
        kp = t[1].item<double>();
        ctr = t[2].item<double>();
        loss = options.loss.seg_weight * seg + options.loss.kp_weight * kp +
               options.loss.ctr_weight * ctr;
        SYMFM6D_CHECK(std::isfinite(loss), "training stopped: the loss is ", loss, " at epoch ",
                      epoch, ", step ", state.step, " (seg ", seg, ", kp ", kp, ", ctr ", ctr,
                      "; over all ", world, " processes); the last good checkpoint is ", last_path);
      }
      const std::map<std::string, double> grad_norms =
          lead ? GradientNorms(*model) : std::map<std::string, double>();
      if (options.clip_grad_norm > 0)
        torch::nn::utils::clip_grad_norm_(UniqueParameters(*model), options.clip_grad_norm);
      const double backward_s = step_timer.ElapsedSeconds() - data_end;
      optimizer.step();
      SYMFM6D_LOG_DEBUG(
          "step {}: forward {:.3f} s, loss {:.3f} s, backward {:.3f} s{}, optimiser "
          "{:.3f} s",
          state.step + 1, forward_s, loss_s - forward_s, backward_s - loss_s,
          sync ? fmt::format(" (all-reduce wait {:.3f} s, {} of {} buckets sent during it)",
                             sync->last_wait_s(), sync->last_overlapped(), sync->num_buckets())
               : std::string(),
          step_timer.ElapsedSeconds() - data_end - backward_s);
      compute_s += step_timer.ElapsedSeconds() - data_end;
      local_report.step_seconds += step_timer.ElapsedSeconds();
      ++local_report.steps;
      ++state.step;
      loss_sum += loss;
      ++loss_count;
      char postfix[96];
      std::snprintf(
          postfix, sizeof(postfix), "loss %.4f  %.2f samples/s", loss,
          static_cast<double>(loss_count * global_batch) / std::max(timer.ElapsedSeconds(), 1e-9));
      bar.Update(1, postfix);
      if (lead) {
        nlohmann::json row = {{"epoch", epoch},
                              {"step", state.step},
                              {"loss", loss},
                              {"seg", seg},
                              {"kp", kp},
                              {"ctr", ctr},
                              {"lr", optimizer.param_groups()[0].options().get_lr()}};
        for (const auto& [group, norm] : grad_norms) row[group] = norm;
        metrics << row.dump() << "\n";
      }
    }
    bar.Finish();
    if (lead) metrics.flush();
    if (loss_count > 0) {
      SYMFM6D_LOG_INFO(
          "epoch {}: {} steps, {:.2f} s per step computing, {:.2f} s per step "
          "waiting for data",
          epoch + 1, loss_count, compute_s / static_cast<double>(loss_count),
          data_s / static_cast<double>(loss_count));
    }
    const bool epoch_done = state.data_position + global_batch > per_epoch;
    // Stopped by max_steps mid-epoch: the last checkpoint is the run's final model, so it gets
    // precise statistics as well.
    const bool run_done = options.max_steps >= 0 && state.step >= options.max_steps;
    summary.train_loss = loss_count > 0 ? loss_sum / static_cast<double>(loss_count) : 0.0;
    if ((epoch_done || run_done) && options.precise_bn_samples > 0) {
      // Rank 0's statistics for every rank, so that the replicas stay identical.
      if (lead) {
        core::Timer bn_timer;
        // Rank 0 alone runs these forward passes: no collective inside the batch norms, but
        // the same arithmetic as one process with train.sync_bn (a reduction over itself).
        if (bn_reducer) models::EnableSyncBatchNorm(*model, [](torch::Tensor&) {});
        const int64_t used =
            RecomputeBatchNormStatistics(model, source, epoch, options.precise_bn_samples);
        if (bn_reducer) models::EnableSyncBatchNorm(*model, bn_reducer);
        SYMFM6D_LOG_INFO("precise BN: batch-norm statistics of {} training samples ({:.1f} s)",
                         used, bn_timer.ElapsedSeconds());
      }
      if (world > 1) {
        std::vector<torch::Tensor> buffers = model->buffers();
        group->BroadcastAll(buffers, 0);
      }
    }
    if (epoch_done) {
      if (validate) {
        if (lead) {
          model->eval();
          std::tie(summary.validation_loss, summary.validation_metric) = validate(model);
          model->train();
        }
        if (world > 1) {
          // The others wait here for rank 0's validation, then apply the same schedule.
          torch::Tensor result =
              torch::tensor({summary.validation_loss, summary.validation_metric},
                            torch::TensorOptions().dtype(torch::kDouble).device(group->device()));
          group->Broadcast(result, 0);
          const torch::Tensor r = result.cpu();
          summary.validation_loss = r[0].item<double>();
          summary.validation_metric = r[1].item<double>();
        }
        if (options.schedule == TrainerOptions::Schedule::kPlateau) {
          SetLearningRate(optimizer, plateau.Update(summary.validation_loss));
        }
        if (lead) {
          metrics << nlohmann::json{{"epoch", epoch},
                                    {"validation_loss", summary.validation_loss},
                                    {"validation_metric", summary.validation_metric}}
                         .dump()
                  << "\n";
          metrics.flush();
        }
      }
      state.epoch = epoch + 1;
      state.data_position = 0;
    }
    state.schedule = plateau.ToJson();
    const bool best = validate && epoch_done && summary.validation_metric > state.best_metric;
    if (best) state.best_metric = summary.validation_metric;
    if (lead) {
      CaptureRngState(&state);
      SaveCheckpoint(last_path, *model, &optimizer, state);
      if (best) SaveCheckpoint(best_path, *model, &optimizer, state);
    }
    summaries.push_back(summary);
    SYMFM6D_LOG_INFO(
        "epoch {}: train loss {:.4f}, validation loss {:.4f}, metric {:.2f}, {} skipped", epoch + 1,
        summary.train_loss, summary.validation_loss, summary.validation_metric, summary.skipped);
    if (!epoch_done) break;  // max_steps reached mid-epoch.
  }

  local_report.samples_per_s =
      local_report.step_seconds > 0
          ? static_cast<double>(local_report.steps * global_batch) / local_report.step_seconds
          : 0.0;
  if (sync) {
    local_report.buckets = sync->num_buckets();
    local_report.gradient_mib = static_cast<double>(sync->num_bytes()) / (1024.0 * 1024.0);
    local_report.allreduce_wait_ms =
        local_report.steps > 0 ? 1000.0 * wait_s_sum / static_cast<double>(local_report.steps)
                               : 0.0;
    local_report.allreduce_ms = 1000.0 * sync->MeasureAllReduce(5);
    std::vector<torch::Tensor> everything = UniqueParameters(*model);
    for (const torch::Tensor& b : model->buffers()) everything.push_back(b);
    local_report.replica_max_abs_diff = distributed::ReplicaDifference(*group, everything);
    SYMFM6D_LOG_INFO(
        "data-parallel: {:.2f} samples/s over {} processes; all-reduce of {:.1f} MiB of "
        "gradients {:.1f} ms, {:.1f} ms per step not hidden by the backward pass; parameters "
        "and buffers {} on every rank (max |difference| {:.3g})",
        local_report.samples_per_s, world, local_report.gradient_mib, local_report.allreduce_ms,
        local_report.allreduce_wait_ms,
        local_report.replica_max_abs_diff == 0 ? "identical" : "NOT identical",
        local_report.replica_max_abs_diff);
    group->Barrier();
  }
  local_report.sync_bn_layers = sync_bn_layers;
  if (report != nullptr) *report = local_report;
  return summaries;
}

}  // namespace symfm6d::engine
