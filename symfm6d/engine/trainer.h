// The training loop: Adam, the references' schedules, gradient clipping, checkpoints (`last` every
// epoch, `best` on the validation metric), metrics as JSON lines, a progress bar, a stop on a
// non-finite loss, and exact resumption.
#pragma once

#include "symfm6d/data/tensors.h"
#include "symfm6d/engine/checkpoint.h"
#include "symfm6d/losses/losses.h"
#include "symfm6d/models/network.h"

#include <torch/torch.h>

#include <functional>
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
};

struct TrainerOptions {
  int epochs = 1;
  int batch_size = 1;
  double lr = 1e-4;
  enum class Schedule { kConstant, kCyclic, kPlateau } schedule = Schedule::kConstant;
  double cyclic_max_lr = 1e-3;      ///< kCyclic: triangular between lr and this.
  int64_t cyclic_step_size = 1000;  ///< kCyclic: iterations up (and down).
  double plateau_factor = 0.5;      ///< kPlateau: on the validation loss.
  int plateau_patience = 3;
  double clip_grad_norm = 0;  ///< > 0: clip the global gradient norm.
  losses::LossOptions loss;
  std::string run_dir;       ///< Checkpoints (last.pt, best.pt) and metrics.jsonl go here.
  std::string architecture;  ///< Written into checkpoints and checked on resume.
  bool resume = false;       ///< Continue from run_dir/last.pt.
  bool progress = true;
  int64_t max_steps = -1;  ///< Stop after this many optimiser steps (tests, smoke runs).
  void Check() const;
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

/// Called after every epoch with the model in eval mode; returns {validation loss, metric}.
using ValidateFn = std::function<std::pair<double, double>(models::PoseNet&)>;

/// Trains `model` on `source`. Returns the summaries of the epochs run in this call. Throws when
/// the loss becomes NaN or infinite (the last checkpoint stays as it was), naming the step.
std::vector<EpochSummary> Train(models::PoseNet& model,
                                BatchSource& source,
                                const TrainerOptions& options,
                                const ValidateFn& validate = nullptr);

}  // namespace symfm6d::engine
