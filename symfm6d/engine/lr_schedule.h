// Learning-rate schedules of the two references: FFB6D's triangular cyclic schedule, stepped every
// iteration, and SyMFM6D's reduce-on-plateau on the validation loss (docs/method.md §4).
#pragma once

#include <torch/torch.h>

#include <string>

namespace symfm6d::engine {

/// Triangular CyclicLR: from base_lr up to max_lr in step_size_up iterations, back down in
/// step_size_down, repeated.
struct CyclicLr {
  double base_lr = 1e-5;
  double max_lr = 1e-3;
  int64_t step_size_up = 2000;
  int64_t step_size_down = 2000;
  void Check() const;
  /// The learning rate at iteration `iteration` (0-based).
  double At(int64_t iteration) const;
};

/// Linear warm-up from 0 to peak_lr over warmup_steps iterations, then a half cosine from peak_lr
/// down to min_lr at iteration total_steps − 1 (min_lr after it): the run ends at its lowest rate.
struct WarmupCosineLr {
  double peak_lr = 1e-3;
  double min_lr = 0.0;
  int64_t warmup_steps = 0;
  int64_t total_steps = 1;
  void Check() const;
  /// The learning rate at iteration `iteration` (0-based).
  double At(int64_t iteration) const;
};

/// ReduceLROnPlateau(mode min, relative threshold): after more than `patience` epochs without a
/// relative improvement of `threshold`, the rate is multiplied by `factor` (not below min_lr).
class ReduceOnPlateau {
 public:
  struct Options {
    double initial_lr = 1e-4;
    double factor = 0.5;
    int patience = 3;
    double threshold = 1e-4;
    double min_lr = 0.0;
    void Check() const;
  };
  explicit ReduceOnPlateau(const Options& options);
  /// Feeds one validation value; returns the learning rate to use from now on.
  double Update(double metric);
  double lr() const { return lr_; }
  /// The state as JSON (for checkpoints) and back.
  std::string ToJson() const;
  void FromJson(const std::string& json);

 private:
  Options options_;
  double lr_;
  double best_ = 1e300;
  int bad_epochs_ = 0;
};

/// Sets the learning rate of every parameter group of an Adam optimiser.
void SetLearningRate(torch::optim::Optimizer& optimizer, double lr);

}  // namespace symfm6d::engine
