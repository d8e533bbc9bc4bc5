#include "symfm6d/engine/lr_schedule.h"

#include "symfm6d/core/check.h"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>

namespace symfm6d::engine {

void CyclicLr::Check() const {
  SYMFM6D_CHECK(base_lr > 0 && max_lr >= base_lr, "CyclicLr: need 0 < base_lr <= max_lr, got ",
                base_lr, ", ", max_lr);
  SYMFM6D_CHECK(step_size_up >= 1 && step_size_down >= 1, "CyclicLr: step sizes must be >= 1");
}

double CyclicLr::At(int64_t iteration) const {
  Check();
  const int64_t cycle = step_size_up + step_size_down;
  const int64_t position = iteration % cycle;
  const double fraction = position < step_size_up
                              ? static_cast<double>(position) / static_cast<double>(step_size_up)
                              : 1.0 - static_cast<double>(position - step_size_up) /
                                          static_cast<double>(step_size_down);
  return base_lr + (max_lr - base_lr) * fraction;
}

void WarmupCosineLr::Check() const {
  SYMFM6D_CHECK(peak_lr > 0 && min_lr >= 0 && min_lr <= peak_lr,
                "WarmupCosineLr: need 0 <= min_lr <= peak_lr and peak_lr > 0, got ", min_lr, ", ",
                peak_lr);
  SYMFM6D_CHECK(warmup_steps >= 0 && total_steps >= 1,
                "WarmupCosineLr: need warmup_steps >= 0 and total_steps >= 1, got ", warmup_steps,
                ", ", total_steps);
}

double WarmupCosineLr::At(int64_t iteration) const {
  Check();
  if (iteration < warmup_steps) {
    return peak_lr * static_cast<double>(iteration + 1) / static_cast<double>(warmup_steps + 1);
  }
  const int64_t decay_steps = total_steps - 1 - warmup_steps;
  if (decay_steps <= 0) return peak_lr;  // All warm-up: no room to decay.
  if (iteration >= total_steps - 1) return min_lr;
  const double fraction =
      static_cast<double>(iteration - warmup_steps) / static_cast<double>(decay_steps);
  return min_lr + 0.5 * (peak_lr - min_lr) * (1.0 + std::cos(M_PI * fraction));
}

void ReduceOnPlateau::Options::Check() const {
  SYMFM6D_CHECK(initial_lr > 0, "ReduceOnPlateau.initial_lr must be > 0");
  SYMFM6D_CHECK(factor > 0 && factor < 1, "ReduceOnPlateau.factor must be in (0, 1), got ", factor);
  SYMFM6D_CHECK(patience >= 0, "ReduceOnPlateau.patience must be >= 0");
  SYMFM6D_CHECK(threshold >= 0, "ReduceOnPlateau.threshold must be >= 0");
}

ReduceOnPlateau::ReduceOnPlateau(const Options& options)
    : options_(options), lr_(options.initial_lr) {
  options_.Check();
}

double ReduceOnPlateau::Update(double metric) {
  SYMFM6D_CHECK(std::isfinite(metric), "ReduceOnPlateau: the validation value is ", metric);
  if (metric < best_ * (1.0 - options_.threshold)) {
    best_ = metric;
    bad_epochs_ = 0;
  } else if (++bad_epochs_ > options_.patience) {
    lr_ = std::max(options_.min_lr, lr_ * options_.factor);
    bad_epochs_ = 0;
  }
  return lr_;
}

std::string ReduceOnPlateau::ToJson() const {
  return nlohmann::json{{"lr", lr_}, {"best", best_}, {"bad_epochs", bad_epochs_}}.dump();
}

void ReduceOnPlateau::FromJson(const std::string& json) {
  try {
    const nlohmann::json j = nlohmann::json::parse(json);
    lr_ = j.at("lr").get<double>();
    best_ = j.at("best").get<double>();
    bad_epochs_ = j.at("bad_epochs").get<int>();
  } catch (const nlohmann::json::exception& e) {
    SYMFM6D_THROW("ReduceOnPlateau: invalid schedule state (", e.what(), ")");
  }
}

void SetLearningRate(torch::optim::Optimizer& optimizer, double lr) {
  for (auto& group : optimizer.param_groups()) group.options().set_lr(lr);
}

}  // namespace symfm6d::engine
