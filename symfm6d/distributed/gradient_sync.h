// Gradient averaging for data-parallel training, as DistributedDataParallel does it: parameters
// are grouped into buckets of about `bucket_mb` (in reverse order of registration, roughly the
// order in which the backward pass produces their gradients); a hook on every parameter copies
// its gradient into its bucket, and a full bucket is all-reduced asynchronously while the
// backward pass goes on. Buckets are launched strictly in order on every rank (so the ranks'
// collectives always match); Finish() launches what is left (a parameter without a gradient in
// this step contributes zeros), waits, and writes the average into every parameter's grad.
#pragma once

#include "symfm6d/distributed/process_group.h"

#include <torch/torch.h>

#include <memory>
#include <mutex>
#include <vector>

namespace symfm6d::distributed {

struct GradientSyncOptions {
  double bucket_mb = 25.0;  ///< torch DDP's default bucket_cap_mb.
  bool overlap = true;      ///< false: every bucket is reduced after the backward pass.
  void Check() const;
};

class GradientSync {
 public:
  /// `parameters`: each once (shared tensors deduplicated), all of one dtype and device.
  GradientSync(std::vector<torch::Tensor> parameters,
               std::shared_ptr<ProcessGroup> group,
               const GradientSyncOptions& options);
  ~GradientSync();
  GradientSync(const GradientSync&) = delete;
  GradientSync& operator=(const GradientSync&) = delete;

  /// Before every backward pass.
  void Prepare();
  /// After the backward pass: every parameter's grad is the average over the ranks.
  void Finish();

  int64_t num_buckets() const { return static_cast<int64_t>(buckets_.size()); }
  int64_t num_bytes() const;
  /// Seconds Finish() spent waiting for all-reduces in the last step (communication that the
  /// backward pass did not hide), and buckets launched during the backward pass.
  double last_wait_s() const { return last_wait_s_; }
  int64_t last_overlapped() const { return last_overlapped_; }
  /// Seconds for one blocking all-reduce of every bucket (the communication of one step without
  /// overlap), the median of `repeats`. Collective: every rank calls it.
  double MeasureAllReduce(int repeats);

 private:
  struct Slot {
    torch::Tensor parameter;
    int64_t bucket = 0, offset = 0;
    bool ready = false;
  };
  struct Bucket {
    torch::Tensor buffer;
    std::vector<size_t> slots;
    int64_t pending = 0;
    bool launched = false;
    Work work;
  };
  void OnGradient(size_t slot, const torch::Tensor& grad);
  void LaunchReady();
  void Launch(size_t bucket);

  std::shared_ptr<ProcessGroup> group_;
  GradientSyncOptions options_;
  std::vector<Slot> slots_;
  std::vector<Bucket> buckets_;
  std::vector<unsigned> hooks_;
  size_t next_launch_ = 0;
  bool in_step_ = false;
  int64_t launched_in_backward_ = 0;
  double last_wait_s_ = 0;
  int64_t last_overlapped_ = 0;
  std::mutex mutex_;
};

/// The largest |value − rank 0's value| over every rank and element of `tensors` (0 when the
/// replicas are identical). Collective.
double ReplicaDifference(ProcessGroup& group, const std::vector<torch::Tensor>& tensors);

}  // namespace symfm6d::distributed
