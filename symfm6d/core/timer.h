// Wall-clock timers.
#pragma once

#include <chrono>
#include <string>

namespace symfm6d::core {

/// A steady-clock stopwatch, started on construction.
class Timer {
 public:
  Timer() { Restart(); }
  void Restart() { start_ = std::chrono::steady_clock::now(); }
  /// Seconds since construction or the last Restart().
  double ElapsedSeconds() const {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
  }
  double ElapsedMilliseconds() const { return 1e3 * ElapsedSeconds(); }

 private:
  std::chrono::steady_clock::time_point start_;
};

/// Logs "<label>: <ms> ms" at debug level when it goes out of scope.
class ScopedTimer {
 public:
  explicit ScopedTimer(std::string label) : label_(std::move(label)) {}
  ~ScopedTimer();
  ScopedTimer(const ScopedTimer&) = delete;
  ScopedTimer& operator=(const ScopedTimer&) = delete;

 private:
  std::string label_;
  Timer timer_;
};

/// "1h02m03s", "4m05s", "6.1s": a duration for people.
std::string FormatDuration(double seconds);

}  // namespace symfm6d::core
