#include "symfm6d/data/loader.h"

#include "symfm6d/core/check.h"
#include "symfm6d/core/random.h"

#include <algorithm>
#include <numeric>
#include <random>

namespace symfm6d::data {

TorchMultiViewDataset::TorchMultiViewDataset(std::shared_ptr<const MultiViewDataset> dataset,
                                             int64_t epoch,
                                             std::vector<int64_t> order)
    : dataset_(std::move(dataset)), epoch_(epoch), order_(std::move(order)) {
  SYMFM6D_CHECK(dataset_ != nullptr, "TorchMultiViewDataset: no dataset");
}

Example TorchMultiViewDataset::get(size_t i) {
  SYMFM6D_CHECK(i < order_.size(), "TorchMultiViewDataset: position ", i, " of ", order_.size());
  return LoadExample(*dataset_, epoch_, order_[i]);
}

Example LoadExample(const MultiViewDataset& dataset, int64_t epoch, int64_t index) {
  Example example;
  example.index = index;
  try {
    std::optional<LoadedSample> sample = dataset.Get(epoch, index);
    if (!sample.has_value()) {
      example.error = "sample " + std::to_string(index) +
                      ": a view has fewer valid depth pixels than data.min_points";
      return example;
    }
    auto shared = std::make_shared<const LoadedSample>(std::move(*sample));
    example.batch = ToBatch(shared->sample, dataset.options().contract);
    example.sample = std::move(shared);
  } catch (const std::exception& e) {
    // core::Error from the readers; OpenCV's exceptions from a damaged image as well.
    example.error = e.what();
  }
  return example;
}

std::vector<int64_t> EpochOrder(int64_t n, int64_t epoch, uint64_t seed, bool shuffle) {
  std::vector<int64_t> order(static_cast<size_t>(std::max<int64_t>(n, 0)));
  std::iota(order.begin(), order.end(), 0);
  if (shuffle) {
    std::mt19937_64 rng(core::DeriveSeed(core::DeriveSeed(seed, 0x5eed), epoch));
    std::shuffle(order.begin(), order.end(), rng);
  }
  return order;
}

std::optional<Batch> CollateExamples(const std::vector<Example>& examples) {
  std::vector<Batch> parts;
  for (const Example& e : examples) {
    if (e.ok()) parts.push_back(*e.batch);
  }
  if (parts.empty()) return std::nullopt;
  if (parts.size() == 1) return parts[0];
  return Collate(parts);
}

void LoaderOptions::Check() const {
  SYMFM6D_CHECK(workers >= 0, "data.workers must be >= 0, got ", workers);
  SYMFM6D_CHECK(prefetch >= 1, "loader prefetch must be >= 1, got ", prefetch);
}

using Loader = torch::data::StatelessDataLoader<TorchMultiViewDataset,
                                                torch::data::samplers::SequentialSampler>;

struct EpochLoader::Impl {
  std::unique_ptr<Loader> loader;
  std::optional<torch::data::Iterator<std::vector<Example>>> it;
};

EpochLoader::EpochLoader(std::shared_ptr<const MultiViewDataset> dataset,
                         int64_t epoch,
                         int64_t begin,
                         const LoaderOptions& options)
    : impl_(std::make_unique<Impl>()), epoch_(epoch), position_(begin) {
  options.Check();
  SYMFM6D_CHECK(dataset != nullptr, "EpochLoader: no dataset");
  std::vector<int64_t> order = EpochOrder(dataset->size(), epoch, options.seed, options.shuffle);
  SYMFM6D_CHECK(begin >= 0 && begin <= static_cast<int64_t>(order.size()), "EpochLoader: start ",
                begin, " outside the epoch of ", order.size(), " samples");
  order.erase(order.begin(), order.begin() + begin);
  Start(std::move(dataset), std::move(order), options);
}

EpochLoader::EpochLoader(std::shared_ptr<const MultiViewDataset> dataset,
                         int64_t epoch,
                         std::vector<int64_t> indices,
                         const LoaderOptions& options)
    : impl_(std::make_unique<Impl>()), epoch_(epoch), position_(0) {
  options.Check();
  SYMFM6D_CHECK(dataset != nullptr, "EpochLoader: no dataset");
  for (const int64_t i : indices) {
    SYMFM6D_CHECK(i >= 0 && i < dataset->size(), "EpochLoader: index ", i, " outside the ",
                  dataset->size(), " samples");
  }
  Start(std::move(dataset), std::move(indices), options);
}

void EpochLoader::Start(std::shared_ptr<const MultiViewDataset> dataset,
                        std::vector<int64_t> order,
                        const LoaderOptions& options) {
  const size_t n = order.size();
  TorchMultiViewDataset torch_dataset(std::move(dataset), epoch_, std::move(order));
  impl_->loader = torch::data::make_data_loader(
      std::move(torch_dataset), torch::data::samplers::SequentialSampler(n),
      torch::data::DataLoaderOptions()
          .batch_size(1)
          .workers(static_cast<size_t>(options.workers))
          // Without workers no job may be queued: LibTorch 1.13's reset() queues max_jobs
          // requests that only workers consume, and the main thread would skip them.
          .max_jobs(static_cast<size_t>(options.workers * options.prefetch))
          .enforce_ordering(true));
  impl_->it = impl_->loader->begin();
}

EpochLoader::~EpochLoader() = default;

std::optional<Example> EpochLoader::Next() {
  if (*impl_->it == impl_->loader->end()) return std::nullopt;
  std::vector<Example> batch = std::move(**impl_->it);
  ++*impl_->it;
  ++position_;
  SYMFM6D_CHECK(batch.size() == 1, "EpochLoader: expected one example per request");
  return std::move(batch[0]);
}

}  // namespace symfm6d::data
