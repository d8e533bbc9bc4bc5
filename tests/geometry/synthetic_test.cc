#include "symfm6d/geometry/synthetic.h"

#include "symfm6d/core/check.h"

#include <gtest/gtest.h>

namespace symfm6d::geometry {
namespace {

TEST(SampleBoxSurface, PointsLieOnTheSurface) {
  const Eigen::Vector3d size(0.1, 0.2, 0.3);
  const Eigen::Matrix3Xd points = SampleBoxSurface(size, 500, 3);
  for (Eigen::Index i = 0; i < points.cols(); ++i) {
    const Eigen::Array3d rel = points.col(i).array().abs() / (0.5 * size.array());
    EXPECT_LE(rel.maxCoeff(), 1.0 + 1e-12);
    EXPECT_NEAR(rel.maxCoeff(), 1.0, 1e-12);  // On a face.
  }
  EXPECT_TRUE(SampleBoxSurface(size, 10, 3).isApprox(SampleBoxSurface(size, 10, 3)));
}

TEST(SampleCylinderSurface, PointsLieOnTheSurface) {
  const Eigen::Matrix3Xd points = SampleCylinderSurface(0.05, 0.1, 500, 4);
  for (Eigen::Index i = 0; i < points.cols(); ++i) {
    const double r = points.col(i).head<2>().norm(), z = std::abs(points(2, i));
    EXPECT_TRUE(std::abs(r - 0.05) < 1e-12 || std::abs(z - 0.05) < 1e-12);
    EXPECT_LE(r, 0.05 + 1e-12);
    EXPECT_LE(z, 0.05 + 1e-12);
  }
}

TEST(SimulateVotes, NoiselessVotesPointExactlyAtTheTargets) {
  const Eigen::Matrix3Xd surface = SampleBoxSurface(Eigen::Vector3d(0.1, 0.1, 0.1), 100, 1);
  const Rigid3d cam_from_obj(Eigen::Matrix3d::Identity(), Eigen::Vector3d(0, 0, 1));
  Eigen::Matrix3Xd kps = Eigen::Matrix3Xd::Zero(3, 2);
  kps(0, 1) = 0.05;
  VoteSimulation clean;
  clean.noise_sigma = 0;
  clean.outlier_fraction = 0;
  const ObjectVotes votes =
      SimulateVotes(surface, cam_from_obj, kps, Eigen::Vector3d::Zero(), 50, clean, 2);
  for (int i = 0; i < 50; ++i) {
    EXPECT_NEAR(
        (votes.points.col(i) - votes.centre_offsets.col(i) - Eigen::Vector3f(0, 0, 1)).norm(), 0,
        1e-6);
    EXPECT_NEAR(
        (votes.points.col(i) - votes.keypoint_offsets[1].col(i) - Eigen::Vector3f(0.05f, 0, 1))
            .norm(),
        0, 1e-6);
  }
}

TEST(FarthestPointSample, PicksSpreadPoints) {
  Eigen::Matrix3Xd points(3, 5);
  points << 0, 1, 0.1, 0.5, -1, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0;
  const Eigen::Matrix3Xd picked = FarthestPointSample(points, 2);
  EXPECT_DOUBLE_EQ(std::abs(picked(0, 0) - picked(0, 1)), 2.0);
  EXPECT_THROW(FarthestPointSample(points, 6), core::Error);
}

}  // namespace
}  // namespace symfm6d::geometry
