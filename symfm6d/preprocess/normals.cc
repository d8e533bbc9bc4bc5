#include "symfm6d/preprocess/normals.h"

#include "symfm6d/core/check.h"

#include <opencv2/imgproc.hpp>

#include <cmath>

namespace symfm6d::preprocess {

void NormalOptions::Check() const {
  SYMFM6D_CHECK(radius >= 1, "NormalOptions.radius must be >= 1, got ", radius);
  SYMFM6D_CHECK(max_depth_mm > 0, "NormalOptions.max_depth_mm must be > 0");
  SYMFM6D_CHECK(max_difference_mm > 0, "NormalOptions.max_difference_mm must be > 0");
}

cv::Mat ComputeNormals(const cv::Mat& depth_mm,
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
  cv::Mat depth;
  depth_mm.convertTo(depth, CV_32F);
  cv::Mat normals(depth.size(), CV_32FC3, cv::Scalar(0, 0, 0));
  const int r = options.radius;
  const int offsets[8][2] = {{-r, 0}, {r, 0}, {0, -r}, {0, r}, {-r, -r}, {r, -r}, {-r, r}, {r, r}};
  const double fx = camera.fx, fy = camera.fy, cx = camera.cx, cy = camera.cy;
  for (int v = r; v < depth.rows - r; ++v) {
    for (int u = r; u < depth.cols - r; ++u) {
      const double z = depth.at<float>(v, u);
      if (!(z > 0) || z >= options.max_depth_mm) continue;
      // Least squares Δz ≈ a·du + b·dv over the usable samples.
      double suu = 0, suv = 0, svv = 0, suz = 0, svz = 0;
      int used = 0;
      for (const auto& o : offsets) {
        const double zn = depth.at<float>(v + o[1], u + o[0]);
        if (!(zn > 0) || std::abs(zn - z) >= options.max_difference_mm) continue;
        const double du = o[0], dv = o[1], dz = zn - z;
        suu += du * du;
        suv += du * dv;
        svv += dv * dv;
        suz += du * dz;
        svz += dv * dz;
        ++used;
      }
      const double det = suu * svv - suv * suv;
      if (used < 2 || std::abs(det) < 1e-9) continue;
      const double a = (svv * suz - suv * svz) / det;  // ∂z/∂u, mm per pixel.
      const double b = (suu * svz - suv * suz) / det;  // ∂z/∂v.
      double n[3];
      if (options.reference_approximation) {
        n[0] = fx * a;
        n[1] = fy * b;
        n[2] = -z;
      } else {
        // Tangents of P(u, v) = ((u − cx)·z/fx, (v − cy)·z/fy, z).
        const double tu[3] = {(z + (u - cx) * a) / fx, (v - cy) * a / fy, a};
        const double tv[3] = {(u - cx) * b / fx, (z + (v - cy) * b) / fy, b};
        n[0] = tu[1] * tv[2] - tu[2] * tv[1];
        n[1] = tu[2] * tv[0] - tu[0] * tv[2];
        n[2] = tu[0] * tv[1] - tu[1] * tv[0];
        const double point[3] = {(u - cx) * z / fx, (v - cy) * z / fy, z};
        if (n[0] * point[0] + n[1] * point[1] + n[2] * point[2] > 0) {  // Face the camera.
          n[0] = -n[0];
          n[1] = -n[1];
          n[2] = -n[2];
        }
      }
      const double norm = std::sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
      if (!(norm > 0)) continue;
      normals.at<cv::Vec3f>(v, u) =
          cv::Vec3f(static_cast<float>(n[0] / norm), static_cast<float>(n[1] / norm),
                    static_cast<float>(n[2] / norm));
    }
  }
  if (options.median) {
    cv::Mat filtered;
    cv::medianBlur(normals, filtered, 3);
    return filtered;
  }
  return normals;
}

}  // namespace symfm6d::preprocess
