#include "symfm6d/geometry/pose_fit.h"

#include "symfm6d/core/check.h"

#include <gtest/gtest.h>

#include <random>

#include "tests/testing/eigen_matchers.h"

namespace symfm6d::geometry {
namespace {

using symfm6d::testing::EigenNear;

Rigid3d RandomPose(std::mt19937& rng) {
  std::normal_distribution<double> n(0, 1);
  const Eigen::Quaterniond q = Eigen::Quaterniond(n(rng), n(rng), n(rng), n(rng)).normalized();
  return Rigid3d(q.toRotationMatrix(), Eigen::Vector3d(n(rng), n(rng), n(rng)));
}

TEST(FitRigidTransform, RecoversAnExactPose) {
  std::mt19937 rng(1);
  for (int trial = 0; trial < 20; ++trial) {
    const Rigid3d cam_from_obj = RandomPose(rng);
    const Eigen::Matrix3Xd kps_in_obj = 0.1 * Eigen::Matrix3Xd::Random(3, 9);
    const Rigid3d fitted = FitRigidTransform(kps_in_obj, cam_from_obj * kps_in_obj);
    EXPECT_THAT(fitted.ToMatrix4(), EigenNear(cam_from_obj.ToMatrix4(), 1e-9));
  }
}

TEST(FitRigidTransform, ThreeNonCollinearPointsSuffice) {
  std::mt19937 rng(2);
  const Rigid3d b_from_a = RandomPose(rng);
  Eigen::Matrix3Xd a(3, 3);
  a << 0, 1, 0, 0, 0, 1, 0, 0, 0;
  EXPECT_THAT(FitRigidTransform(a, b_from_a * a).ToMatrix4(),
              EigenNear(b_from_a.ToMatrix4(), 1e-9));
}

TEST(FitRigidTransform, NeverReturnsAReflection) {
  // Mirrored destination: the best proper rotation must still have det +1.
  const Eigen::Matrix3Xd a = Eigen::Matrix3Xd::Random(3, 10);
  Eigen::Matrix3Xd b = a;
  b.row(2) *= -1;
  const Rigid3d fitted = FitRigidTransform(a, b);
  EXPECT_NEAR(fitted.rotation().determinant(), 1.0, 1e-9);
  EXPECT_TRUE(IsRotationMatrix(fitted.rotation(), 1e-9));
}

TEST(FitRigidTransform, WeightsSelectTheTrustedPoints) {
  std::mt19937 rng(3);
  const Rigid3d truth = RandomPose(rng);
  const Eigen::Matrix3Xd a = Eigen::Matrix3Xd::Random(3, 8);
  Eigen::Matrix3Xd b = truth * a;
  b.col(7) += Eigen::Vector3d(5, -3, 2);  // An outlier with weight 0.
  Eigen::VectorXd w = Eigen::VectorXd::Ones(8);
  w(7) = 0;
  EXPECT_THAT(FitRigidTransform(a, b, w).ToMatrix4(), EigenNear(truth.ToMatrix4(), 1e-9));
  EXPECT_GT((FitRigidTransform(a, b).ToMatrix4() - truth.ToMatrix4()).norm(), 1e-3);
}

TEST(FitRigidTransform, LeastSquaresUnderNoiseBeatsTheNoise) {
  std::mt19937 rng(4);
  std::normal_distribution<double> noise(0, 1e-3);
  const Rigid3d truth = RandomPose(rng);
  const Eigen::Matrix3Xd a = 0.1 * Eigen::Matrix3Xd::Random(3, 200);
  Eigen::Matrix3Xd b = truth * a;
  for (int i = 0; i < b.size(); ++i) b.data()[i] += noise(rng);
  const Rigid3d fitted = FitRigidTransform(a, b);
  EXPECT_LT((fitted.translation() - truth.translation()).norm(), 5e-4);
}

TEST(FitRigidTransform, DegenerateInputsAreErrors) {
  Eigen::Matrix3Xd two(3, 2);
  two << 0, 1, 0, 0, 0, 0;
  EXPECT_THROW(FitRigidTransform(two, two), core::Error);
  Eigen::Matrix3Xd collinear(3, 4);
  collinear << 0, 1, 2, 3, 0, 1, 2, 3, 0, 1, 2, 3;
  try {
    FitRigidTransform(collinear, collinear);
    FAIL() << "no throw";
  } catch (const core::Error& e) {
    EXPECT_NE(std::string(e.what()).find("collinear"), std::string::npos) << e.what();
  }
  Eigen::Matrix3Xd same = Eigen::Matrix3Xd::Ones(3, 5);
  EXPECT_THROW(FitRigidTransform(same, same), core::Error);
  Eigen::Matrix3Xd a = Eigen::Matrix3Xd::Random(3, 5), b = a;
  b(1, 2) = NAN;
  EXPECT_THROW(FitRigidTransform(a, b), core::Error);
  EXPECT_THROW(FitRigidTransform(a, Eigen::Matrix3Xd(a.leftCols(4))), core::Error);
  EXPECT_THROW(FitRigidTransform(a, a, -Eigen::VectorXd::Ones(5)), core::Error);
}

}  // namespace
}  // namespace symfm6d::geometry
