#include "symfm6d/preprocess/normals.h"

#include "symfm6d/core/check.h"

#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>

namespace symfm6d::preprocess {
namespace {

// The unnormalised-plane normal of one pixel, as normalSpeed computes it (zero when none fits).
// `depth` is CV_32F millimetres.
class PixelNormals {
 public:
  PixelNormals(const cv::Mat& depth,
               const geometry::PinholeCamera& camera,
               const NormalOptions& options)
      : depth_(depth),
        options_(options),
        r_(options.radius),
        fx_(camera.fx),
        fy_(camera.fy),
        cx_(camera.cx),
        cy_(camera.cy) {}

  cv::Vec3f At(int u, int v) const {
    const int r = r_;
    if (v < r || v >= depth_.rows - r || u < r || u >= depth_.cols - r) return {0, 0, 0};
    const double z = depth_.at<float>(v, u);
    if (!(z > 0) || z >= options_.max_depth_mm) return {0, 0, 0};
    const int offsets[8][2] = {{-r, 0},  {r, 0},  {0, -r}, {0, r},
                               {-r, -r}, {r, -r}, {-r, r}, {r, r}};
    // Least squares Δz ≈ a·du + b·dv over the usable samples.
    double suu = 0, suv = 0, svv = 0, suz = 0, svz = 0;
    int used = 0;
    for (const auto& o : offsets) {
      const double zn = depth_.at<float>(v + o[1], u + o[0]);
      if (!(zn > 0) || std::abs(zn - z) >= options_.max_difference_mm) continue;
      const double du = o[0], dv = o[1], dz = zn - z;
      suu += du * du;
      suv += du * dv;
      svv += dv * dv;
      suz += du * dz;
      svz += dv * dz;
      ++used;
    }
    const double det = suu * svv - suv * suv;
    if (used < 2 || std::abs(det) < 1e-9) return {0, 0, 0};
    const double a = (svv * suz - suv * svz) / det;  // ∂z/∂u, mm per pixel.
    const double b = (suu * svz - suv * suz) / det;  // ∂z/∂v.
    double n[3];
    if (options_.reference_approximation) {
      n[0] = fx_ * a;
      n[1] = fy_ * b;
      n[2] = -z;
    } else {
      // Tangents of P(u, v) = ((u − cx)·z/fx, (v − cy)·z/fy, z).
      const double tu[3] = {(z + (u - cx_) * a) / fx_, (v - cy_) * a / fy_, a};
      const double tv[3] = {(u - cx_) * b / fx_, (z + (v - cy_) * b) / fy_, b};
      n[0] = tu[1] * tv[2] - tu[2] * tv[1];
      n[1] = tu[2] * tv[0] - tu[0] * tv[2];
      n[2] = tu[0] * tv[1] - tu[1] * tv[0];
      const double point[3] = {(u - cx_) * z / fx_, (v - cy_) * z / fy_, z};
      if (n[0] * point[0] + n[1] * point[1] + n[2] * point[2] > 0) {  // Face the camera.
        n[0] = -n[0];
        n[1] = -n[1];
        n[2] = -n[2];
      }
    }
    const double norm = std::sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
    if (!(norm > 0)) return {0, 0, 0};
    return {static_cast<float>(n[0] / norm), static_cast<float>(n[1] / norm),
            static_cast<float>(n[2] / norm)};
  }

