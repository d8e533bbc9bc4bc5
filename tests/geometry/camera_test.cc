#include "symfm6d/geometry/camera.h"

#include "symfm6d/core/check.h"

#include <gtest/gtest.h>

namespace symfm6d::geometry {
namespace {

// formats_metrics.md TV12.
TEST(PinholeCamera, YcbK1BackProjectionWorkedExample) {
  const Eigen::Vector3d p = YcbCameraK1().BackProject(400, 300, 0.75);
  EXPECT_NEAR(p.x(), 0.061174701, 1e-9);
  EXPECT_NEAR(p.y(), 0.041234062, 1e-9);
  EXPECT_DOUBLE_EQ(p.z(), 0.75);
}

TEST(PinholeCamera, YcbK2ProjectionWorkedExample) {
  const Eigen::Vector2d uv = YcbCameraK2().Project(Eigen::Vector3d(0.1, -0.05, 0.8));
  EXPECT_NEAR(uv.x(), 458.516700, 1e-6);
  EXPECT_NEAR(uv.y(), 212.305287, 1e-6);
}

TEST(PinholeCamera, ProjectInvertsBackProject) {
  const PinholeCamera camera = YcbCameraK1();
  const Eigen::Vector2d uv = camera.Project(camera.BackProject(17, 423, 1.3));
  EXPECT_NEAR(uv.x(), 17, 1e-9);
  EXPECT_NEAR(uv.y(), 423, 1e-9);
}

TEST(YcbCamera, ChosenByVideoNumberAsTheReference) {
  EXPECT_EQ(YcbCameraForVideo(59).fx, YcbCameraK1().fx);
  EXPECT_EQ(YcbCameraForVideo(60).fx, YcbCameraK2().fx);
  EXPECT_EQ(YcbCameraForItem("data/0048/000001").cx, YcbCameraK1().cx);
  EXPECT_EQ(YcbCameraForItem("data/0072/000001").cx, YcbCameraK2().cx);
  EXPECT_EQ(YcbCameraForItem("data_syn/000123").cy, YcbCameraK1().cy);
  EXPECT_THROW(YcbCameraForItem("data/00x8/000001"), core::Error);
  EXPECT_THROW(YcbCameraForVideo(92), core::Error);
}

TEST(PinholeCamera, FromMatrixChecksTheMatrix) {
  Eigen::Matrix3d K = YcbCameraK1().K();
  EXPECT_EQ(PinholeCamera::FromMatrix(K, 640, 480).fy, YcbCameraK1().fy);
  K(0, 0) = -1;
  EXPECT_THROW(PinholeCamera::FromMatrix(K, 640, 480), core::Error);
  K = YcbCameraK1().K();
  K(2, 0) = 0.5;
  EXPECT_THROW(PinholeCamera::FromMatrix(K, 640, 480, "scene_camera.json im 0"), core::Error);
}

TEST(PinholeCamera, ScaledHalvesEverything) {
  const PinholeCamera half = YcbCameraK1().Scaled(0.5);
  EXPECT_DOUBLE_EQ(half.fx, 1066.778 / 2);
  EXPECT_EQ(half.width, 320);
  EXPECT_EQ(half.height, 240);
}

}  // namespace
}  // namespace symfm6d::geometry
