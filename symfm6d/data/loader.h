// The C++ DataLoader: a MultiViewDataset as a torch::data dataset, and in-order multi-worker
// iteration over one epoch (torch::data's StatelessDataLoader with worker threads). Samples are
// deterministic for a given seed whatever the number of workers: each sample's randomness comes
// from (seed, epoch, index) only, and the loader keeps the order.
#pragma once

#include "symfm6d/data/dataset.h"
#include "symfm6d/data/tensors.h"

#include <torch/torch.h>

#include <memory>
#include <optional>
#include <string>
#include <vector>

namespace symfm6d::data {

/// One loaded sample with named fields (not a tuple).
struct Example {
  int64_t index = -1;                          ///< Dataset index within the epoch.
  std::shared_ptr<const LoadedSample> sample;  ///< Null when the sample was unusable.
  std::optional<Batch> batch;                  ///< ToBatch(sample->sample, the dataset's contract).
  std::string error;  ///< Why the sample is unusable (a core::Error's message, or too few points).
  bool ok() const { return batch.has_value(); }
};

/// A torch::data dataset over positions of an epoch's order: get(i) loads sample order[i] of
/// `epoch`. Errors of the readers are caught into Example::error; copies share the dataset.
class TorchMultiViewDataset
    : public torch::data::datasets::Dataset<TorchMultiViewDataset, Example> {
 public:
  TorchMultiViewDataset(std::shared_ptr<const MultiViewDataset> dataset,
                        int64_t epoch,
                        std::vector<int64_t> order);
  Example get(size_t i) override;
  torch::optional<size_t> size() const override { return order_.size(); }

 private:
  std::shared_ptr<const MultiViewDataset> dataset_;
  int64_t epoch_ = 0;
  std::vector<int64_t> order_;
};

/// Loads one sample (what TorchMultiViewDataset::get does), catching reader errors.
Example LoadExample(const MultiViewDataset& dataset, int64_t epoch, int64_t index);

/// The order of an epoch: 0..n−1, shuffled with (seed, epoch) when `shuffle`.
std::vector<int64_t> EpochOrder(int64_t n, int64_t epoch, uint64_t seed, bool shuffle);

/// Collates examples into one batch, dropping unusable ones; nullopt when none is usable.
std::optional<Batch> CollateExamples(const std::vector<Example>& examples);

struct LoaderOptions {
  int workers = 2;   ///< Threads building samples (0: in the calling thread).
  int prefetch = 2;  ///< Samples in flight per worker.
  bool shuffle = true;
  uint64_t seed = 0;
  void Check() const;
};

/// In-order iteration over positions [begin, n) of epoch `epoch`.
class EpochLoader {
 public:
  EpochLoader(std::shared_ptr<const MultiViewDataset> dataset,
              int64_t epoch,
              int64_t begin,
              const LoaderOptions& options);
  /// In-order iteration over the dataset indices `indices` of epoch `epoch` (for example one
  /// process's shard of the epoch's order); position() counts the examples served.
  EpochLoader(std::shared_ptr<const MultiViewDataset> dataset,
              int64_t epoch,
              std::vector<int64_t> indices,
              const LoaderOptions& options);
  ~EpochLoader();
  EpochLoader(const EpochLoader&) = delete;
  EpochLoader& operator=(const EpochLoader&) = delete;
  /// The next example, nullopt at the end of the epoch.
  std::optional<Example> Next();
  int64_t epoch() const { return epoch_; }
  int64_t position() const { return position_; }  ///< Position of the next example.

 private:
  struct Impl;
  void Start(std::shared_ptr<const MultiViewDataset> dataset,
             std::vector<int64_t> indices,
             const LoaderOptions& options);
  std::unique_ptr<Impl> impl_;
  int64_t epoch_ = 0, position_ = 0;
};

}  // namespace symfm6d::data
