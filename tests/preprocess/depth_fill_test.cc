#include "symfm6d/preprocess/depth_fill.h"

#include "symfm6d/core/check.h"

#include <gtest/gtest.h>
#include <opencv2/imgproc.hpp>

#include <random>

namespace symfm6d::preprocess {
namespace {

cv::Mat WithHoles(const cv::Mat& depth, double fraction, uint32_t seed) {
  cv::Mat out = depth.clone();
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> unit(0, 1);
  for (int v = 0; v < out.rows; ++v) {
    for (int u = 0; u < out.cols; ++u) {
      if (unit(rng) < fraction) out.at<float>(v, u) = 0.f;
    }
  }
  return out;
}

TEST(FillDepthMultiscale, FillsScatteredHolesOfAPlane) {
  const cv::Mat plane(96, 128, CV_32F, cv::Scalar(0.8f));
  const cv::Mat holes = WithHoles(plane, 0.2, 1);
  ASSERT_GT(cv::countNonZero(holes == 0), 1000);
  const cv::Mat filled = FillDepthMultiscale(holes);
  double min_value = 0, max_value = 0;
  cv::minMaxLoc(filled, &min_value, &max_value);
  EXPECT_NEAR(min_value, 0.8, 1e-5);
  EXPECT_NEAR(max_value, 0.8, 1e-5);
}

TEST(FillDepthMultiscale, HolesAtAnEdgeTakeTheNearSurface) {
  cv::Mat depth(80, 80, CV_32F, cv::Scalar(1.5f));
  depth(cv::Rect(20, 20, 30, 30)).setTo(0.6f);
  depth(cv::Rect(48, 30, 4, 4)).setTo(0.f);  // A hole on the boundary of the near box.
  const cv::Mat filled = FillDepthMultiscale(depth);
  EXPECT_NEAR(filled.at<float>(31, 49), 0.6f, 1e-3);
  EXPECT_NEAR(filled.at<float>(60, 60), 1.5f, 1e-3);
  EXPECT_NEAR(filled.at<float>(25, 25), 0.6f, 1e-3);
}

TEST(FillDepthMultiscale, AllMissingStaysMissing) {
  const cv::Mat zeros = cv::Mat::zeros(32, 32, CV_32F);
  EXPECT_EQ(cv::countNonZero(FillDepthMultiscale(zeros)), 0);
  cv::Mat nan(32, 32, CV_32F, cv::Scalar(std::nanf("")));
  EXPECT_EQ(cv::countNonZero(FillDepthMultiscale(nan)), 0);
}

TEST(FillDepthMultiscale, PixelsAboveTheTopMaskStayEmpty) {
  cv::Mat depth(40, 40, CV_32F, cv::Scalar(0.f));
  depth(cv::Rect(0, 20, 40, 20)).setTo(1.0f);
  const cv::Mat filled = FillDepthMultiscale(depth);
  EXPECT_EQ(filled.at<float>(5, 10), 0.f);
  EXPECT_NEAR(filled.at<float>(30, 10), 1.0f, 1e-5);
  DepthFillOptions extrapolate;
  extrapolate.extrapolate = true;
  EXPECT_NEAR(FillDepthMultiscale(depth, extrapolate).at<float>(5, 10), 1.0f, 1e-5);
}

// What the fill blurs: inverted depths in [0, 3] m with steps, noise, holes (0) and a border.
TEST(BilateralBlur, MatchesOpenCvsFilter) {
  cv::Mat image(61, 83, CV_32F);
  std::mt19937 rng(4);
  std::uniform_real_distribution<float> unit(0.f, 1.f);
  for (int v = 0; v < image.rows; ++v) {
    for (int u = 0; u < image.cols; ++u) {
      float value = 2.4f - 0.01f * v + ((u / 9 + v / 7) % 3 == 0 ? 0.3f : 0.f) + 0.002f * unit(rng);
      if (unit(rng) < 0.03f) value = 0.f;
      image.at<float>(v, u) = value;
    }
  }
  for (const double sigma_colour : {0.5, 0.05}) {
    cv::Mat expected;
    cv::bilateralFilter(image, expected, 5, sigma_colour, 2.0);
    const cv::Mat blurred = BilateralBlur(image, 5, sigma_colour, 2.0);
    double worst = 0;
    cv::minMaxLoc(cv::abs(blurred - expected), nullptr, &worst);
    EXPECT_LT(worst, 2e-5) << "sigma_colour " << sigma_colour;
    // And it blurs: the noise is smoothed where the surface is flat.
    EXPECT_NE(cv::countNonZero(blurred != image), 0);
  }
  EXPECT_THROW(BilateralBlur(cv::Mat::zeros(4, 4, CV_8U), 5, 0.5, 2.0), core::Error);
  EXPECT_THROW(BilateralBlur(image, 5, 0.0, 2.0), core::Error);
}

// The same values as OpenCV's, border included, on noise with holes and repeated values.
TEST(MedianBlur5, EqualsOpenCvsMedian) {
  std::mt19937 rng(8);
  std::uniform_real_distribution<float> unit(0.f, 1.f);
  for (const cv::Size size : {cv::Size(83, 61), cv::Size(5, 5), cv::Size(17, 3)}) {
    cv::Mat image(size, CV_32F);
    for (int v = 0; v < image.rows; ++v) {
      for (int u = 0; u < image.cols; ++u) {
        const float value = unit(rng);
        image.at<float>(v, u) = value < 0.1f ? 0.f : value < 0.2f ? 1.f : value;
      }
    }
    cv::Mat expected;
    cv::medianBlur(image, expected, 5);
    EXPECT_EQ(cv::countNonZero(MedianBlur5(image) != expected), 0) << size;
  }
  EXPECT_THROW(MedianBlur5(cv::Mat::zeros(4, 4, CV_8U)), core::Error);
}

TEST(FillDepthMultiscale, BadInputsAreErrors) {
  EXPECT_THROW(FillDepthMultiscale(cv::Mat()), core::Error);
  EXPECT_THROW(FillDepthMultiscale(cv::Mat::zeros(4, 4, CV_16U)), core::Error);
  DepthFillOptions options;
  options.medium_limit = 0.5;
  EXPECT_THROW(FillDepthMultiscale(cv::Mat::zeros(4, 4, CV_32F), options), core::Error);
}

}  // namespace
}  // namespace symfm6d::preprocess
