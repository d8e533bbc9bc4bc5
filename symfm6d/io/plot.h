// A small line-chart renderer (OpenCV drawing only) for curves that people would rather look at
// than read: accuracy-threshold curves, training losses, timings.
#pragma once

#include <opencv2/core.hpp>

#include <optional>
#include <string>
#include <vector>

namespace symfm6d::io {

/// One curve: points (x[i], y[i]) joined in the given order. x and y must have equal sizes.
/// Points with a non-finite x or y (or y <= 0 on a log axis) are skipped and break the line.
struct PlotSeries {
  std::string name;  ///< Shown in the legend; empty: not in the legend.
  std::vector<double> x, y;
  cv::Scalar colour_bgr = {-1, -1, -1};  ///< Any negative channel: the next PlotPalette colour.
};

struct LinePlot {
  std::string title, x_label, y_label;
  std::vector<PlotSeries> series;
  bool log_y = false;             ///< Decade ticks; y <= 0 cannot be drawn and is skipped.
  int width = 800, height = 500;  ///< Pixels; at least 200 × 150.
  /// Fixed y range (data outside is clipped); unset: from the data, widened to nice ticks.
  /// With log_y they must be > 0.
  std::optional<double> y_min, y_max;
};

/// Renders `plot` as a CV_8UC3 BGR image of width × height: white background, a framed plot area
/// with about 5 nicely rounded ticks per axis, numeric tick labels and a light grid, the series as
/// 2-pixel lines (a dot for an isolated point), a legend box (top right, when a series has a name),
/// the title above and the axis labels. No drawable point: the axes span [0, 1] and "no data" is
/// written. Throws core::Error for x/y of different sizes (naming the series), a size below
/// 200 × 150, y_min >= y_max, or a non-positive or non-finite y_min / y_max.
cv::Mat RenderLinePlot(const LinePlot& plot);

/// Renders `plot` and writes it as PNG to `path` atomically, creating the parent folders
/// (WriteImageAtomic). Errors name the path.
void WritePlotPng(const std::string& path, const LinePlot& plot);

/// 8 distinct BGR colours (the first 8 of matplotlib's tab10, without its grey); series without a
/// colour take them in order, cycling.
std::vector<cv::Scalar> PlotPalette();

}  // namespace symfm6d::io
