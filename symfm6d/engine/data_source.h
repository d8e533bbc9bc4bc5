// The trainer's BatchSource over a MultiViewDataset, fed by the multi-worker EpochLoader.
#pragma once

#include "symfm6d/data/loader.h"
#include "symfm6d/engine/trainer.h"

#include <memory>

namespace symfm6d::engine {

/// Serves sample `index` of epoch `epoch` in the epoch's shuffled order (data::EpochOrder), with
/// workers building the next samples ahead. Requests in order are served from the loader; a jump
/// (resume) restarts it at the requested position; after Plan() only the planned positions are
/// loaded (a process's shard in data-parallel training). Unusable samples return nullopt with their
/// reason logged as a warning, and are counted in skipped().
class DatasetSource : public BatchSource {
 public:
  DatasetSource(std::shared_ptr<const data::MultiViewDataset> dataset,
                const data::LoaderOptions& options);
  int64_t size() const override { return dataset_->size(); }
  std::optional<data::Batch> Get(int64_t epoch, int64_t index) override;
  /// Prefetches exactly `positions` of `epoch` (this process's shard) from the next Get on.
  void Plan(int64_t epoch, const std::vector<int64_t>& positions) override;
  int64_t skipped() const { return skipped_; }

 private:
  std::shared_ptr<const data::MultiViewDataset> dataset_;
  data::LoaderOptions options_;
  std::unique_ptr<data::EpochLoader> loader_;
  int64_t skipped_ = 0;
  // A plan: positions of epoch plan_epoch_ served in this order; next_ is the loader's next.
  int64_t plan_epoch_ = -1;
  std::vector<int64_t> plan_;
  size_t next_ = 0;
};

}  // namespace symfm6d::engine
