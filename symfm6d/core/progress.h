// A progress bar with rate and ETA for long loops.
//
//   core::ProgressBar bar(num_scenes, "generate", "scene");
//   for (...) { ...; bar.Update(1, fmt("loss {:.3f}", loss)); }
//   bar.Finish();
//
// On a terminal it redraws one line on stderr; otherwise (CI, a log file) it prints a plain line
// at most every `min_print_interval_s` seconds and at the end, so logs stay readable.
#pragma once

#include "symfm6d/core/timer.h"

#include <cstdint>
#include <mutex>
#include <string>

namespace symfm6d::core {

struct ProgressOptions {
  int bar_width = 28;                  ///< Characters of the bar itself.
  double min_print_interval_s = 5.0;   ///< Between plain lines when stderr is not a terminal.
  double min_redraw_interval_s = 0.1;  ///< Between redraws on a terminal.
  bool enabled = true;                 ///< False: print nothing (rank != 0, tests).
  void Check() const;
};

class ProgressBar {
 public:
  /// total: number of steps (> 0); label: what runs; unit: what a step is ("it", "scene", ...).
  ProgressBar(int64_t total,
              std::string label,
              std::string unit = "it",
              ProgressOptions options = ProgressOptions());
  ~ProgressBar();
  ProgressBar(const ProgressBar&) = delete;
  ProgressBar& operator=(const ProgressBar&) = delete;

  /// Advances by `steps`; `postfix` (for example "loss 0.123") is shown after the ETA. Thread-safe.
  void Update(int64_t steps = 1, const std::string& postfix = "");
  /// Draws the final state and a newline; called by the destructor if not called before.
  void Finish();

  int64_t done() const { return done_; }

 private:
  void Draw(bool final_draw);

  int64_t total_;
  int64_t done_ = 0;
  std::string label_, unit_, postfix_;
  ProgressOptions options_;
  bool tty_;
  bool finished_ = false;
  Timer timer_;
  double last_draw_s_ = -1e9;
  std::mutex mutex_;
};

/// One progress line: "label [#####-----]  50/100  12.3 scene/s  ETA 4.1s  loss 0.1".
/// elapsed_s is the time since the start; done <= total.
std::string FormatProgressLine(const std::string& label,
                               const std::string& unit,
                               int64_t done,
                               int64_t total,
                               double elapsed_s,
                               int bar_width,
                               const std::string& postfix);

}  // namespace symfm6d::core
