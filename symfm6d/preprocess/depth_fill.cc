#include "symfm6d/preprocess/depth_fill.h"

#include "symfm6d/core/check.h"
#include "symfm6d/core/vector_clones.h"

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

// The bilateral blur's and the median's row loops are compiled for AVX-512 and AVX2 too
// (SYMFM6D_VECTOR_CLONES); on narrower vectors OpenCV's own filters are faster (WideVectors).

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
SYMFM6D_VECTOR_CLONES void AccumulateTap(const float* __restrict row,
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

// The median of 25 values: the comparators (the smaller value to the first) of Batcher's
// odd-even merge sort for 25 values, less those that cannot move the 13th smallest (113 of 140;
// exhaustively checked on all 2^25 inputs of zeros and ones, which suffices for a comparator
// network).
struct Comparator {
  int8_t low, high;
};
constexpr Comparator kMedian25[] = {
    {0, 1},   {2, 3},   {4, 5},   {6, 7},   {8, 9},   {10, 11}, {12, 13}, {14, 15}, {16, 17},
    {18, 19}, {20, 21}, {22, 23}, {0, 2},   {1, 3},   {4, 6},   {5, 7},   {8, 10},  {9, 11},
    {12, 14}, {13, 15}, {16, 18}, {17, 19}, {20, 22}, {21, 23}, {1, 2},   {5, 6},   {9, 10},
    {13, 14}, {17, 18}, {21, 22}, {0, 4},   {1, 5},   {2, 6},   {3, 7},   {8, 12},  {9, 13},
    {10, 14}, {11, 15}, {16, 20}, {17, 21}, {18, 22}, {19, 23}, {2, 4},   {3, 5},   {10, 12},
    {11, 13}, {18, 20}, {19, 21}, {1, 2},   {3, 4},   {5, 6},   {9, 10},  {11, 12}, {13, 14},
    {17, 18}, {19, 20}, {21, 22}, {0, 8},   {1, 9},   {2, 10},  {3, 11},  {4, 12},  {5, 13},
    {6, 14},  {7, 15},  {16, 24}, {4, 8},   {5, 9},   {6, 10},  {7, 11},  {20, 24}, {2, 4},
    {3, 5},   {6, 8},   {7, 9},   {10, 12}, {11, 13}, {18, 20}, {19, 21}, {22, 24}, {1, 2},
    {3, 4},   {5, 6},   {7, 8},   {9, 10},  {11, 12}, {13, 14}, {17, 18}, {19, 20}, {21, 22},
    {23, 24}, {0, 16},  {1, 17},  {2, 18},  {3, 19},  {4, 20},  {5, 21},  {6, 22},  {7, 23},
    {8, 24},  {8, 16},  {9, 17},  {10, 18}, {11, 19}, {12, 20}, {13, 21}, {6, 10},  {7, 11},
    {12, 16}, {13, 17}, {10, 12}, {11, 13}, {11, 12}};

// One row of a 5×5 median: out[u] = the median of padded rows[0..5) at columns u..u + 4 (the
// rows padded by 2 on each side).
SYMFM6D_VECTOR_CLONES void MedianRow5x5(const float* const* rows,
                                        int width,
                                        float* __restrict out) {
  for (int u = 0; u < width; ++u) {
    float p[25];
    for (int dv = 0; dv < 5; ++dv) {
      for (int du = 0; du < 5; ++du) p[dv * 5 + du] = rows[dv][u + du];
    }
#pragma GCC unroll 128
    for (const Comparator& c : kMedian25) {
      const float low = std::min(p[c.low], p[c.high]), high = std::max(p[c.low], p[c.high]);
      p[c.low] = low, p[c.high] = high;
    }
    out[u] = p[12];
  }
}

// Whether the loops above run on AVX2 or wider.
bool WideVectors() {
#ifdef SYMFM6D_WIDE_VECTORS
  static const bool wide = __builtin_cpu_supports("avx2");
  return wide;
#else
  return false;
#endif
}

}  // namespace

