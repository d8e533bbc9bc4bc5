#include "symfm6d/engine/data_source.h"

#include "symfm6d/core/check.h"
#include "symfm6d/core/logging.h"

namespace symfm6d::engine {

DatasetSource::DatasetSource(std::shared_ptr<const data::MultiViewDataset> dataset,
                             const data::LoaderOptions& options)
    : dataset_(std::move(dataset)), options_(options) {
  SYMFM6D_CHECK(dataset_ != nullptr, "DatasetSource: no dataset");
  options_.Check();
}

void DatasetSource::Plan(int64_t epoch, const std::vector<int64_t>& positions) {
  plan_epoch_ = epoch;
  plan_ = positions;
  next_ = 0;
  loader_.reset();
  if (positions.empty()) return;
  const std::vector<int64_t> order =
      data::EpochOrder(dataset_->size(), epoch, options_.seed, options_.shuffle);
  std::vector<int64_t> indices;
  indices.reserve(positions.size());
  for (const int64_t p : positions) {
    SYMFM6D_CHECK(p >= 0 && p < dataset_->size(), "DatasetSource: planned position ", p,
                  " outside the epoch of ", dataset_->size(), " samples");
    indices.push_back(order[static_cast<size_t>(p)]);
  }
  loader_ = std::make_unique<data::EpochLoader>(dataset_, epoch, std::move(indices), options_);
}

std::optional<data::Batch> DatasetSource::Get(int64_t epoch, int64_t index) {
  const bool planned = epoch == plan_epoch_ && next_ < plan_.size() && plan_[next_] == index;
  if (planned) {
    ++next_;
  } else {
    // Off the plan: back to in-order loading from `index` (a planned loader's position counts
    // its own examples, not positions of the epoch).
    const bool was_planned = plan_epoch_ >= 0;
    plan_epoch_ = -1;
    if (was_planned || !loader_ || loader_->epoch() != epoch || loader_->position() != index) {
      loader_.reset();  // Stop the old workers first.
      loader_ = std::make_unique<data::EpochLoader>(dataset_, epoch, index, options_);
    }
  }
  std::optional<data::Example> example = loader_->Next();
  SYMFM6D_CHECK(example.has_value(), "DatasetSource: sample ", index, " of epoch ", epoch,
                " is past the end (", dataset_->size(), " samples)");
  if (!example->ok()) {
    ++skipped_;
    SYMFM6D_LOG_WARNING("skipping a training sample: {}", example->error);
    return std::nullopt;
  }
  return std::move(example->batch);
}

}  // namespace symfm6d::engine
