#include "symfm6d/io/plot.h"

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>

#include <cmath>
#include <filesystem>
#include <limits>
#include <set>
#include <string>
#include <tuple>
#include <vector>

#include "tests/io/io_test_util.h"

namespace symfm6d::io {
namespace {

using testing_util::ExpectErrorWith;
using testing_util::TestDir;
using testing_util::WriteText;

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kInf = std::numeric_limits<double>::infinity();

int CountColour(const cv::Mat& image, const cv::Scalar& colour, const cv::Rect& roi) {
  int count = 0;
  for (int y = roi.y; y < roi.br().y; ++y) {
    for (int x = roi.x; x < roi.br().x; ++x) {
      const cv::Vec3b p = image.at<cv::Vec3b>(y, x);
      if (p[0] == colour[0] && p[1] == colour[1] && p[2] == colour[2]) ++count;
    }
  }
  return count;
}

int CountColour(const cv::Mat& image, const cv::Scalar& colour) {
  return CountColour(image, colour, cv::Rect(0, 0, image.cols, image.rows));
}

// A rising line from (0, 0) to (10, 100) in a fixed colour and a falling one in palette colour.
LinePlot ExamplePlot() {
  LinePlot plot;
  plot.title = "Accuracy";
  plot.x_label = "threshold [cm]";
  plot.y_label = "accuracy [%]";
  PlotSeries rising{"rising", {}, {}, cv::Scalar(0, 0, 255)};
  PlotSeries falling{"falling", {}, {}};
  for (int i = 0; i <= 10; ++i) {
    rising.x.push_back(i);
    rising.y.push_back(10.0 * i);
    falling.x.push_back(i);
    falling.y.push_back(100 - 10.0 * i);
  }
  plot.series = {rising, falling};
  return plot;
}

TEST(PlotTest, HasTheRequestedSizeAndAWhiteBackground) {
  LinePlot plot = ExamplePlot();
  plot.width = 640;
  plot.height = 360;
  const cv::Mat image = RenderLinePlot(plot);
  EXPECT_EQ(image.type(), CV_8UC3);
  EXPECT_EQ(image.cols, 640);
  EXPECT_EQ(image.rows, 360);
  for (const cv::Point corner : {cv::Point(0, 0), cv::Point(639, 0), cv::Point(0, 359),
                                 cv::Point(639, 359), cv::Point(3, 180)}) {
    EXPECT_EQ(image.at<cv::Vec3b>(corner), cv::Vec3b(255, 255, 255)) << corner;
  }
  EXPECT_GT(CountColour(image, cv::Scalar(255, 255, 255)), image.total() / 2);
  // Text (title, labels, ticks) and the frame are drawn in black.
  EXPECT_GT(CountColour(image, cv::Scalar(0, 0, 0)), 500);
}

TEST(PlotTest, DrawsEachSeriesInItsColourAlongItsLine) {
  const cv::Mat image = RenderLinePlot(ExamplePlot());
  const cv::Scalar red(0, 0, 255);
  const cv::Scalar auto_colour = PlotPalette()[0];
  // Rising: lower left to upper right; falling: upper left to lower right. Count in the four
  // quadrants of the central part of the image (the legend is in the top right corner).
  const int w = image.cols, h = image.rows;
  const cv::Rect lower_left(w / 8, h / 2, w * 3 / 8, h * 3 / 8);
  const cv::Rect lower_right(w / 2, h / 2, w * 3 / 8, h * 3 / 8);
  const cv::Rect upper_left(w / 8, h / 8, w * 3 / 8, h * 3 / 8);
  EXPECT_GT(CountColour(image, red, lower_left), 50);
  EXPECT_GT(CountColour(image, auto_colour, upper_left), 50);
  EXPECT_GT(CountColour(image, auto_colour, lower_right), 50);
  EXPECT_LT(CountColour(image, red, upper_left), 5);
  EXPECT_LT(CountColour(image, auto_colour, lower_left), 5);
  // The red line passes through the centre of its segment from (0, 0) to (10, 100): find red
  // pixels near the middle column, in the middle rows.
  bool found = false;
  for (int y = h / 3; y < h * 2 / 3 && !found; ++y) {
    for (int x = w / 2 - 40; x < w / 2 + 40; ++x) {
      const cv::Vec3b p = image.at<cv::Vec3b>(y, x);
      if (p == cv::Vec3b(0, 0, 255) && std::abs((y - h / 2) + (x - w / 2)) < 80) found = true;
    }
  }
  EXPECT_TRUE(found);
}

TEST(PlotTest, PaletteHasEightDistinctColours) {
  const std::vector<cv::Scalar> palette = PlotPalette();
  ASSERT_EQ(palette.size(), 8u);
  std::set<std::tuple<double, double, double>> distinct;
  for (const cv::Scalar& c : palette) {
    distinct.insert({c[0], c[1], c[2]});
    EXPECT_FALSE(c[0] == c[1] && c[1] == c[2]) << "grey " << c;
  }
  EXPECT_EQ(distinct.size(), 8u);
}

TEST(PlotTest, LogYSkipsNonPositiveValues) {
  LinePlot plot;
  plot.log_y = true;
  plot.title = "loss";
  PlotSeries loss{"loss", {}, {}, cv::Scalar(0, 200, 0)};
  for (int i = 0; i < 50; ++i) {
    loss.x.push_back(i);
    loss.y.push_back(i == 10 ? 0.0 : i == 20 ? -1.0 : 100.0 * std::pow(0.85, i));
  }
  plot.series = {loss};
  const cv::Mat image = RenderLinePlot(plot);
  EXPECT_GT(CountColour(image, cv::Scalar(0, 200, 0)), 200);
  // On a log axis an exponential decay is a straight line: compare the line's rows at x = 1/4,
  // 1/2, 3/4 of the columns of the plot area (mean row of the green pixels per column).
  const auto mean_row = [&](int x) {
    double sum = 0;
    int count = 0;
    for (int y = 0; y < image.rows; ++y) {
      if (image.at<cv::Vec3b>(y, x) == cv::Vec3b(0, 200, 0)) {
        sum += y;
        ++count;
      }
    }
    return count ? sum / count : kNaN;
  };
  const int w = image.cols;
  const double a = mean_row(w * 3 / 10), b = mean_row(w * 5 / 10), c = mean_row(w * 7 / 10);
  ASSERT_FALSE(std::isnan(a) || std::isnan(b) || std::isnan(c));
  EXPECT_NEAR(b - a, c - b, 4.0);
  EXPECT_GT(b, a);  // Decreasing values go down the image.

  plot.y_min = 0.5;
  plot.y_max = 50;
  EXPECT_NO_THROW(RenderLinePlot(plot));
  plot.y_min = 0;
  ExpectErrorWith([&] { RenderLinePlot(plot); }, {"log_y", "> 0"});
}

TEST(PlotTest, HandlesNaNInfEmptyAndSinglePoints) {
  LinePlot plot;
  EXPECT_NO_THROW(RenderLinePlot(plot));  // No series.
  plot.series.push_back({"empty", {}, {}});
  EXPECT_NO_THROW(RenderLinePlot(plot));
  plot.series.push_back({"all nan", {kNaN, 1}, {2, kNaN}});
  EXPECT_NO_THROW(RenderLinePlot(plot));
  plot.series.push_back({"gappy", {0, 1, 2, kInf, 4, 5}, {1, kNaN, 3, 4, -kInf, 6}});
  EXPECT_NO_THROW(RenderLinePlot(plot));
  LinePlot single;
  single.series.push_back({"one", {3}, {7}, cv::Scalar(255, 0, 0)});
  const cv::Mat image = RenderLinePlot(single);
  EXPECT_GT(CountColour(image, cv::Scalar(255, 0, 0)), 10);  // A dot (and the legend sample).
  single.series[0].x = {3, 3};
  single.series[0].y = {7, 7};
  EXPECT_NO_THROW(RenderLinePlot(single));
  single.y_min = 0;
  single.y_max = 5;  // The point is outside: clipped, no throw.
  EXPECT_NO_THROW(RenderLinePlot(single));
}

TEST(PlotTest, RejectsBadConfiguration) {
  LinePlot plot = ExamplePlot();
  plot.series[1].y.pop_back();
  ExpectErrorWith([&] { RenderLinePlot(plot); }, {"series 1", "falling", "11 x and 10 y"});
  plot = ExamplePlot();
  plot.y_min = 5;
  plot.y_max = 5;
  ExpectErrorWith([&] { RenderLinePlot(plot); }, {"y_min", "y_max"});
  plot = ExamplePlot();
  plot.width = 50;
  ExpectErrorWith([&] { RenderLinePlot(plot); }, {"below 200x150"});
}

TEST(PlotTest, WritePlotPngWritesADecodablePng) {
  const std::string path = TestDir() + "/new/folder/plot.png";
  WritePlotPng(path, ExamplePlot());
  EXPECT_FALSE(std::filesystem::exists(path + ".tmp"));
  const cv::Mat decoded = cv::imread(path, cv::IMREAD_COLOR);
  ASSERT_FALSE(decoded.empty());
  EXPECT_EQ(decoded.cols, 800);
  EXPECT_EQ(decoded.rows, 500);
  const cv::Mat rendered = RenderLinePlot(ExamplePlot());
  EXPECT_EQ(cv::norm(decoded, rendered, cv::NORM_INF), 0.0);  // PNG is lossless.
}

TEST(PlotTest, WritePlotPngNamesAnUnwritablePath) {
  const std::string file = TestDir() + "/regular_file";
  WriteText(file, "not a folder");
  const std::string path = file + "/plot.png";
  ExpectErrorWith([&] { WritePlotPng(path, ExamplePlot()); }, {path, "cannot create the folder"});
}

}  // namespace
}  // namespace symfm6d::io
