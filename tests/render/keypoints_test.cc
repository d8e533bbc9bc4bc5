#include "symfm6d/render/keypoints.h"

#include "symfm6d/core/check.h"
#include "symfm6d/mesh/builtin_objects.h"

#include <gtest/gtest.h>

namespace symfm6d::render {
namespace {

// Largest distance from a keypoint to a dense surface sample, metres.
double FarthestFromSurface(const mesh::Mesh& mesh, const Eigen::Matrix3Xd& keypoints) {
  const Eigen::Matrix3Xd surface = mesh::SampleSurface(mesh, 40000, 1).points;
  double worst = 0;
  for (Eigen::Index k = 0; k < keypoints.cols(); ++k) {
    worst = std::max(worst, (surface.colwise() - keypoints.col(k)).colwise().norm().minCoeff());
  }
  return worst;
}

TEST(SiftFps, KeypointsOfATexturedObjectLieOnItsSurfaceAndFollowTheTexture) {
  mesh::BuiltinOptions mesh_options;
  mesh_options.texture_size = 256;
  const mesh::BuiltinObject box = mesh::BuiltinObjectById(2, mesh_options);  // Printed box.
  SiftFpsOptions options;
  options.num_views = 24;
  const SiftFpsResult result = SiftFpsKeypoints(box.mesh, options);
  EXPECT_FALSE(result.fell_back);
  EXPECT_GE(result.sift_points, 200);
  ASSERT_EQ(result.keypoints.keypoints.cols(), 8);
  EXPECT_LT(FarthestFromSurface(box.mesh, result.keypoints.keypoints), 0.004);
  EXPECT_TRUE(result.keypoints.centre.isApprox(mesh::ComputeBoundingBox(box.mesh).centre()));
  // Not the plain FPS keypoints, and deterministic.
  const mesh::ObjectKeypoints fps = mesh::FpsKeypoints(box.mesh, 8, 10000, 0);
  EXPECT_FALSE(fps.keypoints.isApprox(result.keypoints.keypoints, 1e-3));
  EXPECT_EQ(SiftFpsKeypoints(box.mesh, options).keypoints.keypoints, result.keypoints.keypoints);
}

TEST(SiftFps, TooFewSiftPointsFallBackToFpsOnTheSurface) {
  const mesh::BuiltinObject can = mesh::BuiltinObjectById(1);
  SiftFpsOptions options;
  options.num_views = 4;
  options.min_sift_points = 1000000;
  const SiftFpsResult result = SiftFpsKeypoints(can.mesh, options);
  EXPECT_TRUE(result.fell_back);
  EXPECT_EQ(result.keypoints.keypoints, mesh::FpsKeypoints(can.mesh, 8, 10000, 0).keypoints);
  options.min_sift_points = 4;  // Fewer than the keypoints: a bad option.
  EXPECT_THROW(SiftFpsKeypoints(can.mesh, options), core::Error);
}

}  // namespace
}  // namespace symfm6d::render
