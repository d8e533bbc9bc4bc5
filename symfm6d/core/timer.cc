#include "symfm6d/core/timer.h"

#include "symfm6d/core/logging.h"

#include <cmath>
#include <cstdio>

namespace symfm6d::core {

ScopedTimer::~ScopedTimer() {
  SYMFM6D_LOG_DEBUG("{}: {:.3f} ms", label_, timer_.ElapsedMilliseconds());
}

std::string FormatDuration(double seconds) {
  if (!std::isfinite(seconds) || seconds < 0) return "?";
  char buffer[32];
  if (seconds < 60) {
    std::snprintf(buffer, sizeof(buffer), "%.1fs", seconds);
    return buffer;
  }
  const long total = std::lround(seconds);
  const long h = total / 3600, m = (total % 3600) / 60, s = total % 60;
  if (h > 0) {
    std::snprintf(buffer, sizeof(buffer), "%ldh%02ldm%02lds", h, m, s);
  } else {
    std::snprintf(buffer, sizeof(buffer), "%ldm%02lds", m, s);
  }
  return buffer;
}

}  // namespace symfm6d::core