 private:
  const cv::Mat& depth_;
  const NormalOptions& options_;
  const int r_;
  const double fx_, fy_, cx_, cy_;
};

// The median of 9 values without a branch: Paeth's 19-comparator network (Graphics Gems, 1990).
float Median9(float* p) {
  auto sort = [p](int a, int b) {
    const float low = std::min(p[a], p[b]), high = std::max(p[a], p[b]);
    p[a] = low, p[b] = high;
  };
  sort(1, 2), sort(4, 5), sort(7, 8), sort(0, 1), sort(3, 4), sort(6, 7), sort(1, 2);
  sort(4, 5), sort(7, 8), sort(0, 3), sort(5, 8), sort(4, 7), sort(3, 6), sort(1, 4);
  sort(2, 5), sort(4, 7), sort(4, 2), sort(6, 4), sort(4, 2);
  return p[4];
}

cv::Mat FloatDepth(const cv::Mat& depth_mm,
                   const geometry::PinholeCamera& camera,
                   const NormalOptions& options) {
  options.Check();
  camera.Check("ComputeNormals camera");
  SYMFM6D_CHECK(!depth_mm.empty(), "ComputeNormals: empty depth image");
  SYMFM6D_CHECK(depth_mm.type() == CV_16UC1 || depth_mm.type() == CV_32FC1,
                "ComputeNormals: depth must be CV_16U or CV_32F millimetres");
  SYMFM6D_CHECK(depth_mm.cols == camera.width && depth_mm.rows == camera.height,
                "ComputeNormals: depth is ", depth_mm.cols, "x", depth_mm.rows,
                " but the camera is ", camera.width, "x", camera.height);
  if (depth_mm.type() == CV_32FC1) return depth_mm;
  cv::Mat depth;
  depth_mm.convertTo(depth, CV_32F);
  return depth;
}

}  // namespace

void NormalOptions::Check() const {
  SYMFM6D_CHECK(radius >= 1, "NormalOptions.radius must be >= 1, got ", radius);
  SYMFM6D_CHECK(max_depth_mm > 0, "NormalOptions.max_depth_mm must be > 0");
  SYMFM6D_CHECK(max_difference_mm > 0, "NormalOptions.max_difference_mm must be > 0");
}

cv::Mat ComputeNormals(const cv::Mat& depth_mm,
                       const geometry::PinholeCamera& camera,
                       const NormalOptions& options) {
  const cv::Mat depth = FloatDepth(depth_mm, camera, options);
  const PixelNormals fit(depth, camera, options);
  cv::Mat normals(depth.size(), CV_32FC3);
  for (int v = 0; v < depth.rows; ++v) {
    for (int u = 0; u < depth.cols; ++u) normals.at<cv::Vec3f>(v, u) = fit.At(u, v);
  }
  if (options.median) {
    cv::Mat filtered;
    cv::medianBlur(normals, filtered, 3);
    return filtered;
  }
  return normals;
}

std::vector<Eigen::Vector3f> ComputeNormalsAt(const cv::Mat& depth_mm,
                                              const geometry::PinholeCamera& camera,
                                              const std::vector<int32_t>& pixels,
                                              const NormalOptions& options) {
  const cv::Mat depth = FloatDepth(depth_mm, camera, options);
  const PixelNormals fit(depth, camera, options);
  const int width = depth.cols, height = depth.rows;
  std::vector<Eigen::Vector3f> out(pixels.size());
  for (size_t i = 0; i < pixels.size(); ++i) {
    const int32_t p = pixels[i];
    SYMFM6D_CHECK(p >= 0 && p < width * height, "ComputeNormalsAt: pixel ", p, " is outside the ",
                  width, "x", height, " image");
    const int u = p % width, v = p / width;
    if (!options.median) {
      const cv::Vec3f n = fit.At(u, v);
      out[i] = Eigen::Vector3f(n[0], n[1], n[2]);
      continue;
    }
    // medianBlur(3) per channel with BORDER_REPLICATE: neighbours clamped into the image.
    float channel[3][9];
    int j = 0;
    for (int dv = -1; dv <= 1; ++dv) {
      for (int du = -1; du <= 1; ++du, ++j) {
        const cv::Vec3f n =
            fit.At(std::clamp(u + du, 0, width - 1), std::clamp(v + dv, 0, height - 1));
        for (int c = 0; c < 3; ++c) channel[c][j] = n[c];
      }
    }
    for (int c = 0; c < 3; ++c) out[i][c] = Median9(channel[c]);
  }
  return out;
}

}  // namespace symfm6d::preprocess
