#include "symfm6d/geometry/depth.h"

#include "symfm6d/core/check.h"

#include <gtest/gtest.h>

#include <cmath>

#include "tests/testing/eigen_matchers.h"

namespace symfm6d::geometry {
namespace {

using symfm6d::testing::EigenNear;

PinholeCamera SmallCamera() { return {50.0, 52.0, 15.5, 11.5, 32, 24}; }

// A camera at `position` looking at the world origin (OpenCV axes).
Rigid3d WorldFromCamLookingAtOrigin(const Eigen::Vector3d& position) {
  const Eigen::Vector3d z = (-position).normalized();
  const Eigen::Vector3d x = Eigen::Vector3d::UnitZ().cross(z).normalized();
  const Eigen::Vector3d y = z.cross(x);
  Eigen::Matrix3d R;
  R << x, y, z;
  return Rigid3d(R, position);
}

TEST(DepthToPointCloud, BackProjectsValidPixelsOnly) {
  const PinholeCamera camera = SmallCamera();
  std::vector<float> depth(camera.width * camera.height, 0.f);
  depth[3 * camera.width + 5] = 1.5f;
  depth[10 * camera.width + 20] = 0.5f;
  depth[0] = NAN;
  depth[1] = -1.f;
  const PointCloud cloud = DepthToPointCloud({depth.data(), camera.width, camera.height}, camera);
  ASSERT_EQ(cloud.size(), 2);
  EXPECT_EQ(cloud.pixel[0], 3 * camera.width + 5);
  EXPECT_THAT(Eigen::Vector3f(cloud.points.col(0)),
              EigenNear(camera.BackProject(5, 3, 1.5).cast<float>(), 1e-6));
  const PointCloud near_only =
      DepthToPointCloud({depth.data(), camera.width, camera.height}, camera, 1e-6f, 1.0f);
  EXPECT_EQ(near_only.size(), 1);
}

TEST(DepthToXyzMap, ZerosWhereDepthIsMissing) {
  const PinholeCamera camera = SmallCamera();
  std::vector<float> depth(camera.width * camera.height, 0.f);
  depth[2 * camera.width + 7] = 2.f;
  const std::vector<float> xyz = DepthToXyzMap({depth.data(), camera.width, camera.height}, camera);
  ASSERT_EQ(xyz.size(), depth.size() * 3);
  const float* p = &xyz[(2 * camera.width + 7) * 3];
  EXPECT_NEAR(p[0], (7 - 15.5) * 2 / 50.0, 1e-6);
  EXPECT_NEAR(p[2], 2.f, 0);
  EXPECT_EQ(xyz[0], 0.f);
  EXPECT_EQ(xyz[3 * 5 + 2], 0.f);
}

TEST(DepthToPointCloud, SizeMismatchIsAnError) {
  const PinholeCamera camera = SmallCamera();
  std::vector<float> depth(10 * 10, 1.f);
  try {
    DepthToPointCloud({depth.data(), 10, 10}, camera);
    FAIL() << "no throw";
  } catch (const core::Error& e) {
    EXPECT_NE(std::string(e.what()).find("10x10 but the camera is 32x24"), std::string::npos)
        << e.what();
  }
}

// A world point seen by two cameras lands at the same place in view 0's frame.
TEST(MergeViews, SurfacePointSeenInTwoViewsCoincidesInView0) {
  const Rigid3d world_from_cam0 = WorldFromCamLookingAtOrigin({0.8, 0.1, 0.6});
  const Rigid3d world_from_cam1 = WorldFromCamLookingAtOrigin({-0.3, 0.9, 0.5});
  const Eigen::Vector3d point_in_world(0.02, -0.03, 0.05);

  // View 1 sees the point at an integer pixel by construction.
  PinholeCamera camera1 = SmallCamera();
  const Eigen::Vector3d point_in_cam1 = world_from_cam1.Inverse() * point_in_world;
  const Eigen::Vector2d uv1 = camera1.Project(point_in_cam1);
  camera1.cx += std::round(uv1.x()) - uv1.x();
  camera1.cy += std::round(uv1.y()) - uv1.y();
  PinholeCamera camera0 = SmallCamera();
  const Eigen::Vector3d point_in_cam0 = world_from_cam0.Inverse() * point_in_world;
  const Eigen::Vector2d uv0 = camera0.Project(point_in_cam0);
  camera0.cx += std::round(uv0.x()) - uv0.x();
  camera0.cy += std::round(uv0.y()) - uv0.y();

  std::vector<float> depth0(camera0.width * camera0.height, 0.f), depth1 = depth0;
  const int u0 = static_cast<int>(std::round(uv0.x())), v0 = static_cast<int>(std::round(uv0.y()));
  const int u1 = static_cast<int>(std::round(uv1.x())), v1 = static_cast<int>(std::round(uv1.y()));
  ASSERT_TRUE(u0 >= 0 && u0 < camera0.width && v0 >= 0 && v0 < camera0.height);
  ASSERT_TRUE(u1 >= 0 && u1 < camera1.width && v1 >= 0 && v1 < camera1.height);
  depth0[v0 * camera0.width + u0] = static_cast<float>(point_in_cam0.z());
  depth1[v1 * camera1.width + u1] = static_cast<float>(point_in_cam1.z());

  std::vector<int32_t> view_of_point;
  const PointCloud merged =
      MergeViews({DepthToPointCloud({depth0.data(), camera0.width, camera0.height}, camera0),
                  DepthToPointCloud({depth1.data(), camera1.width, camera1.height}, camera1)},
                 {world_from_cam0, world_from_cam1}, &view_of_point);
  ASSERT_EQ(merged.size(), 2);
  EXPECT_EQ(view_of_point, (std::vector<int32_t>{0, 1}));
  EXPECT_THAT(Eigen::Vector3f(merged.points.col(0)), EigenNear(point_in_cam0.cast<float>(), 1e-6));
  EXPECT_THAT(Eigen::Vector3f(merged.points.col(1)), EigenNear(point_in_cam0.cast<float>(), 1e-5));
}

TEST(Cam0FromCams, FirstIsIdentityAndComposes) {
  const Rigid3d a = WorldFromCamLookingAtOrigin({1, 0, 1}),
                b = WorldFromCamLookingAtOrigin({0, 1, 1});
  const std::vector<Rigid3d> rel = Cam0FromCams({a, b});
  EXPECT_THAT(rel[0].ToMatrix4(), EigenNear(Eigen::Matrix4d::Identity(), 1e-12));
  EXPECT_THAT(rel[1].ToMatrix4(), EigenNear((a.Inverse() * b).ToMatrix4(), 1e-12));
  EXPECT_THROW(MergeViews({PointCloud()}, {a, b}), core::Error);
}

}  // namespace
}  // namespace symfm6d::geometry
