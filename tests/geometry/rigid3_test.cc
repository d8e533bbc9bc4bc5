#include "symfm6d/geometry/rigid3.h"

#include "symfm6d/core/check.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "tests/testing/eigen_matchers.h"

namespace symfm6d::geometry {
namespace {

using symfm6d::testing::EigenNear;

Rigid3d RandomPose(int seed) {
  std::srand(seed);
  const Eigen::Quaterniond q = Eigen::Quaterniond::UnitRandom();
  return Rigid3d(q.toRotationMatrix(), Eigen::Vector3d::Random());
}

TEST(Rigid3d, ComposeAndInverseFollowTheFrameConvention) {
  const Rigid3d cam_from_obj = RandomPose(1);
  const Rigid3d world_from_cam = RandomPose(2);
  const Eigen::Vector3d point_in_obj(0.1, -0.2, 0.3);
  const Rigid3d world_from_obj = world_from_cam * cam_from_obj;
  EXPECT_THAT(world_from_obj * point_in_obj,
              EigenNear(world_from_cam * (cam_from_obj * point_in_obj), 1e-12));
  EXPECT_THAT((cam_from_obj.Inverse() * cam_from_obj).ToMatrix4(),
              EigenNear(Eigen::Matrix4d::Identity(), 1e-12));
  EXPECT_THAT(Rigid3d::FromMatrix(world_from_obj.ToMatrix4()).ToMatrix3x4(),
              EigenNear(world_from_obj.ToMatrix3x4(), 0.0));
}

TEST(Rigid3d, TransformsMatricesOfPoints) {
  const Rigid3d b_from_a = RandomPose(3);
  const Eigen::Matrix3Xd points = Eigen::Matrix3Xd::Random(3, 5);
  const Eigen::Matrix3Xd moved = b_from_a * points;
  for (int i = 0; i < 5; ++i) {
    EXPECT_THAT(Eigen::Vector3d(moved.col(i)),
                EigenNear(b_from_a * Eigen::Vector3d(points.col(i)), 1e-12));
  }
  EXPECT_THAT(b_from_a.TransformFloat(points.cast<float>()), EigenNear(moved.cast<float>(), 1e-5));
}

TEST(Rigid3d, RejectsNonOrthonormalAndNonFinite) {
  Eigen::Matrix3d scaled = 1.01 * Eigen::Matrix3d::Identity();
  try {
    Rigid3d(scaled, Eigen::Vector3d::Zero(), "scene_gt.json im 3 gt 0");
    FAIL() << "no throw";
  } catch (const core::Error& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("scene_gt.json im 3 gt 0"), std::string::npos) << what;
    EXPECT_NE(what.find("not orthonormal"), std::string::npos) << what;
  }
  Eigen::Matrix3d reflection = Eigen::Matrix3d::Identity();
  reflection(2, 2) = -1;
  EXPECT_THROW(Rigid3d(reflection, Eigen::Vector3d::Zero()), core::Error);
  EXPECT_THROW(Rigid3d(Eigen::Matrix3d::Identity(), Eigen::Vector3d(0, NAN, 0)), core::Error);
  EXPECT_THROW(Rigid3d::FromMatrix(Eigen::MatrixXd::Identity(3, 3)), core::Error);
}

TEST(Rigid3d, AxisAngleRotatesAboutALineThroughAPoint) {
  const Rigid3d rotation =
      Rigid3d::AxisAngle(Eigen::Vector3d(0, 0, 2), M_PI, Eigen::Vector3d(10, 0, 0));
  EXPECT_THAT(rotation * Eigen::Vector3d(10, 0, 5), EigenNear(Eigen::Vector3d(10, 0, 5), 1e-12));
  EXPECT_THAT(rotation * Eigen::Vector3d(0, 0, 0), EigenNear(Eigen::Vector3d(20, 0, 0), 1e-12));
  EXPECT_THROW(Rigid3d::AxisAngle(Eigen::Vector3d::Zero(), 1.0), core::Error);
}

TEST(RotationAngleDegrees, MatchesBopRe) {
  const Eigen::Matrix3d Rz90 =
      Eigen::AngleAxisd(M_PI / 2, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  const Eigen::Matrix3d Rz180 =
      Eigen::AngleAxisd(M_PI, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  EXPECT_NEAR(RotationAngleDegrees(Rz90, Eigen::Matrix3d::Identity()), 90.0, 1e-9);
  EXPECT_NEAR(RotationAngleDegrees(Rz180, Eigen::Matrix3d::Identity()), 180.0, 1e-6);
}

TEST(ProjectToRotation, ReturnsNearestRotation) {
  const Eigen::Matrix3d R = RandomPose(5).rotation();
  const Eigen::Matrix3d noisy = R + 1e-3 * Eigen::Matrix3d::Random();
  const Eigen::Matrix3d projected = ProjectToRotation(noisy);
  EXPECT_TRUE(IsRotationMatrix(projected, 1e-12));
  EXPECT_LT((projected - R).norm(), 5e-3);
  EXPECT_THROW(ProjectToRotation(Eigen::Matrix3d::Zero()), core::Error);
}

TEST(RotationFromFile, KeepsExactProjectsRoundedRefusesTheRest) {
  const Eigen::Matrix3d R = RandomPose(6).rotation();
  RotationRepairs repairs;
  EXPECT_EQ(RotationFromFile(R, "f", &repairs), R);  // Within 1e-4: as stored.
  Eigen::Matrix3d rounded = R;
  rounded(1, 1) += 9.6e-3;  // LM-O's largest.
  const Eigen::Matrix3d projected = RotationFromFile(rounded, "f", &repairs);
  EXPECT_TRUE(IsRotationMatrix(projected, 1e-12));
  EXPECT_LT((projected - R).cwiseAbs().maxCoeff(), 1e-2);
  EXPECT_EQ(repairs.read, 2);
  EXPECT_EQ(repairs.projected, 1);
  EXPECT_NEAR(repairs.max_deviation, RotationDeviation(rounded), 1e-15);
  EXPECT_EQ(repairs.Summary().rfind("1 of 2 rotations were projected", 0), 0u) << repairs.Summary();
  EXPECT_EQ(RotationRepairs{}.Summary(), "");

  auto error_of = [](const Eigen::Matrix3d& M) -> std::string {
    try {
      RotationFromFile(M, "scene_gt.json image 4 gt 2");
    } catch (const core::Error& e) {
      return e.what();
    }
    return "";
  };
  Eigen::Matrix3d far = R;
  far(0, 2) += 0.1;
  EXPECT_NE(error_of(far).find("scene_gt.json image 4 gt 2: not a rotation"), std::string::npos)
      << error_of(far);
  EXPECT_NE(error_of(-R).find("det = -1"), std::string::npos) << error_of(-R);
  Eigen::Matrix3d not_finite = R;
  not_finite(2, 1) = std::nan("");
  EXPECT_NE(error_of(not_finite).find("not finite"), std::string::npos);
  EXPECT_EQ(RotationDeviation(not_finite), std::numeric_limits<double>::infinity());
}

}  // namespace
}  // namespace symfm6d::geometry
