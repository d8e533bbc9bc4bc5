#include "symfm6d/preprocess/augment.h"

#include "symfm6d/core/check.h"

#include <gtest/gtest.h>
#include <opencv2/imgproc.hpp>

#include <cmath>

namespace symfm6d::preprocess {
namespace {

// A smooth, moderately saturated RGB test image.
cv::Mat TestImage() {
  cv::Mat rgb(48, 64, CV_8UC3);
  for (int r = 0; r < rgb.rows; ++r) {
    for (int c = 0; c < rgb.cols; ++c) {
      rgb.at<cv::Vec3b>(r, c) = cv::Vec3b(static_cast<uint8_t>(60 + 2 * c),
                                          static_cast<uint8_t>(80 + r), static_cast<uint8_t>(100));
    }
  }
  return rgb;
}

cv::Mat TestDepth() {
  cv::Mat depth(48, 64, CV_32FC1, cv::Scalar(0.8f));
  depth(cv::Rect(10, 10, 8, 8)).setTo(0.f);
  depth.col(0).setTo(0.f);
  depth(cv::Rect(40, 0, 24, 48)).setTo(2.5f);
  return depth;
}

bool Identical(const cv::Mat& a, const cv::Mat& b) {
  return a.size() == b.size() && a.type() == b.type() && cv::norm(a, b, cv::NORM_INF) == 0;
}

double MeanSaturation(const cv::Mat& rgb) {
  cv::Mat hsv;
  cv::cvtColor(rgb, hsv, cv::COLOR_RGB2HSV);
  return cv::mean(hsv)[1];
}

TEST(AugmentRgb, DeterministicForASeed) {
  const AugmentOptions options;
  cv::Mat a = TestImage(), b = TestImage(), c = TestImage();
  std::mt19937_64 rng_a(7), rng_b(7), rng_c(8);
  AugmentRgb(a, options, rng_a);
  AugmentRgb(b, options, rng_b);
  AugmentRgb(c, options, rng_c);
  EXPECT_TRUE(Identical(a, b));
  EXPECT_FALSE(Identical(a, c));
  EXPECT_FALSE(Identical(a, TestImage()));
}

TEST(AugmentRgb, KeepsTypeAndSize) {
  for (uint64_t seed = 0; seed < 20; ++seed) {  // Covers the optional blur / sharpen branches.
    cv::Mat rgb = TestImage();
    std::mt19937_64 rng(seed);
    AugmentRgb(rgb, AugmentOptions{}, rng);
    ASSERT_EQ(rgb.type(), CV_8UC3);
    ASSERT_EQ(rgb.size(), TestImage().size());
  }
}

TEST(AugmentRgb, DisabledOptionsLeaveTheImageUntouched) {
  AugmentOptions options;
  options.color_jitter = false;
  options.rgb_noise = false;
  cv::Mat rgb = TestImage();
  std::mt19937_64 rng(3);
  const std::mt19937_64 before = rng;
  AugmentRgb(rgb, options, rng);
  EXPECT_TRUE(Identical(rgb, TestImage()));
  EXPECT_TRUE(rng == before);

  // Jitter with all amounts zero is the identity, too.
  options.color_jitter = true;
  options.brightness = options.contrast = options.saturation = options.hue = 0;
  AugmentRgb(rgb, options, rng);
  EXPECT_TRUE(Identical(rgb, TestImage()));
}

TEST(AugmentRgb, JitterOnlyChangesTheImageWithinItsRange) {
  AugmentOptions options;
  options.rgb_noise = false;
  options.hue = 0;
  options.contrast = options.saturation = 0;
  options.brightness = 0.2;
  const double mean_before = cv::mean(TestImage())[0];
  for (uint64_t seed = 0; seed < 10; ++seed) {
    cv::Mat rgb = TestImage();
    std::mt19937_64 rng(seed);
    AugmentRgb(rgb, options, rng);
    const double ratio = cv::mean(rgb)[0] / mean_before;
    EXPECT_GE(ratio, 0.8 - 0.02);
    EXPECT_LE(ratio, 1.2 + 0.02);
  }
}

TEST(AugmentRgb, HsvScalingRaisesMeanSaturation) {
  AugmentOptions options;
  options.color_jitter = false;  // rgb_add_noise only: S × U[1.25, 1.45] always.
  const double before = MeanSaturation(TestImage());
  for (uint64_t seed = 0; seed < 10; ++seed) {
    cv::Mat rgb = TestImage();
    std::mt19937_64 rng(seed);
    AugmentRgb(rgb, options, rng);
    EXPECT_GT(MeanSaturation(rgb), 1.1 * before) << "seed " << seed;
  }
}

TEST(AugmentRgb, RejectsOtherTypes) {
  cv::Mat grey(8, 8, CV_8UC1, cv::Scalar(3));
  std::mt19937_64 rng(0);
  EXPECT_THROW(AugmentRgb(grey, AugmentOptions{}, rng), core::Error);
}

TEST(AugmentDepth, NoiseKeepsZerosAndScalesWithDepth) {
  AugmentOptions options;
  options.depth_sigma_per_m2 = 0.01;
  cv::Mat depth = TestDepth();
  const cv::Mat original = depth.clone();
  std::mt19937_64 rng(5);
  AugmentDepth(depth, options, rng);
  ASSERT_EQ(depth.type(), CV_32FC1);
  ASSERT_EQ(depth.size(), original.size());
  double near_sq = 0, far_sq = 0;
  int near_n = 0, far_n = 0;
  for (int r = 0; r < depth.rows; ++r) {
    for (int c = 0; c < depth.cols; ++c) {
      const float z0 = original.at<float>(r, c), z = depth.at<float>(r, c);
      if (z0 == 0.f) {
        ASSERT_EQ(z, 0.f) << r << "," << c;
        continue;
      }
      ASSERT_GT(z, 0.f);
      const double d = z - z0;
      if (z0 < 1.f) {
        near_sq += d * d;
        ++near_n;
      } else {
        far_sq += d * d;
        ++far_n;
      }
    }
  }
  const double near_sigma = std::sqrt(near_sq / near_n), far_sigma = std::sqrt(far_sq / far_n);
  EXPECT_NEAR(near_sigma, 0.01 * 0.8 * 0.8, 0.2 * 0.01 * 0.8 * 0.8);
  EXPECT_NEAR(far_sigma, 0.01 * 2.5 * 2.5, 0.2 * 0.01 * 2.5 * 2.5);

  cv::Mat again = original.clone();
  std::mt19937_64 same(5);
  AugmentDepth(again, options, same);
  EXPECT_TRUE(Identical(again, depth));
}

TEST(AugmentDepth, OffByDefault) {
  cv::Mat depth = TestDepth();
  std::mt19937_64 rng(1);
  AugmentDepth(depth, AugmentOptions{}, rng);
  EXPECT_TRUE(Identical(depth, TestDepth()));
}

TEST(AugmentOptions, CheckRejectsNegativeValues) {
  EXPECT_NO_THROW(AugmentOptions{}.Check());
  const char* keys[] = {"brightness", "contrast", "saturation", "hue", "depth_sigma_per_m2"};
  for (int i = 0; i < 5; ++i) {
    AugmentOptions options;
    double* fields[] = {&options.brightness, &options.contrast, &options.saturation, &options.hue,
                        &options.depth_sigma_per_m2};
    *fields[i] = -0.1;
    try {
      options.Check();
      ADD_FAILURE() << keys[i] << " accepted";
    } catch (const core::Error& error) {
      EXPECT_NE(std::string(error.what()).find(keys[i]), std::string::npos) << error.what();
    }
  }
  AugmentOptions big_hue;
  big_hue.hue = 0.7;
  EXPECT_THROW(big_hue.Check(), core::Error);
  cv::Mat rgb = TestImage();
  std::mt19937_64 rng(0);
  AugmentOptions bad;
  bad.contrast = -1;
  EXPECT_THROW(AugmentRgb(rgb, bad, rng), core::Error);
}

}  // namespace
}  // namespace symfm6d::preprocess
