// Surface normals from a depth image: our implementation of the normalSpeed algorithm the
// references use (docs/method.md §2): per pixel, a least-squares plane through the depth
// differences to 8 samples at ±radius pixels, a 3×3 median per channel.
#pragma once

#include "symfm6d/geometry/camera.h"

#include <Eigen/Core>
#include <opencv2/core.hpp>

#include <cstdint>
#include <vector>

namespace symfm6d::preprocess {

struct NormalOptions {
  int radius = 5;                 ///< Pixels to the 8 samples (and the zero border).
  double max_depth_mm = 2000;     ///< Pixels at or beyond this depth get a zero normal.
  double max_difference_mm = 20;  ///< Samples whose depth differs more are not used.
  /// true: normalSpeed's n = (fx·∂z/∂u, fy·∂z/∂v, −z), which neglects the ray direction (exact only
  /// at the principal point). false: the exact cross product of the back-projected tangents.
  bool reference_approximation = true;
  bool median = true;  ///< 3×3 median per channel, as normalSpeed.
  void Check() const;
};

/// depth_mm: CV_16U or CV_32F depth in millimetres, 0 = missing. Returns CV_32FC3 unit normals in
/// the camera frame pointing towards the camera (n_z < 0 for a surface facing it), zero where no
/// normal could be fitted (missing depth, too few samples, depth beyond max_depth_mm, border).
/// Throws when the image and the camera sizes disagree.
cv::Mat ComputeNormals(const cv::Mat& depth_mm,
                       const geometry::PinholeCamera& camera,
                       const NormalOptions& options = {});

/// The same normals at the given pixels only (row-major indices y·W + x), exactly the values
/// ComputeNormals gives there, including the 3×3 median (with OpenCV's replicated border). Costs
/// 9 plane fits per pixel instead of one per image pixel: the samplers need 12,800 of 307,200.
/// Returns [pixels.size()] normals. Throws as ComputeNormals, and on a pixel outside the image.
std::vector<Eigen::Vector3f> ComputeNormalsAt(const cv::Mat& depth_mm,
                                              const geometry::PinholeCamera& camera,
                                              const std::vector<int32_t>& pixels,
                                              const NormalOptions& options = {});

}  // namespace symfm6d::preprocess
