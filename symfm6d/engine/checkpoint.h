// Crash-safe checkpoints: model parameters and buffers, optimiser state, training position and
// RNG states in one file with a checksum, written atomically (temporary file, fsync, rename), so
// a killed job or a full disk never leaves a damaged checkpoint where a good one was.
#pragma once

#include <torch/torch.h>

#include <cstdint>
#include <string>

namespace symfm6d::engine {

/// Where training stands; everything `--resume` needs besides the weights.
struct TrainingState {
  int64_t epoch = 0;          ///< Completed epochs.
  int64_t step = 0;           ///< Completed optimiser steps.
  int64_t data_position = 0;  ///< Samples already consumed in the current epoch.
  double best_metric = -1e300;
  std::string architecture;  ///< Model name and options; a mismatch on load is an error.
  std::string schedule;      ///< The learning-rate schedule's state (JSON).
  std::string core_rng;      ///< symfm6d::core::GlobalRng() state.
  torch::Tensor torch_rng;   ///< Torch's CPU generator state.
};

/// Captures the RNG states into `state` / restores them from it.
void CaptureRngState(TrainingState* state);
void RestoreRngState(const TrainingState& state);

/// Writes model (every named parameter and buffer), optimiser (may be null) and state to `path`.
/// The file is complete and verified before it replaces an existing one; on any failure (for
/// example a full disk) the old file is untouched, the temporary file removed, and an error
/// naming the path is thrown.
void SaveCheckpoint(const std::string& path,
                    const torch::nn::Module& model,
                    const torch::optim::Optimizer* optimizer,
                    const TrainingState& state);

/// Reads a checkpoint written by SaveCheckpoint into `model` (and `optimizer`, `state` when not
/// null). Throws naming the file when it is missing, truncated or damaged (checksum), when its
/// architecture string differs from `expected_architecture` (unless that is empty), or when
/// tensors are missing or have other shapes (all of them listed).
void LoadCheckpoint(const std::string& path,
                    torch::nn::Module& model,
                    torch::optim::Optimizer* optimizer,
                    TrainingState* state,
                    const std::string& expected_architecture = "");

/// True when `path` holds a complete checkpoint whose checksum verifies.
bool IsValidCheckpoint(const std::string& path);

}  // namespace symfm6d::engine
