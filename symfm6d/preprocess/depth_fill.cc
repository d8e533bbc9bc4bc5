#include "symfm6d/preprocess/depth_fill.h"

#include "symfm6d/core/check.h"

#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>

namespace symfm6d::preprocess {
namespace {

cv::Mat CrossKernel(int size) {
  cv::Mat kernel = cv::Mat::zeros(size, size, CV_8U);
  kernel.row(size / 2).setTo(1);
  kernel.col(size / 2).setTo(1);
  return kernel;
}

cv::Mat FullKernel(int size) { return cv::Mat::ones(size, size, CV_8U); }

// dst[mask] = src[mask].
void CopyWhere(const cv::Mat& src, const cv::Mat& mask, cv::Mat* dst) { src.copyTo(*dst, mask); }

// Pixels above the first valid pixel of their column are outside the top mask (0).
cv::Mat TopMask(const cv::Mat& image, float threshold) {
  cv::Mat mask(image.size(), CV_8U, cv::Scalar(1));
  for (int col = 0; col < image.cols; ++col) {
    int top = 0;
    while (top < image.rows && !(image.at<float>(top, col) > threshold)) ++top;
    if (top == image.rows) top = 0;  // No valid pixel: numpy's argmax gives 0.
    for (int row = 0; row < top; ++row) mask.at<uint8_t>(row, col) = 0;
  }
  return mask;
}

// exp(x) for x <= 0, within 2e-7 relative (0 below -87), written so that loops over it
// vectorise: t = x·log2(e) is rounded to an integer n (truncating 1/2 − t >= 1/2, so no call to
// floor), then exp(x) = 2^n · exp((t − n)·ln 2), the latter a degree-6 Taylor series on
// |t − n| <= 1/2.
inline float ExpNonPositive(float x) {
  x = std::max(x, -87.0f);
  const float t = x * 1.44269504f;
  const int32_t n = -static_cast<int32_t>(0.5f - t);
  const float r = (t - static_cast<float>(n)) * 0.693147181f;
  const float p =
      1 + r * (1 + r * (0.5f + r * (1.0f / 6 + r * (1.0f / 24 + r * (1.0f / 120 + r / 720)))));
  const uint32_t bits = static_cast<uint32_t>(n + 127) << 23;
  float scale;
  std::memcpy(&scale, &bits, sizeof scale);
  return p * scale;
}

// One tap of a bilateral blur over a row: weights[u] and sums[u] accumulate the tap's weight and
// weighted value at every pixel u of `centre` (its neighbour under the tap is row[u]).
// Compiled for AVX-512 and AVX2 too, chosen when the program loads: 4-wide SSE2 is slower than
// OpenCV's own filter, which BilateralBlur then uses instead.
#if defined(__GNUC__) && defined(__x86_64__) && defined(__linux__)
#define SYMFM6D_WIDE_VECTORS 1
__attribute__((target_clones("avx512f", "avx2", "default")))
#endif
void AccumulateTap(
    const float* __restrict row,
    const float* __restrict centre,
    int width,
    float space_weight,
    float colour_coefficient,
    float* __restrict weights,
    float* __restrict sums) {
  for (int u = 0; u < width; ++u) {
    const float value = row[u], difference = value - centre[u];
    const float weight =
        space_weight * ExpNonPositive(difference * difference * colour_coefficient);
    weights[u] += weight;
    sums[u] += weight * value;
  }
}

}  // namespace

cv::Mat BilateralBlur(const cv::Mat& image, int diameter, double sigma_colour, double sigma_space) {
  SYMFM6D_CHECK(image.type() == CV_32FC1 && !image.empty(),
                "BilateralBlur: expected a non-empty CV_32F image, got type ", image.type());
  SYMFM6D_CHECK(sigma_colour > 0 && sigma_space > 0, "BilateralBlur: sigmas must be > 0");
#ifdef SYMFM6D_WIDE_VECTORS
  static const bool wide = __builtin_cpu_supports("avx2");
#else
  constexpr bool wide = false;
#endif
  if (!wide) {
    cv::Mat out;
    cv::bilateralFilter(image, out, diameter, sigma_colour, sigma_space);
    return out;
  }
  const int radius = std::max(diameter / 2, 1);
  cv::Mat padded;
  cv::copyMakeBorder(image, padded, radius, radius, radius, radius, cv::BORDER_REFLECT_101);
  const float colour_coefficient = static_cast<float>(-0.5 / (sigma_colour * sigma_colour));
  // The taps within the radius, in OpenCV's order, with their spatial weights.
  struct Tap {
    int dv, du;
    float weight;
  };
  std::vector<Tap> taps;
  for (int dv = -radius; dv <= radius; ++dv) {
    for (int du = -radius; du <= radius; ++du) {
      const double r = std::sqrt(static_cast<double>(dv * dv + du * du));
      if (r > radius) continue;
      taps.push_back(
          {dv, du, static_cast<float>(std::exp(r * r * -0.5 / (sigma_space * sigma_space)))});
    }
  }
  cv::Mat out(image.size(), CV_32F);
  const int width = image.cols;
  std::vector<float> sum(static_cast<size_t>(width)), weights(static_cast<size_t>(width));
  for (int v = 0; v < image.rows; ++v) {
    const float* centre = padded.ptr<float>(v + radius) + radius;
    std::fill(sum.begin(), sum.end(), 0.0f);
    std::fill(weights.begin(), weights.end(), 0.0f);
    for (const Tap& tap : taps) {
      AccumulateTap(padded.ptr<float>(v + radius + tap.dv) + radius + tap.du, centre, width,
                    tap.weight, colour_coefficient, weights.data(), sum.data());
    }
    float* destination = out.ptr<float>(v);
    for (int u = 0; u < width; ++u)
      destination[u] = sum[static_cast<size_t>(u)] / weights[static_cast<size_t>(u)];
  }
  return out;
}

void DepthFillOptions::Check() const {
  SYMFM6D_CHECK(max_depth > 0, "DepthFillOptions.max_depth must be > 0");
  SYMFM6D_CHECK(near_limit > 0 && medium_limit > near_limit,
                "DepthFillOptions: need 0 < near_limit < medium_limit");
  SYMFM6D_CHECK(valid_threshold >= 0, "DepthFillOptions.valid_threshold must be >= 0");
}

cv::Mat FillDepthMultiscale(const cv::Mat& depth, const DepthFillOptions& options) {
  options.Check();
  SYMFM6D_CHECK(!depth.empty(), "FillDepthMultiscale: empty depth image");
  SYMFM6D_CHECK(depth.type() == CV_32FC1,
                "FillDepthMultiscale: expected a CV_32F depth image, got type ", depth.type());
  const float threshold = static_cast<float>(options.valid_threshold);
  const float max_depth = static_cast<float>(options.max_depth);
  cv::Mat d = depth.clone();
  cv::patchNaNs(d, 0.0);  // NaN → missing.
  d.setTo(0.f, d < 0.f);
  d.setTo(0.f, d > std::numeric_limits<float>::max());  // +inf → missing.

  const cv::Mat near = (d > threshold) & (d <= options.near_limit);
  const cv::Mat medium = (d > options.near_limit) & (d <= options.medium_limit);
  const cv::Mat far = d > options.medium_limit;

  // Invert the valid depths so that dilation (a max filter) favours near surfaces.
  cv::Mat inverted = d.clone();
  cv::Mat inverted_values = max_depth - d;
  CopyWhere(inverted_values, d > threshold, &inverted);

  cv::Mat dilated_far, dilated_medium, dilated_near, zeros = cv::Mat::zeros(d.size(), CV_32F);
  cv::Mat masked;
  zeros.copyTo(masked);
  inverted.copyTo(masked, far);
  cv::dilate(masked, dilated_far, CrossKernel(3));
  zeros.copyTo(masked);
  inverted.copyTo(masked, medium);
  cv::dilate(masked, dilated_medium, CrossKernel(5));
  zeros.copyTo(masked);
  inverted.copyTo(masked, near);
  cv::dilate(masked, dilated_near, CrossKernel(7));

  cv::Mat s2 = inverted.clone();
  CopyWhere(dilated_far, dilated_far > threshold, &s2);
  CopyWhere(dilated_medium, dilated_medium > threshold, &s2);
  CopyWhere(dilated_near, dilated_near > threshold, &s2);

  cv::Mat s3;
  cv::morphologyEx(s2, s3, cv::MORPH_CLOSE, FullKernel(5));

  cv::Mat s4 = s3.clone(), blurred;
  cv::medianBlur(s3, blurred, 5);
  CopyWhere(blurred, s3 > threshold, &s4);

  cv::Mat top_mask = TopMask(s4, threshold);
  cv::Mat empty = (s4 <= threshold) & (top_mask > 0);
  cv::Mat dilated;
  cv::dilate(s4, dilated, FullKernel(9));
  cv::Mat s5 = s4.clone();
  CopyWhere(dilated, empty, &s5);

  cv::Mat s6 = s5.clone();
  top_mask = cv::Mat(d.size(), CV_8U, cv::Scalar(1));
  for (int col = 0; col < s5.cols; ++col) {
    int top = 0;
    while (top < s5.rows && !(s5.at<float>(top, col) > threshold)) ++top;
    if (top == s5.rows) top = 0;
    for (int row = 0; row < top; ++row) {
      if (options.extrapolate) {
        s6.at<float>(row, col) = s5.at<float>(top, col);
      } else {
        top_mask.at<uint8_t>(row, col) = 0;
      }
    }
  }

  cv::Mat s7 = s6.clone();
  for (int i = 0; i < 6; ++i) {
    empty = (s7 < threshold) & (top_mask > 0);
    if (cv::countNonZero(empty) == 0) break;  // Nothing left to fill: the rest would be no-ops.
    cv::dilate(s7, dilated, FullKernel(5));
    CopyWhere(dilated, empty, &s7);
  }
  cv::medianBlur(s7, blurred, 5);
  const cv::Mat valid = (s7 > threshold) & (top_mask > 0);
  CopyWhere(blurred, valid, &s7);
  double low = 0, high = 0;
  cv::minMaxLoc(s7, &low, &high);
  // A constant image is its own bilateral blur (and OpenCV 4.6 crashes on one).
  if (options.bilateral && high > low) {
    blurred = BilateralBlur(s7, 5, 0.5, 2.0);
    CopyWhere(blurred, valid, &s7);
  }

  cv::Mat out = s7.clone();
  inverted_values = max_depth - s7;
  CopyWhere(inverted_values, s7 > threshold, &out);
  return out;
}

}  // namespace symfm6d::preprocess
