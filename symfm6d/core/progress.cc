#include "symfm6d/core/progress.h"

#include "symfm6d/core/check.h"

#include <algorithm>
#include <cstdio>

#include <unistd.h>

namespace symfm6d::core {

void ProgressOptions::Check() const {
  SYMFM6D_CHECK(bar_width >= 0 && bar_width <= 200,
                "ProgressOptions.bar_width must be in [0, 200], got ", bar_width);
  SYMFM6D_CHECK(min_print_interval_s >= 0, "ProgressOptions.min_print_interval_s must be >= 0");
  SYMFM6D_CHECK(min_redraw_interval_s >= 0, "ProgressOptions.min_redraw_interval_s must be >= 0");
}

std::string FormatProgressLine(const std::string& label,
                               const std::string& unit,
                               int64_t done,
                               int64_t total,
                               double elapsed_s,
                               int bar_width,
                               const std::string& postfix) {
  const double fraction =
      total > 0 ? std::clamp(static_cast<double>(done) / static_cast<double>(total), 0.0, 1.0)
                : 1.0;
  std::string line = label;
  if (bar_width > 0) {
    const int filled = static_cast<int>(fraction * bar_width + 1e-9);
    line += " [" + std::string(filled, '#') + std::string(bar_width - filled, '-') + "]";
  }
  char buffer[128];
  std::snprintf(buffer, sizeof(buffer), " %3.0f%% %lld/%lld", 100.0 * fraction,
                static_cast<long long>(done), static_cast<long long>(total));
  line += buffer;
  const double rate = elapsed_s > 0 ? static_cast<double>(done) / elapsed_s : 0.0;
  if (rate >= 10) {
    std::snprintf(buffer, sizeof(buffer), "  %.0f %s/s", rate, unit.c_str());
  } else if (rate > 0) {
    std::snprintf(buffer, sizeof(buffer), "  %.2f %s/s", rate, unit.c_str());
  } else {
    std::snprintf(buffer, sizeof(buffer), "  - %s/s", unit.c_str());
  }
  line += buffer;
  if (done >= total) {
    line += "  took " + FormatDuration(elapsed_s);
  } else {
    line += "  ETA " + (rate > 0 ? FormatDuration(static_cast<double>(total - done) / rate)
                                 : std::string("?"));
  }
  if (!postfix.empty()) line += "  " + postfix;
  return line;
}

ProgressBar::ProgressBar(int64_t total,
                         std::string label,
                         std::string unit,
                         ProgressOptions options)
    : total_(total),
      label_(std::move(label)),
      unit_(std::move(unit)),
      options_(options),
      tty_(isatty(STDERR_FILENO) != 0) {
  options_.Check();
  SYMFM6D_CHECK(total_ >= 0, "ProgressBar total must be >= 0, got ", total_);
}

ProgressBar::~ProgressBar() {
  try {
    Finish();
  } catch (...) {
  }
}

void ProgressBar::Update(int64_t steps, const std::string& postfix) {
  std::lock_guard<std::mutex> lock(mutex_);
  done_ = std::min(total_, done_ + steps);
  if (!postfix.empty()) postfix_ = postfix;
  Draw(false);
}

void ProgressBar::Finish() {
  std::lock_guard<std::mutex> lock(mutex_);
  if (finished_) return;
  finished_ = true;
  Draw(true);
}

void ProgressBar::Draw(bool final_draw) {
  if (!options_.enabled) return;
  const double now = timer_.ElapsedSeconds();
  const double interval = tty_ ? options_.min_redraw_interval_s : options_.min_print_interval_s;
  if (!final_draw && now - last_draw_s_ < interval) return;
  last_draw_s_ = now;
  const std::string line =
      FormatProgressLine(label_, unit_, done_, total_, now, options_.bar_width, postfix_);
  if (tty_) {
    std::fprintf(stderr, "\r\033[K%s%s", line.c_str(), final_draw ? "\n" : "");
  } else {
    std::fprintf(stderr, "%s\n", line.c_str());
  }
  std::fflush(stderr);
}

}  // namespace symfm6d::core
