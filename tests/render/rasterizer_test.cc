#include "symfm6d/render/rasterizer.h"

#include "symfm6d/core/check.h"

#include <Eigen/Geometry>
#include <gtest/gtest.h>
#include <opencv2/imgproc.hpp>

#include <cmath>

#include "tests/render/render_test_util.h"

namespace symfm6d::render {
namespace {

using testing_util::MakeBox;

geometry::PinholeCamera TestCamera(int width = 320, int height = 240) {
  geometry::PinholeCamera camera;
  camera.fx = 300;
  camera.fy = 310;
  camera.cx = width / 2.0 - 3.3;
  camera.cy = height / 2.0 + 2.1;
  camera.width = width;
  camera.height = height;
  return camera;
}

Light FlatLight() {
  Light light;
  light.ambient = 1.0;
  light.diffuse = 0.0;
  light.specular = 0.0;
  return light;
}

// Ray-plane depth (camera z) at pixel (u, v) for the plane through p0 with normal n (camera frame).
double PlaneDepth(const geometry::PinholeCamera& camera,
                  int u,
                  int v,
                  const Eigen::Vector3d& p0,
                  const Eigen::Vector3d& n) {
  const Eigen::Vector3d ray((u - camera.cx) / camera.fx, (v - camera.cy) / camera.fy, 1.0);
  return n.dot(p0) / n.dot(ray);
}

TEST(Rasterizer, TiltedPlaneDepthEqualsRayPlaneDepth) {
  const geometry::PinholeCamera camera = TestCamera();
  const RenderMesh quad = MakeTexturedQuad(6.0, 6.0, cv::Mat(), 1.0);
  const Eigen::Matrix3d rotation = (Eigen::AngleAxisd(0.5, Eigen::Vector3d::UnitX()) *
                                    Eigen::AngleAxisd(-0.3, Eigen::Vector3d::UnitY()))
                                       .toRotationMatrix();
  const geometry::Rigid3d world_from_obj(rotation, Eigen::Vector3d(0.1, -0.05, 2.0));
  const RenderResult result =
      Render(camera, geometry::Rigid3d(), {{&quad, world_from_obj, 7}}, Light());
  const Eigen::Vector3d n = rotation.col(2);
  double max_relative = 0;
  for (int v = 0; v < camera.height; ++v) {
    for (int u = 0; u < camera.width; ++u) {
      ASSERT_EQ(result.instance.at<int32_t>(v, u), 7) << u << "," << v;
      const double expected = PlaneDepth(camera, u, v, world_from_obj.translation(), n);
      const double z = result.depth.at<float>(v, u);
      max_relative = std::max(max_relative, std::abs(z - expected) / expected);
    }
  }
  EXPECT_LT(max_relative, 1e-5);
}

TEST(Rasterizer, FloorCrossingTheNearPlaneIsClippedAndExact) {
  // A floor 0.3 m below the camera (OpenCV y down), from 5 m behind the camera to 5 m ahead: its
  // triangles cross z = near and must be clipped, not dropped.
  const geometry::PinholeCamera camera = TestCamera();
  const RenderMesh quad = MakeTexturedQuad(2.0, 10.0, cv::Mat(), 1.0);
  // Quad frame: z (normal) → camera −y, y → camera z.
  Eigen::Matrix3d rotation;
  rotation << 1, 0, 0, 0, 0, -1, 0, 1, 0;
  const geometry::Rigid3d world_from_obj(rotation, Eigen::Vector3d(0, 0.3, 0));
  const RenderResult result =
      Render(camera, geometry::Rigid3d(), {{&quad, world_from_obj, 1}}, Light(), RenderOptions{});
  const Eigen::Vector3d n(0, -1, 0), p0(0, 0.3, 0);
  int checked = 0;
  for (int v = static_cast<int>(camera.cy) + 2; v < camera.height; ++v) {
    const int u = camera.width / 2;
    const double expected = PlaneDepth(camera, u, v, p0, n);
    if (expected > 2.0) continue;  // Grazing rows near the horizon: sub-pixel snapping dominates.
    ASSERT_EQ(result.instance.at<int32_t>(v, u), 1) << v;
    EXPECT_NEAR(result.depth.at<float>(v, u), expected, 3e-5 * expected) << v;
    ++checked;
  }
  EXPECT_GT(checked, 50);
  // The rows above the horizon see nothing.
  EXPECT_EQ(result.instance.at<int32_t>(0, camera.width / 2), -1);
  EXPECT_EQ(result.depth.at<float>(0, camera.width / 2), 0.0f);
}

TEST(Rasterizer, RotatedBoxSilhouetteMatchesProjectedArea) {
  const geometry::PinholeCamera camera = TestCamera();
  const RenderMesh box = RenderMesh::FromMesh(MakeBox(0.2, 0.15, 0.1));
  const Eigen::Matrix3d rotation =
      Eigen::AngleAxisd(0.7, Eigen::Vector3d(1, 2, 0.5).normalized()).toRotationMatrix();
  const geometry::Rigid3d cam_from_obj(rotation, Eigen::Vector3d(0.05, 0.02, 0.9));
  const RenderResult result =
      Render(camera, geometry::Rigid3d(), {{&box, cam_from_obj, 0}}, Light());
  const int count = cv::countNonZero(result.instance == 0);

  // The projected area is the area of the convex hull of the 8 projected corners.
  const mesh::Mesh box_mesh = MakeBox(0.2, 0.15, 0.1);
  std::vector<cv::Point2f> points;
  for (int k = 0; k < box_mesh.num_vertices(); ++k) {
    const Eigen::Vector2d p =
        camera.Project(cam_from_obj * Eigen::Vector3d(box_mesh.vertices.col(k)));
    points.emplace_back(static_cast<float>(p.x()), static_cast<float>(p.y()));
  }
  std::vector<cv::Point2f> hull;
  cv::convexHull(points, hull);
  const double area = cv::contourArea(hull);
  ASSERT_GT(area, 1500);
  EXPECT_NEAR(count, area, 0.02 * area);

  // The silhouette rendered alone covers exactly the same pixels with the same depths.
  const Silhouette silhouette = RenderSilhouette(camera, cam_from_obj, box, camera.width);
  EXPECT_EQ(silhouette.pixel_count, count);
  cv::Mat full = cv::Mat::zeros(camera.height, camera.width, CV_32FC1);
  silhouette.depth.copyTo(full(silhouette.rect));
  EXPECT_EQ(cv::norm(full, result.depth, cv::NORM_INF), 0.0);
  cv::Rect tight = cv::boundingRect(result.instance == 0);
  EXPECT_EQ(silhouette.bbox, Eigen::Vector4i(tight.x, tight.y, tight.width - 1, tight.height - 1));
}

TEST(Rasterizer, SilhouetteCountsPixelsOutsideTheImage) {
  // The principal point on the left border and the box on the optical axis: the silhouette (its
  // front face, 0.2 m at z = 1 m) is half outside the image.
  geometry::PinholeCamera camera = TestCamera();
  camera.cx = 0;
  const RenderMesh box = RenderMesh::FromMesh(MakeBox(0.2, 0.2, 0.2));
  const geometry::Rigid3d cam_from_obj(Eigen::Matrix3d::Identity(), Eigen::Vector3d(0, 0, 1.1));
  const Silhouette silhouette = RenderSilhouette(camera, cam_from_obj, box, camera.width);
  const RenderResult inside =
      Render(camera, geometry::Rigid3d(), {{&box, cam_from_obj, 0}}, Light());
  const int visible = cv::countNonZero(inside.instance == 0);
  const double area = (camera.fx * 0.2) * (camera.fy * 0.2);
  EXPECT_NEAR(silhouette.pixel_count, area, 0.03 * area);
  EXPECT_NEAR(visible, silhouette.pixel_count / 2.0, 0.03 * silhouette.pixel_count);
  EXPECT_LT(silhouette.bbox[0], 0);  // bbox_obj is not clipped to the image.
  EXPECT_NEAR(silhouette.bbox[2], camera.fx * 0.2, 1.5);
  // With no margin the canvas stops at the border.
  const Silhouette clipped = RenderSilhouette(camera, cam_from_obj, box, 0);
  EXPECT_EQ(clipped.pixel_count, visible);
}

TEST(Rasterizer, NearerObjectWinsWhateverTheOrder) {
  const geometry::PinholeCamera camera = TestCamera();
  const RenderMesh box = RenderMesh::FromMesh(MakeBox(0.2, 0.2, 0.2));
  const geometry::Rigid3d near_pose(Eigen::Matrix3d::Identity(), Eigen::Vector3d(0, 0, 1.0));
  const geometry::Rigid3d far_pose(Eigen::Matrix3d::Identity(), Eigen::Vector3d(0.2, 0, 1.5));
  for (bool near_first : {true, false}) {
    std::vector<RenderInstance> instances = {{&box, near_pose, 3}, {&box, far_pose, 9}};
    if (!near_first) std::swap(instances[0], instances[1]);
    const RenderResult result = Render(camera, geometry::Rigid3d(), instances, Light());
    const Eigen::Vector2d centre = camera.Project(Eigen::Vector3d(0, 0, 0.9));
    const int u = static_cast<int>(std::lround(centre.x())),
              v = static_cast<int>(std::lround(centre.y()));
    EXPECT_EQ(result.instance.at<int32_t>(v, u), 3);
    EXPECT_NEAR(result.depth.at<float>(v, u), 0.9, 1e-6);
    // The far box shows to the right of the near one; background elsewhere.
    const Eigen::Vector2d right = camera.Project(Eigen::Vector3d(0.25, 0, 1.4));
    EXPECT_EQ(result.instance.at<int32_t>(static_cast<int>(right.y()), static_cast<int>(right.x())),
              9);
    EXPECT_NEAR(result.depth.at<float>(static_cast<int>(right.y()), static_cast<int>(right.x())),
                1.4, 1e-6);
    EXPECT_EQ(result.instance.at<int32_t>(2, 2), -1);
    EXPECT_EQ(result.depth.at<float>(2, 2), 0.0f);
    // Instance counts: the near box's silhouette is complete.
    const Silhouette alone = RenderSilhouette(camera, near_pose, box, 0);
    EXPECT_EQ(cv::countNonZero(result.instance == 3), alone.pixel_count);
    const Silhouette far_alone = RenderSilhouette(camera, far_pose, box, 0);
    EXPECT_GT(cv::countNonZero(result.instance == 9), 100);
    EXPECT_LT(cv::countNonZero(result.instance == 9), far_alone.pixel_count);  // Partly hidden.
  }
}

TEST(Rasterizer, TexturedQuadShowsItsTexture) {
  const geometry::PinholeCamera camera = TestCamera();
  // 2×2 blocks (BGR): top-left red, top-right green, bottom-left blue, bottom-right white.
  cv::Mat texture(64, 64, CV_8UC3);
  texture(cv::Rect(0, 0, 32, 32)).setTo(cv::Scalar(0, 0, 255));
  texture(cv::Rect(32, 0, 32, 32)).setTo(cv::Scalar(0, 255, 0));
  texture(cv::Rect(0, 32, 32, 32)).setTo(cv::Scalar(255, 0, 0));
  texture(cv::Rect(32, 32, 32, 32)).setTo(cv::Scalar(255, 255, 255));
  const RenderMesh quad = MakeTexturedQuad(0.4, 0.4, texture, 0.4);
  // Rotated 180° about x: the quad's +y is the image's up and its normal faces the camera.
  const geometry::Rigid3d world_from_obj(
      Eigen::AngleAxisd(M_PI, Eigen::Vector3d::UnitX()).toRotationMatrix(),
      Eigen::Vector3d(0, 0, 1.0));
  const RenderResult result =
      Render(camera, geometry::Rigid3d(), {{&quad, world_from_obj, 0}}, FlatLight());
  auto rgb_at = [&](double x, double y) {
    const Eigen::Vector2d p = camera.Project(Eigen::Vector3d(x, y, 1.0));
    return result.rgb.at<cv::Vec3b>(static_cast<int>(p.y()), static_cast<int>(p.x()));
  };
  EXPECT_EQ(rgb_at(-0.1, -0.1), cv::Vec3b(255, 0, 0));    // Top-left: red (RGB).
  EXPECT_EQ(rgb_at(0.1, -0.1), cv::Vec3b(0, 255, 0));     // Top-right: green.
  EXPECT_EQ(rgb_at(-0.1, 0.1), cv::Vec3b(0, 0, 255));     // Bottom-left: blue.
  EXPECT_EQ(rgb_at(0.1, 0.1), cv::Vec3b(255, 255, 255));  // Bottom-right: white.
  // Outside the quad: the background colour.
  const RenderOptions defaults;
  EXPECT_EQ(result.rgb.at<cv::Vec3b>(1, 1),
            cv::Vec3b(static_cast<uint8_t>(defaults.background_rgb[0]),
                      static_cast<uint8_t>(defaults.background_rgb[1]),
                      static_cast<uint8_t>(defaults.background_rgb[2])));
}

TEST(Rasterizer, LambertShadingFollowsTheLight) {
  const geometry::PinholeCamera camera = TestCamera();
  RenderMesh quad = MakeTexturedQuad(0.4, 0.4, cv::Mat(), 1.0);
  quad.colour = Eigen::Vector3f(0.5f, 0.5f, 0.5f);
  quad.specular = 0.0f;
  const geometry::Rigid3d world_from_obj(
      Eigen::AngleAxisd(M_PI, Eigen::Vector3d::UnitX()).toRotationMatrix(),
      Eigen::Vector3d(0, 0, 1.0));
  Light light;
  light.ambient = 0.2;
  light.diffuse = 0.8;
  light.position_in_world = Eigen::Vector3d(0, 0, 0);  // At the camera: n·l = 1 at the centre.
  const RenderResult lit = Render(camera, geometry::Rigid3d(), {{&quad, world_from_obj, 0}}, light);
  const Eigen::Vector2d c = camera.Project(Eigen::Vector3d(0, 0, 1));
  const cv::Vec3b centre = lit.rgb.at<cv::Vec3b>(static_cast<int>(c.y()), static_cast<int>(c.x()));
  EXPECT_NEAR(centre[0], 127.5, 1.5);
  light.position_in_world = Eigen::Vector3d(0, 0, 2.0);  // Behind the quad: ambient only.
  const RenderResult dark =
      Render(camera, geometry::Rigid3d(), {{&quad, world_from_obj, 0}}, light);
  const cv::Vec3b back = dark.rgb.at<cv::Vec3b>(static_cast<int>(c.y()), static_cast<int>(c.x()));
  EXPECT_NEAR(back[0], 0.2 * 127.5, 1.5);
}

TEST(Rasterizer, ObjectsCastShadowsOnTheTableAndAmbientStays) {
  const geometry::PinholeCamera camera = TestCamera();
  RenderMesh table = MakeTexturedQuad(1.0, 1.0, cv::Mat(), 1.0);
  table.colour = Eigen::Vector3f(0.6f, 0.6f, 0.6f);
  table.specular = 0.0f;
  const RenderMesh box = RenderMesh::FromMesh(MakeBox(0.1, 0.1, 0.2));
  const geometry::Rigid3d world_from_box(Eigen::Matrix3d::Identity(), Eigen::Vector3d(0, 0, 0.1));
  const std::vector<RenderInstance> instances = {{&table, geometry::Rigid3d(), -1},
                                                 {&box, world_from_box, 0}};
  Light light;
  light.position_in_world = Eigen::Vector3d(0.5, 0, 1.0);
  light.ambient = 0.3;
  light.diffuse = 0.7;
  // A camera 1.5 m above the table looking straight down (x right, y towards −y).
  Eigen::Matrix3d cam_from_world_r;
  cam_from_world_r << 1, 0, 0, 0, -1, 0, 0, 0, -1;
  const geometry::Rigid3d cam_from_world(cam_from_world_r, Eigen::Vector3d(0, 0, 1.5));
  const ShadowMap map = RenderShadowMap({instances[1]}, light, 512, 0.003);
  RenderOptions with_shadows;
  with_shadows.shadow = &map;
  const RenderResult off = Render(camera, cam_from_world, instances, light);
  const RenderResult on = Render(camera, cam_from_world, instances, light, with_shadows);
  auto pixel = [&](const Eigen::Vector3d& world) {
    const Eigen::Vector2d uv = camera.Project(cam_from_world * world);
    return cv::Point(static_cast<int>(std::lround(uv.x())), static_cast<int>(std::lround(uv.y())));
  };
  // The ray from the light over the box's top centre (0, 0, 0.2) meets the table at x = −0.125.
  const cv::Point behind = pixel(Eigen::Vector3d(-0.125, 0, 0));
  ASSERT_EQ(on.instance.at<int32_t>(behind), -1);  // The table, not the box.
  const cv::Vec3b shadowed = on.rgb.at<cv::Vec3b>(behind), lit = off.rgb.at<cv::Vec3b>(behind);
  EXPECT_LT(shadowed[0], 0.6 * lit[0]);
  EXPECT_NEAR(shadowed[0], 0.6 * 255 * light.ambient, 1.5);  // Ambient only.
  // Away from the shadow (the lit side of the box, and the table beyond it): unchanged.
  for (const Eigen::Vector3d& p : {Eigen::Vector3d(0.2, 0.1, 0), Eigen::Vector3d(-0.2, 0.25, 0),
                                   Eigen::Vector3d(0.0, 0.0, 0.2)}) {
    EXPECT_EQ(on.rgb.at<cv::Vec3b>(pixel(p)), off.rgb.at<cv::Vec3b>(pixel(p))) << p.transpose();
  }
  // Shadows change only shading: depth and instances are the same.
  EXPECT_EQ(cv::countNonZero(on.depth != off.depth), 0);
  // The shadow covers a region the size of the box's projection from the light (about
  // 0.1 × 0.1 m² of top plus the side), not a few pixels, and only darkens.
  cv::Mat grey_on, grey_off;
  cv::cvtColor(on.rgb, grey_on, cv::COLOR_RGB2GRAY);
  cv::cvtColor(off.rgb, grey_off, cv::COLOR_RGB2GRAY);
  EXPECT_EQ(cv::countNonZero(grey_on > grey_off), 0);
  EXPECT_GT(cv::countNonZero(grey_on < grey_off - 10), 500);
}

TEST(Rasterizer, BackFacesOfClosedMeshesAreCulled) {
  const geometry::PinholeCamera camera = TestCamera();
  const RenderMesh box = RenderMesh::FromMesh(MakeBox(0.2, 0.2, 0.2));
  // The camera inside the box sees only back faces: nothing.
  const RenderResult inside =
      Render(camera, geometry::Rigid3d(), {{&box, geometry::Rigid3d(), 0}}, Light());
  EXPECT_EQ(cv::countNonZero(inside.instance >= 0), 0);
}

TEST(Rasterizer, RejectsBadInput) {
  geometry::PinholeCamera camera = TestCamera();
  EXPECT_THROW(Render(camera, geometry::Rigid3d(), {{nullptr, geometry::Rigid3d(), 0}}, Light()),
               core::Error);
  RenderOptions options;
  options.background = cv::Mat(10, 10, CV_8UC3);
  EXPECT_THROW(Render(camera, geometry::Rigid3d(), {}, Light(), options), core::Error);
  camera.fx = 0;
  EXPECT_THROW(Render(camera, geometry::Rigid3d(), {}, Light()), core::Error);
}

}  // namespace
}  // namespace symfm6d::render
