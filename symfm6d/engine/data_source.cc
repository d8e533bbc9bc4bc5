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

std::optional<data::Batch> DatasetSource::Get(int64_t epoch, int64_t index) {
  if (!loader_ || loader_->epoch() != epoch || loader_->position() != index) {
    loader_.reset();  // Stop the old workers first.
    loader_ = std::make_unique<data::EpochLoader>(dataset_, epoch, index, options_);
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
