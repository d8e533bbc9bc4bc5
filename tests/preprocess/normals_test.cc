#include "symfm6d/preprocess/normals.h"

#include "symfm6d/core/check.h"

#include <Eigen/Core>
#include <gtest/gtest.h>

#include <cmath>

namespace symfm6d::preprocess {
namespace {

geometry::PinholeCamera Camera() { return {300.0, 300.0, 79.5, 59.5, 160, 120}; }

Eigen::Vector3d Ray(const geometry::PinholeCamera& c, int u, int v) {
  return {(u - c.cx) / c.fx, (v - c.cy) / c.fy, 1.0};
}

// Depth in mm of the plane n·P = offset (metres).
cv::Mat PlaneDepth(const geometry::PinholeCamera& c, const Eigen::Vector3d& n, double offset) {
  cv::Mat depth(c.height, c.width, CV_32F);
  for (int v = 0; v < c.height; ++v) {
    for (int u = 0; u < c.width; ++u) depth.at<float>(v, u) = 1000.f * offset / n.dot(Ray(c, u, v));
  }
  return depth;
}

double AngleDeg(const cv::Vec3f& a, const Eigen::Vector3d& b) {
  const Eigen::Vector3d x(a[0], a[1], a[2]);
  return std::acos(std::clamp(x.normalized().dot(b.normalized()), -1.0, 1.0)) * 180 / M_PI;
}

TEST(ComputeNormals, FrontoParallelPlaneFacesTheCamera) {
  const geometry::PinholeCamera c = Camera();
  const cv::Mat depth = PlaneDepth(c, Eigen::Vector3d(0, 0, 1), 0.8);
  for (bool approximation : {true, false}) {
    NormalOptions options;
    options.reference_approximation = approximation;
    const cv::Mat normals = ComputeNormals(depth, c, options);
    EXPECT_LT(AngleDeg(normals.at<cv::Vec3f>(60, 80), Eigen::Vector3d(0, 0, -1)), 1e-3);
    EXPECT_LT(AngleDeg(normals.at<cv::Vec3f>(20, 140), Eigen::Vector3d(0, 0, -1)), 1e-3);
    EXPECT_EQ(normals.at<cv::Vec3f>(2, 50), cv::Vec3f(0, 0, 0));  // 5-pixel border.
  }
}

TEST(ComputeNormals, TiltedPlaneMatchesTheAnalyticNormal) {
  const geometry::PinholeCamera c = Camera();
  const Eigen::Vector3d n = Eigen::Vector3d(0.3, -0.2, 1.0).normalized();
  const cv::Mat depth = PlaneDepth(c, n, 0.9);
  NormalOptions exact;
  exact.reference_approximation = false;
  const cv::Mat normals = ComputeNormals(depth, c, exact);
  for (const auto& [u, v] : std::vector<std::pair<int, int>>{{80, 60}, {20, 15}, {140, 100}}) {
    EXPECT_LT(AngleDeg(normals.at<cv::Vec3f>(v, u), -n), 0.05) << u << "," << v;
  }
  // normalSpeed's approximation (fx·∂z/∂u, fy·∂z/∂v, −z) is, for a plane n·P = c, the direction
  // −(n_x, n_y, n·r(u, v)) with the ray r = ((u − cx)/fx, (v − cy)/fy, 1): exact only where
  // n·r = n_z, i.e. at the principal point.
  const cv::Mat approx = ComputeNormals(depth, c);
  for (const auto& [u, v] : std::vector<std::pair<int, int>>{{80, 60}, {20, 15}, {140, 100}}) {
    const Eigen::Vector3d expected(-n.x(), -n.y(), -n.dot(Ray(c, u, v)));
    EXPECT_LT(AngleDeg(approx.at<cv::Vec3f>(v, u), expected), 0.05) << u << "," << v;
  }
  EXPECT_LT(AngleDeg(approx.at<cv::Vec3f>(60, 80), -n), 0.2);
  EXPECT_GT(AngleDeg(approx.at<cv::Vec3f>(15, 20), -n), 0.3);
}

TEST(ComputeNormals, SphereNormalsPointOutwardsFromTheCentre) {
  const geometry::PinholeCamera c = Camera();
  const Eigen::Vector3d centre(0.01, -0.02, 0.6);
  const double radius = 0.15;
  cv::Mat depth(c.height, c.width, CV_32F, cv::Scalar(0));
  for (int v = 0; v < c.height; ++v) {
    for (int u = 0; u < c.width; ++u) {
      const Eigen::Vector3d d = Ray(c, u, v);
      const double a = d.squaredNorm(), b = -2 * d.dot(centre),
                   q = centre.squaredNorm() - radius * radius;
      const double disc = b * b - 4 * a * q;
      if (disc > 0)
        depth.at<float>(v, u) = static_cast<float>(1000 * (-b - std::sqrt(disc)) / (2 * a));
    }
  }
  NormalOptions exact;
  exact.reference_approximation = false;
  const cv::Mat normals = ComputeNormals(depth, c, exact);
  int checked = 0;
  for (int v = 30; v <= 90; v += 10) {
    for (int u = 50; u <= 110; u += 10) {
      const double z = depth.at<float>(v, u) / 1000.0;
      const Eigen::Vector3d p = Ray(c, u, v) * z;
      EXPECT_LT(AngleDeg(normals.at<cv::Vec3f>(v, u), p - centre), 2.0) << u << "," << v;
      ++checked;
    }
  }
  EXPECT_EQ(checked, 49);
}

TEST(ComputeNormals, FarAndMissingDepthGiveZero) {
  const geometry::PinholeCamera c = Camera();
  cv::Mat depth = PlaneDepth(c, Eigen::Vector3d(0, 0, 1), 2.5);  // Beyond 2000 mm.
  NormalOptions options;
  options.median = false;
  EXPECT_EQ(cv::countNonZero(ComputeNormals(depth, c, options).reshape(1)), 0);
  EXPECT_EQ(cv::countNonZero(ComputeNormals(cv::Mat::zeros(120, 160, CV_16U), c).reshape(1)), 0);
}

TEST(ComputeNormals, BadInputsAreErrors) {
  const geometry::PinholeCamera c = Camera();
  EXPECT_THROW(ComputeNormals(cv::Mat::zeros(10, 10, CV_32F), c), core::Error);
  EXPECT_THROW(ComputeNormals(cv::Mat::zeros(120, 160, CV_8U), c), core::Error);
  NormalOptions options;
  options.radius = 0;
  EXPECT_THROW(ComputeNormals(cv::Mat::zeros(120, 160, CV_32F), c, options), core::Error);
}

}  // namespace
}  // namespace symfm6d::preprocess
