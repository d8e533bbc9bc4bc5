#include "symfm6d/io/plot.h"

#include "symfm6d/core/check.h"
#include "symfm6d/core/file_io.h"
#include "symfm6d/io/image_io.h"

#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>

namespace symfm6d::io {
namespace {

constexpr int kFont = cv::FONT_HERSHEY_SIMPLEX;
constexpr double kTickFontScale = 0.42;
constexpr double kLabelFontScale = 0.5;
constexpr double kTitleFontScale = 0.6;
const cv::Scalar kWhite(255, 255, 255);
const cv::Scalar kBlack(0, 0, 0);
const cv::Scalar kGrid(228, 228, 228);
const cv::Scalar kLegendBorder(160, 160, 160);
const cv::Scalar kNoDataText(140, 140, 140);

// An axis in "axis space" (log10 of the value for a log axis).
struct Axis {
  double lo = 0, hi = 1;
  std::vector<double> ticks;
  std::vector<std::string> labels;
};

// Range of the drawable values; lo > hi when there are none.
struct Range {
  double lo = std::numeric_limits<double>::infinity();
  double hi = -std::numeric_limits<double>::infinity();
  bool empty() const { return lo > hi; }
  void Add(double v) {
    lo = std::min(lo, v);
    hi = std::max(hi, v);
  }
};

// 1, 2 or 5 times a power of ten, near range / target.
double NiceStep(double range, int target) {
  const double raw = range / target;
  const double magnitude = std::pow(10.0, std::floor(std::log10(raw)));
  const double fraction = raw / magnitude;
  const double nice = fraction < 1.5 ? 1 : fraction < 3 ? 2 : fraction < 7 ? 5 : 10;
  return nice * magnitude;
}

std::string FormatG(double value) {
  char buffer[32];
  std::snprintf(buffer, sizeof(buffer), "%g", value);
  return buffer;
}

std::string FormatTick(double value, double step, double largest) {
  char buffer[32];
  const int decimals = step >= 1 ? 0 : static_cast<int>(std::ceil(-std::log10(step) - 1e-9));
  if (largest >= 1e6 || decimals > 6) {
    std::snprintf(buffer, sizeof(buffer), "%.4g", value);
  } else {
    std::snprintf(buffer, sizeof(buffer), "%.*f", decimals, value);
  }
  return buffer;
}

// Fills lo/hi from the data and the fixed ends; a degenerate range is widened (by default_span
// without data or around 0, else by 20% of the value).
void SetRange(Axis& axis,
              const Range& data,
              const std::optional<double>& fixed_lo,
              const std::optional<double>& fixed_hi,
              double default_span) {
  if (data.empty()) {
    axis.lo = fixed_lo.value_or(fixed_hi ? *fixed_hi - default_span : 0.0);
    axis.hi = fixed_hi.value_or(axis.lo + default_span);
  } else {
    axis.lo = fixed_lo.value_or(data.lo);
    axis.hi = fixed_hi.value_or(data.hi);
  }
  const double scale = std::max({1.0, std::abs(axis.lo), std::abs(axis.hi)});
  if (axis.hi - axis.lo <= 1e-12 * scale) {
    const double half = axis.lo == 0 ? default_span / 2 : std::abs(axis.lo) * 0.1;
    if (fixed_lo) {
      axis.hi = axis.lo + 2 * half;
    } else if (fixed_hi) {
      axis.lo = axis.hi - 2 * half;
    } else {
      axis.lo -= half;
      axis.hi += half;
    }
  }
}

void LinearTicks(Axis& axis, bool widen_lo, bool widen_hi) {
  const double step = NiceStep(axis.hi - axis.lo, 5);
  if (widen_lo) axis.lo = std::floor(axis.lo / step + 1e-9) * step;
  if (widen_hi) axis.hi = std::ceil(axis.hi / step - 1e-9) * step;
  const double largest = std::max(std::abs(axis.lo), std::abs(axis.hi));
  const double first = std::ceil(axis.lo / step - 1e-9);
  const double last = std::floor(axis.hi / step + 1e-9);
  for (double k = first; k <= last; ++k) {
    double value = k * step;
    if (std::abs(value) < step * 1e-9) value = 0;
    axis.ticks.push_back(value);
    axis.labels.push_back(FormatTick(value, step, largest));
  }
}

Axis LinearAxis(const Range& data,
                const std::optional<double>& fixed_lo,
                const std::optional<double>& fixed_hi) {
  Axis axis;
  SetRange(axis, data, fixed_lo, fixed_hi, 1.0);
  LinearTicks(axis, !fixed_lo, !fixed_hi);
  return axis;
}

// `data` and the fixed ends in log10 space.
Axis LogAxis(const Range& data,
             const std::optional<double>& fixed_lo,
             const std::optional<double>& fixed_hi) {
  Axis axis;
  SetRange(axis, data, fixed_lo, fixed_hi, 1.0);
  if (!fixed_lo) axis.lo = std::floor(axis.lo + 1e-9);
  if (!fixed_hi) axis.hi = std::ceil(axis.hi - 1e-9);
  if (axis.hi <= axis.lo) axis.hi = axis.lo + 1;
  const double step = std::max(1.0, std::ceil((axis.hi - axis.lo) / 8));
  for (double k = std::ceil(axis.lo - 1e-9); k <= axis.hi + 1e-9; k += step) {
    axis.ticks.push_back(k);
    axis.labels.push_back(FormatG(std::pow(10.0, k)));
  }
  if (axis.ticks.size() >= 2) return axis;
  // Less than two decades: linear ticks of the values.
  axis.ticks.clear();
  axis.labels.clear();
  const double value_lo = std::pow(10.0, axis.lo), value_hi = std::pow(10.0, axis.hi);
  const double value_step = NiceStep(value_hi - value_lo, 5);
  for (double k = std::ceil(value_lo / value_step - 1e-9); k * value_step <= value_hi * (1 + 1e-9);
       ++k) {
    const double value = k * value_step;
    if (value <= 0) continue;
    axis.ticks.push_back(std::clamp(std::log10(value), axis.lo, axis.hi));
    axis.labels.push_back(FormatG(value));
  }
  return axis;
}

cv::Size TextSize(const std::string& text, double scale, int* baseline = nullptr) {
  int unused = 0;
  return cv::getTextSize(text, kFont, scale, 1, baseline ? baseline : &unused);
}

void PutText(cv::Mat& image,
             const std::string& text,
             cv::Point origin,
             double scale,
             const cv::Scalar& colour = kBlack) {
  cv::putText(image, text, origin, kFont, scale, colour, 1, cv::LINE_AA);
}

bool AutoColour(const cv::Scalar& colour) {
  return colour[0] < 0 || colour[1] < 0 || colour[2] < 0;
}

// Pixel coordinates, clamped far outside the image so that int conversion cannot overflow.
cv::Point ToPixel(double px, double py) {
  constexpr double kLimit = 1e6;
  return {static_cast<int>(std::lround(std::clamp(px, -kLimit, kLimit))),
          static_cast<int>(std::lround(std::clamp(py, -kLimit, kLimit)))};
}

}  // namespace

std::vector<cv::Scalar> PlotPalette() {
  return {
      {180, 119, 31},   // blue
      {14, 127, 255},   // orange
      {44, 160, 44},    // green
      {40, 39, 214},    // red
      {189, 103, 148},  // purple
      {75, 86, 140},    // brown
      {194, 119, 227},  // pink
      {34, 189, 188},   // olive
  };
}

cv::Mat RenderLinePlot(const LinePlot& plot) {
  SYMFM6D_CHECK(plot.width >= 200 && plot.height >= 150, "RenderLinePlot '", plot.title, "': size ",
                plot.width, "x", plot.height, " is below 200x150");
  for (const auto* bound : {&plot.y_min, &plot.y_max}) {
    if (!*bound) continue;
    SYMFM6D_CHECK(std::isfinite(**bound), "RenderLinePlot '", plot.title,
                  "': y_min / y_max must be finite, got ", **bound);
    SYMFM6D_CHECK(!plot.log_y || **bound > 0, "RenderLinePlot '", plot.title,
                  "': with log_y, y_min / y_max must be > 0, got ", **bound);
  }
  SYMFM6D_CHECK(!plot.y_min || !plot.y_max || *plot.y_min < *plot.y_max, "RenderLinePlot '",
                plot.title, "': y_min ", *plot.y_min, " must be < y_max ", *plot.y_max);
  for (size_t s = 0; s < plot.series.size(); ++s) {
    const PlotSeries& series = plot.series[s];
    SYMFM6D_CHECK(series.x.size() == series.y.size(), "RenderLinePlot '", plot.title, "': series ",
                  s, " '", series.name, "' has ", series.x.size(), " x and ", series.y.size(),
                  " y values");
  }

  // Drawable points in axis space.
  const auto drawable = [&](double x, double y) {
    return std::isfinite(x) && std::isfinite(y) && (!plot.log_y || y > 0);
  };
  const auto y_axis_value = [&](double y) { return plot.log_y ? std::log10(y) : y; };
  Range x_range, y_range;
  for (const PlotSeries& series : plot.series) {
    for (size_t i = 0; i < series.x.size(); ++i) {
      if (!drawable(series.x[i], series.y[i])) continue;
      x_range.Add(series.x[i]);
      y_range.Add(y_axis_value(series.y[i]));
    }
  }
  const bool no_data = x_range.empty();
  const Axis x_axis = LinearAxis(x_range, std::nullopt, std::nullopt);
  std::optional<double> y_lo, y_hi;
  if (plot.y_min) y_lo = y_axis_value(*plot.y_min);
  if (plot.y_max) y_hi = y_axis_value(*plot.y_max);
  const Axis y_axis = plot.log_y ? LogAxis(y_range, y_lo, y_hi) : LinearAxis(y_range, y_lo, y_hi);

  // Layout.
  int tick_label_width = 0;
  for (const std::string& label : y_axis.labels) {
    tick_label_width = std::max(tick_label_width, TextSize(label, kTickFontScale).width);
  }
  const int tick_text_height = TextSize("0", kTickFontScale).height;
  const int label_height = TextSize("Ag", kLabelFontScale).height;
  const int left = 12 + (plot.y_label.empty() ? 0 : label_height + 12) + tick_label_width + 8;
  const int right = 24;
  const int top = plot.title.empty() ? 16 : 16 + TextSize("Ag", kTitleFontScale).height + 14;
  const int bottom = 8 + tick_text_height + 10 + (plot.x_label.empty() ? 0 : label_height + 14);
  const cv::Rect area(left, top, std::max(10, plot.width - left - right),
                      std::max(10, plot.height - top - bottom));
  const auto to_px = [&](double x) {
    return area.x + (x - x_axis.lo) / (x_axis.hi - x_axis.lo) * (area.width - 1);
  };
  const auto to_py = [&](double v) {
    return area.y + area.height - 1 - (v - y_axis.lo) / (y_axis.hi - y_axis.lo) * (area.height - 1);
  };

  cv::Mat image(plot.height, plot.width, CV_8UC3, kWhite);

  // Grid and ticks.
  for (size_t i = 0; i < x_axis.ticks.size(); ++i) {
    const int px = static_cast<int>(std::lround(to_px(x_axis.ticks[i])));
    cv::line(image, {px, area.y}, {px, area.br().y - 1}, kGrid, 1);
    cv::line(image, {px, area.br().y - 1}, {px, area.br().y + 3}, kBlack, 1);
    const cv::Size size = TextSize(x_axis.labels[i], kTickFontScale);
    PutText(image, x_axis.labels[i], {px - size.width / 2, area.br().y + 8 + size.height},
            kTickFontScale);
  }
  for (size_t i = 0; i < y_axis.ticks.size(); ++i) {
    const int py = static_cast<int>(std::lround(to_py(y_axis.ticks[i])));
    cv::line(image, {area.x, py}, {area.br().x - 1, py}, kGrid, 1);
    cv::line(image, {area.x - 4, py}, {area.x, py}, kBlack, 1);
    const cv::Size size = TextSize(y_axis.labels[i], kTickFontScale);
    PutText(image, y_axis.labels[i], {area.x - 8 - size.width, py + size.height / 2},
            kTickFontScale);
  }

  // Series.
  const std::vector<cv::Scalar> palette = PlotPalette();
  std::vector<cv::Scalar> colours;
  size_t next_auto = 0;
  for (const PlotSeries& series : plot.series) {
    colours.push_back(AutoColour(series.colour_bgr) ? palette[next_auto++ % palette.size()]
                                                    : series.colour_bgr);
  }
  const cv::Rect clip(area.x, area.y, area.width, area.height);
  for (size_t s = 0; s < plot.series.size(); ++s) {
    const PlotSeries& series = plot.series[s];
    const size_t n = series.x.size();
    for (size_t i = 0; i < n; ++i) {
      if (!drawable(series.x[i], series.y[i])) continue;
      const cv::Point p = ToPixel(to_px(series.x[i]), to_py(y_axis_value(series.y[i])));
      const bool has_next = i + 1 < n && drawable(series.x[i + 1], series.y[i + 1]);
      const bool has_previous = i > 0 && drawable(series.x[i - 1], series.y[i - 1]);
      if (has_next) {
        cv::Point a = p;
        cv::Point b = ToPixel(to_px(series.x[i + 1]), to_py(y_axis_value(series.y[i + 1])));
        if (cv::clipLine(clip, a, b)) cv::line(image, a, b, colours[s], 2, cv::LINE_AA);
      } else if (!has_previous && clip.contains(p)) {
        cv::circle(image, p, 3, colours[s], cv::FILLED, cv::LINE_AA);
      }
    }
  }

  // Frame (over the series' ends).
  cv::rectangle(image, area, kBlack, 1);

  if (no_data) {
    const cv::Size size = TextSize("no data", kLabelFontScale);
    PutText(image, "no data",
            {area.x + (area.width - size.width) / 2, area.y + (area.height + size.height) / 2},
            kLabelFontScale, kNoDataText);
  }

  // Legend.
  int legend_width = 0, legend_rows = 0;
  for (const PlotSeries& series : plot.series) {
    if (series.name.empty()) continue;
    legend_width = std::max(legend_width, TextSize(series.name, kTickFontScale).width);
    ++legend_rows;
  }
  if (legend_rows > 0) {
    constexpr int kRow = 18, kSample = 22;
    const cv::Rect box(area.br().x - 10 - (legend_width + kSample + 20), area.y + 10,
                       legend_width + kSample + 20, legend_rows * kRow + 8);
    cv::rectangle(image, box, kWhite, cv::FILLED);
    cv::rectangle(image, box, kLegendBorder, 1);
    int row = 0;
    for (size_t s = 0; s < plot.series.size(); ++s) {
      if (plot.series[s].name.empty()) continue;
      const int y = box.y + 4 + row * kRow + kRow / 2;
      cv::line(image, {box.x + 6, y}, {box.x + 6 + kSample, y}, colours[s], 2, cv::LINE_AA);
      PutText(image, plot.series[s].name, {box.x + 12 + kSample, y + tick_text_height / 2},
              kTickFontScale);
      ++row;
    }
  }

  // Title and axis labels.
  if (!plot.title.empty()) {
    const cv::Size size = TextSize(plot.title, kTitleFontScale);
    PutText(image, plot.title, {(plot.width - size.width) / 2, 12 + size.height}, kTitleFontScale);
  }
  if (!plot.x_label.empty()) {
    const cv::Size size = TextSize(plot.x_label, kLabelFontScale);
    PutText(image, plot.x_label, {area.x + (area.width - size.width) / 2, plot.height - 10},
            kLabelFontScale);
  }
  if (!plot.y_label.empty()) {
    int baseline = 0;
    const cv::Size size = TextSize(plot.y_label, kLabelFontScale, &baseline);
    cv::Mat text(size.height + baseline + 2, size.width + 2, CV_8UC3, kWhite);
    PutText(text, plot.y_label, {1, size.height + 1}, kLabelFontScale);
    cv::Mat rotated;
    cv::rotate(text, rotated, cv::ROTATE_90_COUNTERCLOCKWISE);
    // Centred on the plot area, cropped to the image height.
    const int height = std::min(rotated.rows, plot.height);
    const int y = std::clamp(area.y + (area.height - height) / 2, 0, plot.height - height);
    const int width = std::min(rotated.cols, plot.width - 8);
    rotated(cv::Rect(0, (rotated.rows - height) / 2, width, height))
        .copyTo(image(cv::Rect(8, y, width, height)));
  }
  return image;
}

void WritePlotPng(const std::string& path, const LinePlot& plot) {
  cv::Mat image;
  try {
    image = RenderLinePlot(plot);
  } catch (const core::Error& error) {
    SYMFM6D_THROW("cannot write plot '", path, "': ", error.what());
  }
  WriteImageAtomic(path, image);
}

}  // namespace symfm6d::io
