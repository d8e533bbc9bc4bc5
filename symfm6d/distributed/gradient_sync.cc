#include "symfm6d/distributed/gradient_sync.h"

#include "symfm6d/core/check.h"
#include "symfm6d/core/timer.h"

#include <algorithm>

namespace symfm6d::distributed {

void GradientSyncOptions::Check() const {
  SYMFM6D_CHECK(bucket_mb > 0, "train.bucket_mb must be > 0, got ", bucket_mb);
}

GradientSync::GradientSync(std::vector<torch::Tensor> parameters,
                           std::shared_ptr<ProcessGroup> group,
                           const GradientSyncOptions& options)
    : group_(std::move(group)), options_(options) {
  options_.Check();
  SYMFM6D_CHECK(group_ != nullptr, "GradientSync: no process group");
  std::vector<torch::Tensor> trainable;
  for (const torch::Tensor& p : parameters) {
    if (p.requires_grad()) trainable.push_back(p);
  }
  SYMFM6D_CHECK(!trainable.empty(), "GradientSync: no trainable parameters");
  const auto type = trainable[0].scalar_type();
  const torch::Device device = trainable[0].device();
  const int64_t cap_bytes = static_cast<int64_t>(options_.bucket_mb * 1024 * 1024);
  // Reverse registration order: the heads' gradients come first in the backward pass.
  std::reverse(trainable.begin(), trainable.end());
  int64_t bucket_bytes = 0;
  std::vector<int64_t> sizes;
  for (const torch::Tensor& p : trainable) {
    SYMFM6D_CHECK(p.scalar_type() == type && p.device() == device,
                  "GradientSync: parameters of one dtype and device expected");
    const int64_t bytes = p.numel() * p.element_size();
    if (buckets_.empty() || (bucket_bytes > 0 && bucket_bytes + bytes > cap_bytes)) {
      buckets_.emplace_back();
      sizes.push_back(0);
      bucket_bytes = 0;
    }
    Slot slot;
    slot.parameter = p;
    slot.bucket = static_cast<int64_t>(buckets_.size()) - 1;
    slot.offset = sizes.back();
    sizes.back() += p.numel();
    bucket_bytes += bytes;
    buckets_.back().slots.push_back(slots_.size());
    slots_.push_back(slot);
  }
  for (size_t b = 0; b < buckets_.size(); ++b) {
    buckets_[b].buffer = torch::zeros({sizes[b]}, trainable[0].options().requires_grad(false));
  }
  for (size_t i = 0; i < slots_.size(); ++i) {
    hooks_.push_back(slots_[i].parameter.register_hook(
        [this, i](const torch::Tensor& grad) { OnGradient(i, grad); }));
  }
}

GradientSync::~GradientSync() {
  for (size_t i = 0; i < hooks_.size(); ++i) {
    try {
      slots_[i].parameter.remove_hook(hooks_[i]);
    } catch (const std::exception&) {
      // The parameter may already be gone with its module.
    }
  }
}

int64_t GradientSync::num_bytes() const {
  int64_t bytes = 0;
  for (const Bucket& b : buckets_) bytes += b.buffer.numel() * b.buffer.element_size();
  return bytes;
}

void GradientSync::Prepare() {
  std::lock_guard<std::mutex> lock(mutex_);
  for (Slot& s : slots_) s.ready = false;
  for (Bucket& b : buckets_) {
    b.pending = static_cast<int64_t>(b.slots.size());
    b.launched = false;
  }
  next_launch_ = 0;
  launched_in_backward_ = 0;
  in_step_ = true;
}

void GradientSync::OnGradient(size_t index, const torch::Tensor& grad) {
  std::lock_guard<std::mutex> lock(mutex_);
  if (!in_step_) return;  // A backward pass outside training steps (tests, tools).
  Slot& slot = slots_[index];
  Bucket& bucket = buckets_[static_cast<size_t>(slot.bucket)];
  SYMFM6D_CHECK(!bucket.launched, "GradientSync: a gradient arrived after its bucket was sent");
  torch::NoGradGuard no_grad;
  torch::Tensor view = bucket.buffer.narrow(0, slot.offset, slot.parameter.numel());
  if (slot.ready) {
    view.add_(grad.reshape(-1));
    return;
  }
  view.copy_(grad.reshape(-1));
  slot.ready = true;
  --bucket.pending;
  if (options_.overlap) LaunchReady();
}

void GradientSync::LaunchReady() {
  while (next_launch_ < buckets_.size() && buckets_[next_launch_].pending == 0) {
    Launch(next_launch_++);
    ++launched_in_backward_;
  }
}

void GradientSync::Launch(size_t b) {
  Bucket& bucket = buckets_[b];
  bucket.launched = true;
  bucket.work = group_->AllReduceAsync(bucket.buffer, "the all-reduce of gradient bucket " +
                                                          std::to_string(b) + " of " +
                                                          std::to_string(buckets_.size()));
}

void GradientSync::Finish() {
  std::unique_lock<std::mutex> lock(mutex_);
  SYMFM6D_CHECK(in_step_, "GradientSync: Finish() without Prepare()");
  in_step_ = false;
  last_overlapped_ = launched_in_backward_;
  torch::NoGradGuard no_grad;
  for (size_t b = next_launch_; b < buckets_.size(); ++b) {
    Bucket& bucket = buckets_[b];
    for (size_t s : bucket.slots) {
      if (!slots_[s].ready) {
        bucket.buffer.narrow(0, slots_[s].offset, slots_[s].parameter.numel()).zero_();
      }
    }
    Launch(b);
  }
  next_launch_ = buckets_.size();
  lock.unlock();
  core::Timer timer;
  for (Bucket& bucket : buckets_) bucket.work.Wait();
  last_wait_s_ = timer.ElapsedSeconds();
  const double scale = 1.0 / static_cast<double>(group_->world_size());
  for (Bucket& bucket : buckets_) bucket.buffer.mul_(scale);
  for (Slot& slot : slots_) {
    torch::Tensor averaged = buckets_[static_cast<size_t>(slot.bucket)]
                                 .buffer.narrow(0, slot.offset, slot.parameter.numel())
                                 .view(slot.parameter.sizes());
    torch::Tensor& grad = slot.parameter.mutable_grad();
    if (!grad.defined()) {
      grad = averaged.clone();
    } else {
      grad.copy_(averaged);
    }
  }
}

double GradientSync::MeasureAllReduce(int repeats) {
  SYMFM6D_CHECK(repeats >= 1, "MeasureAllReduce: repeats must be >= 1");
  std::vector<double> times;
  for (int r = 0; r < repeats; ++r) {
    std::vector<torch::Tensor> copies;  // The buffers hold this step's averaged gradients.
    for (const Bucket& bucket : buckets_) copies.push_back(bucket.buffer.clone());
    group_->Barrier();
    core::Timer timer;
    std::vector<Work> works;
    for (const torch::Tensor& copy : copies) {
      works.push_back(group_->AllReduceAsync(copy, "a timing all-reduce"));
    }
    for (Work& w : works) w.Wait();
    times.push_back(timer.ElapsedSeconds());
  }
  std::sort(times.begin(), times.end());
  return times[times.size() / 2];
}

double ReplicaDifference(ProcessGroup& group, const std::vector<torch::Tensor>& tensors) {
  torch::NoGradGuard no_grad;
  std::vector<torch::Tensor> flat;
  for (const torch::Tensor& t : tensors) {
    if (t.defined() && t.numel() > 0) flat.push_back(t.detach().reshape(-1).to(torch::kDouble));
  }
  if (flat.empty()) return 0.0;
  const torch::Tensor mine = torch::cat(flat).to(group.device());
  torch::Tensor root = mine.clone();
  group.Broadcast(root, 0);
  torch::Tensor diff = (mine - root).abs().max().reshape({1});
  group.AllReduce(diff, /*max=*/true);
  return diff.cpu().item<double>();
}

}  // namespace symfm6d::distributed
