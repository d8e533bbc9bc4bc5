// Depth hole filling: our implementation of ip_basic's fill_in_multiscale (Ku et al., "In Defense
// of Classical Image Processing"), with the parameters the references use for YCB-Video
// (docs/method.md §2).
#pragma once

#include <opencv2/core.hpp>

namespace symfm6d::preprocess {

struct DepthFillOptions {
  double max_depth = 3.0;        ///< Metres; depths are inverted as max_depth − d while filling.
  double near_limit = 1.0;       ///< Metres: ≤ near_limit dilates with a 7×7 cross.
  double medium_limit = 2.0;     ///< Metres: (near, medium] a 5×5 cross, beyond a 3×3 cross.
  double valid_threshold = 0.1;  ///< Values ≤ this (metres, also after inversion) are empty.
  bool extrapolate = false;      ///< Extend the top valid pixel of each column upwards.
  bool bilateral = true;         ///< Final bilateral blur (d = 5, σ_colour 0.5, σ_space 2.0).
  void Check() const;
};

/// Fills the holes of a depth image. depth: CV_32F, metres, 0 = missing (NaN and negative values
/// count as missing). Returns a CV_32F image of the same size. Steps: invert, dilate by depth bins
/// (far to near), close with a full 5×5 kernel, 5×5 median, dilate empty pixels below the top mask
/// with a full 9×9 kernel, six masked 5×5 dilations, 5×5 median, bilateral blur, invert back.
/// Throws on an empty image or a wrong type.
cv::Mat FillDepthMultiscale(const cv::Mat& depth, const DepthFillOptions& options = {});

/// cv::bilateralFilter of a CV_32F image (the taps within diameter/2, BORDER_REFLECT_101), with
/// the colour weights exp(−Δ²/2σ²) computed rather than read from OpenCV's interpolated table,
/// in loops vectorised for AVX2 and AVX-512: 2.4× faster than OpenCV's on one core of this
/// project's machine (AVX-512), and within 1e-6 of it. CPUs without AVX2 get cv::bilateralFilter
/// itself. Throws on another type or non-positive sigmas.
cv::Mat BilateralBlur(const cv::Mat& image, int diameter, double sigma_colour, double sigma_space);

/// cv::medianBlur(image, 5) of a CV_32F image (BORDER_REPLICATE), the same values, through a
/// 113-comparator median network vectorised for AVX-512 and AVX2: 0.6 against 1.4 ms per
/// 640×480 image on this project's machine. CPUs without AVX2 get cv::medianBlur itself. Throws
/// on another type.
cv::Mat MedianBlur5(const cv::Mat& image);

}  // namespace symfm6d::preprocess