cv::Mat MedianBlur5(const cv::Mat& image) {
  SYMFM6D_CHECK(image.type() == CV_32FC1 && !image.empty(),
                "MedianBlur5: expected a non-empty CV_32F image, got type ", image.type());
  if (!WideVectors()) {
    cv::Mat out;
    cv::medianBlur(image, out, 5);
    return out;
  }
  cv::Mat padded;
  cv::copyMakeBorder(image, padded, 2, 2, 2, 2, cv::BORDER_REPLICATE);
  cv::Mat out(image.size(), CV_32F);
  for (int v = 0; v < image.rows; ++v) {
    const float* rows[5];
    for (int dv = 0; dv < 5; ++dv) rows[dv] = padded.ptr<float>(v + dv);
    MedianRow5x5(rows, image.cols, out.ptr<float>(v));
  }
  return out;
}

cv::Mat BilateralBlur(const cv::Mat& image, int diameter, double sigma_colour, double sigma_space) {
  SYMFM6D_CHECK(image.type() == CV_32FC1 && !image.empty(),
                "BilateralBlur: expected a non-empty CV_32F image, got type ", image.type());
  SYMFM6D_CHECK(sigma_colour > 0 && sigma_space > 0, "BilateralBlur: sigmas must be > 0");
  if (!WideVectors()) {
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
  // The element-wise steps between OpenCV's filters run as single passes over the image (each
  // of OpenCV's comparisons, masks and masked copies is a pass of its own).
  const float threshold = static_cast<float>(options.valid_threshold);
  const float max_depth = static_cast<float>(options.max_depth);
  const float near_limit = static_cast<float>(options.near_limit);
  const float medium_limit = static_cast<float>(options.medium_limit);
  const int rows = depth.rows, cols = depth.cols;
  const cv::Size size = depth.size();
  // Invert the valid depths (NaN, negative and infinite ones are missing: 0) so that dilation (a
  // max filter) favours near surfaces, and split them by depth bin.
  cv::Mat inverted(size, CV_32F), far(size, CV_32F), medium(size, CV_32F), near(size, CV_32F);
  for (int v = 0; v < rows; ++v) {
    const float* in = depth.ptr<float>(v);
    float* inv = inverted.ptr<float>(v);
    float *f = far.ptr<float>(v), *m = medium.ptr<float>(v), *n = near.ptr<float>(v);
    for (int u = 0; u < cols; ++u) {
      float d = in[u];
      if (!(d >= 0) || d > std::numeric_limits<float>::max()) d = 0;
      const float value = d > threshold ? max_depth - d : d;
      inv[u] = value;
      f[u] = d > medium_limit ? value : 0.f;
      m[u] = d > near_limit && d <= medium_limit ? value : 0.f;
      n[u] = d > threshold && d <= near_limit ? value : 0.f;
    }
  }
  // Dilate each bin (far to near: 3×3, 5×5, 7×7 crosses); nearer bins win where they reach.
  cv::dilate(far, far, CrossKernel(3));
  cv::dilate(medium, medium, CrossKernel(5));
  cv::dilate(near, near, CrossKernel(7));
  cv::Mat s2(size, CV_32F);
  for (int v = 0; v < rows; ++v) {
    const float *f = far.ptr<float>(v), *m = medium.ptr<float>(v), *n = near.ptr<float>(v);
    const float* inv = inverted.ptr<float>(v);
    float* out = s2.ptr<float>(v);
    for (int u = 0; u < cols; ++u) {
      out[u] = n[u] > threshold ? n[u] : m[u] > threshold ? m[u] : f[u] > threshold ? f[u] : inv[u];
    }
  }

  cv::Mat s3, blurred;
  cv::morphologyEx(s2, s3, cv::MORPH_CLOSE, FullKernel(5));
  blurred = MedianBlur5(s3);
  cv::Mat& s4 = s3;  // Median where valid.
  for (int v = 0; v < rows; ++v) {
    const float* b = blurred.ptr<float>(v);
    float* out = s4.ptr<float>(v);
    for (int u = 0; u < cols; ++u) {
      if (out[u] > threshold) out[u] = b[u];
    }
  }

  // top[u]: the row of column u's first valid pixel (0 if it has none, as numpy's argmax).
  std::vector<int> top(static_cast<size_t>(cols));
  auto find_tops = [&](const cv::Mat& image) {
    for (int u = 0; u < cols; ++u) {
      int row = 0;
      while (row < rows && !(image.at<float>(row, u) > threshold)) ++row;
      top[static_cast<size_t>(u)] = row == rows ? 0 : row;
    }
  };
  // Empty pixels below the top take the 9×9 dilation.
  find_tops(s4);
  cv::Mat dilated;
  cv::dilate(s4, dilated, FullKernel(9));
  cv::Mat& s5 = s4;
  for (int v = 0; v < rows; ++v) {
    const float* dil = dilated.ptr<float>(v);
    float* out = s5.ptr<float>(v);
    for (int u = 0; u < cols; ++u) {
      if (out[u] <= threshold && v >= top[static_cast<size_t>(u)]) out[u] = dil[u];
    }
  }

  // Above each column's new top: extrapolated, or outside the image's mask (top stays).
  find_tops(s5);
  cv::Mat& s7 = s5;
  if (options.extrapolate) {
    for (int u = 0; u < cols; ++u) {
      const int first = top[static_cast<size_t>(u)];
      for (int v = 0; v < first; ++v) s7.at<float>(v, u) = s7.at<float>(first, u);
      top[static_cast<size_t>(u)] = 0;
    }
  }
  // Up to six 5×5 dilations into the pixels still empty below the top.
  for (int i = 0; i < 6; ++i) {
    bool any_empty = false;
    for (int v = 0; v < rows && !any_empty; ++v) {
      const float* row = s7.ptr<float>(v);
      for (int u = 0; u < cols; ++u) {
        if (row[u] < threshold && v >= top[static_cast<size_t>(u)]) {
          any_empty = true;
          break;
        }
      }
    }
    if (!any_empty) break;  // Nothing left to fill: the rest would be no-ops.
    cv::dilate(s7, dilated, FullKernel(5));
    for (int v = 0; v < rows; ++v) {
      const float* dil = dilated.ptr<float>(v);
      float* out = s7.ptr<float>(v);
      for (int u = 0; u < cols; ++u) {
        if (out[u] < threshold && v >= top[static_cast<size_t>(u)]) out[u] = dil[u];
      }
    }
  }
  // A 5×5 median and the bilateral blur where valid (below the top), then invert back.
  blurred = MedianBlur5(s7);
  cv::Mat valid(size, CV_8U);
  for (int v = 0; v < rows; ++v) {
    const float* b = blurred.ptr<float>(v);
    float* out = s7.ptr<float>(v);
    uint8_t* ok = valid.ptr<uint8_t>(v);
    for (int u = 0; u < cols; ++u) {
      ok[u] = out[u] > threshold && v >= top[static_cast<size_t>(u)];
      if (ok[u]) out[u] = b[u];
    }
  }
  double low = 0, high = 0;
  cv::minMaxLoc(s7, &low, &high);
  // A constant image is its own bilateral blur (and OpenCV 4.6 crashes on one).
  const bool bilateral = options.bilateral && high > low;
  if (bilateral) blurred = BilateralBlur(s7, 5, 0.5, 2.0);
  cv::Mat out(size, CV_32F);
  for (int v = 0; v < rows; ++v) {
    const float* b = blurred.ptr<float>(v);
    const float* in = s7.ptr<float>(v);
    const uint8_t* ok = valid.ptr<uint8_t>(v);
    float* o = out.ptr<float>(v);
    for (int u = 0; u < cols; ++u) {
      const float value = bilateral && ok[u] ? b[u] : in[u];
      o[u] = value > threshold ? max_depth - value : value;
    }
  }
  return out;
}

}  // namespace symfm6d::preprocess
