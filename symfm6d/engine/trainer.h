// The training loop: Adam, the references' schedules, gradient clipping, checkpoints (`last` every
// epoch, `best` on the validation metric), metrics as JSON lines, a progress bar, a stop on a
// non-finite loss, and exact resumption.
#pragma once

#include "symfm6d/data/tensors.h"
#include "symfm6d/distributed/process_group.h"
#include "symfm6d/engine/checkpoint.h"
#include "symfm6d/losses/losses.h"
#include "symfm6d/models/network.h"

#include <torch/torch.h>

#include <functional>
#include <memory>
#include <optional>
#include <string>

namespace symfm6d::engine {

/// Where training batches come from. Get() may return nullopt for a sample that cannot be used
/// (for example too few valid points): the trainer skips it with a warning and counts it.
class BatchSource {
 public:
  virtual ~BatchSource() = default;
  /// Number of samples per epoch.
  virtual int64_t size() const = 0;
  /// Sample `index` of epoch `epoch`; implementations derive their randomness from both, so a
  /// resumed run sees the same data.
  virtual std::optional<data::Batch> Get(int64_t epoch, int64_t index) = 0;
  /// The positions this process will request in `epoch`, in order (in data-parallel training
  /// its shard of the epoch); sources that prefetch use it. The default ignores it.
  virtual void Plan(int64_t epoch, const std::vector<int64_t>& positions) {
    (void)epoch;
    (void)positions;
  }
};

struct TrainerOptions {
  int epochs = 1;
  int batch_size = 1;
  double lr = 1e-4;
  /// Adam (the references') or SGD with momentum. SGD's update is linear in the gradient, so
  /// runs whose gradients agree to rounding stay as close (Adam's first steps are about
  /// lr·sign(g) and turn rounding in near-zero gradients into differences of 2·lr).
  enum class Optimizer { kAdam, kSgd } optimizer = Optimizer::kAdam;
  double momentum = 0.9;  ///< kSgd.
  enum class Schedule { kConstant, kCyclic, kPlateau, kCosine } schedule = Schedule::kConstant;
  double cyclic_max_lr = 1e-3;      ///< kCyclic: triangular between lr and this.
  int64_t warmup_steps = 0;         ///< kCosine: linear warm-up iterations up to lr.
  double min_lr = 0.0;              ///< kCosine: the rate of the run's last step.
  int64_t cyclic_step_size = 1000;  ///< kCyclic: iterations up (and down).
  double plateau_factor = 0.5;      ///< kPlateau: on the validation loss.
  int plateau_patience = 3;
  double clip_grad_norm = 0;  ///< > 0: clip the global gradient norm.
  /// > 0: at the end of every epoch, before validation and checkpoints, the batch-norm running
  /// statistics are recomputed as plain averages over this many training samples (precise BN);
  /// 0: they are the layers' exponential averages (RandLA-Net's momentum 0.99 keeps about the
  /// last sample's).
  int precise_bn_samples = 0;
  losses::LossOptions loss;
  std::string run_dir;       ///< Checkpoints (last.pt, best.pt) and metrics.jsonl go here.
  std::string architecture;  ///< Written into checkpoints and checked on resume.
  bool resume = false;       ///< Continue from run_dir/last.pt.
  bool progress = true;
  int64_t max_steps = -1;  ///< Stop after this many optimiser steps (tests, smoke runs).
  /// Data-parallel training over `group`'s processes (null: this process alone). batch_size is
  /// per process; every optimiser step consumes batch_size × world size samples of the epoch's
  /// order, process r the r-th slice (the same global batch as one process with the product as
  /// batch size). Parameters and buffers come from rank 0; gradients are averaged by bucketed
  /// all-reduce during the backward pass; rank 0 alone validates, writes metrics, progress and
  /// checkpoints; resuming works with any number of processes.
  std::shared_ptr<distributed::ProcessGroup> group;
  bool sync_bn = false;     ///< Batch statistics over every process (see models::SyncBatchNorm).
  double bucket_mb = 25.0;  ///< Gradient bucket size of the all-reduce.
  bool amp = false;         ///< CUDA: the forward pass under bfloat16 autocast.
  void Check() const;
};

/// Precise BN: resets the running statistics of every batch norm of `model` and recomputes them,
/// in training mode without gradients, over the first `samples` usable samples of `epoch` of
/// `source`: the mean is the average of the samples' means, the variance the average of their
/// variances plus the variance of their means (the statistics of all samples' values together,
/// for samples of equal size). The momenta are restored afterwards.
/// Returns the number of samples used. Leaves the model in training mode.
int64_t RecomputeBatchNormStatistics(models::PoseNet& model,
                                     BatchSource& source,
                                     int64_t epoch,
                                     int64_t samples);

/// What a Train() call measured.
struct TrainReport {
  int world_size = 1;
  int64_t steps = 0;             ///< Optimiser steps in this call.
  double step_seconds = 0;       ///< Their wall time (data, compute, communication).
  double samples_per_s = 0;      ///< Global samples (all processes) per second of step time.
  double allreduce_wait_ms = 0;  ///< Per step: gradient communication the backward did not hide.
  double allreduce_ms = 0;  ///< One blocking all-reduce of every gradient bucket (median of 5).
  int64_t buckets = 0;
  double gradient_mib = 0;
  int64_t sync_bn_layers = 0;
  double replica_max_abs_diff = -1;  ///< After training: max |parameter − rank 0's| (0: equal).
};

struct EpochSummary {
  int64_t epoch = 0;
  double train_loss = 0;
  double validation_loss = 0;
  double validation_metric = 0;  ///< Higher is better (for example ADD-S AUC); decides best.pt.
  int64_t skipped = 0;
};

/// The parameters of `module` with shared tensors once (the network registers its `final` conv
/// under two names; an optimiser must not step it twice).
std::vector<torch::Tensor> UniqueParameters(const torch::nn::Module& module);

/// Called after every epoch with the model in eval mode; returns {validation loss, metric}. In
/// data-parallel training only rank 0 calls it (the others wait up to train.dist_timeout_s).
using ValidateFn = std::function<std::pair<double, double>(models::PoseNet&)>;

/// Trains `model` on `source`. Returns the summaries of the epochs run in this call. Throws when
/// the loss becomes NaN or infinite (the last checkpoint stays as it was), naming the step.
std::vector<EpochSummary> Train(models::PoseNet& model,
                                BatchSource& source,
                                const TrainerOptions& options,
                                const ValidateFn& validate = nullptr,
                                TrainReport* report = nullptr);

}  // namespace symfm6d::engine
