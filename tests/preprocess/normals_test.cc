#include "symfm6d/preprocess/normals.h"

#include "symfm6d/core/check.h"

#include <Eigen/Core>
#include <gtest/gtest.h>

#include <cmath>
#include <random>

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

// The sampled-pixel variant must give exactly the full image's values, median and border
// included, on depth with holes, steps and far pixels.
TEST(ComputeNormalsAt, EqualsTheFullImageAtEveryRequestedPixel) {
  const geometry::PinholeCamera c = Camera();
  cv::Mat depth = PlaneDepth(c, Eigen::Vector3d(0.3, -0.2, 1).normalized(), 0.7);
  std::mt19937 rng(5);
  std::uniform_real_distribution<float> unit(0.f, 1.f);
  for (int v = 0; v < c.height; ++v) {
    for (int u = 0; u < c.width; ++u) {
      float& z = depth.at<float>(v, u);
      if (u > 60 && u < 100 && v > 40 && v < 80) z -= 150.f;  // A box in front: depth steps.
      if (unit(rng) < 0.1f) z = 0.f;                          // Holes.
      if (u > 140) z = 2500.f;                                // Beyond max_depth_mm.
    }
  }
  std::vector<int32_t> pixels = {0, c.width - 1, c.width * c.height - 1, 5 * c.width + 5};
  for (int i = 0; i < 2000; ++i)
    pixels.push_back(static_cast<int32_t>(rng() % (c.width * c.height)));
  for (const bool median : {true, false}) {
    for (const bool approximation : {true, false}) {
      NormalOptions options;
      options.median = median;
      options.reference_approximation = approximation;
      const cv::Mat full = ComputeNormals(depth, c, options);
      const std::vector<Eigen::Vector3f> at = ComputeNormalsAt(depth, c, pixels, options);
      ASSERT_EQ(at.size(), pixels.size());
      int nonzero = 0;
      for (size_t i = 0; i < pixels.size(); ++i) {
        const cv::Vec3f n = full.at<cv::Vec3f>(pixels[i] / c.width, pixels[i] % c.width);
        ASSERT_EQ(at[i], Eigen::Vector3f(n[0], n[1], n[2]))
            << "pixel " << pixels[i] << " median " << median << " approximation " << approximation;
        nonzero += at[i].squaredNorm() > 0;
      }
      EXPECT_GT(nonzero, 1000);  // Most requested pixels have a normal.
    }
  }
  EXPECT_THROW(ComputeNormalsAt(depth, c, {c.width * c.height}), core::Error);
}

}  // namespace
}  // namespace symfm6d::preprocess
