#include "symfm6d/render/keypoints.h"

#include "symfm6d/core/check.h"
#include "symfm6d/geometry/synthetic.h"
#include "symfm6d/render/rasterizer.h"
#include "symfm6d/render/rig.h"

#include <opencv2/features2d.hpp>
#include <opencv2/imgproc.hpp>

#include <cmath>
#include <vector>

namespace symfm6d::render {

void SiftFpsOptions::Check() const {
  SYMFM6D_CHECK(num_keypoints >= 1, "SiftFpsOptions.num_keypoints must be >= 1, got ",
                num_keypoints);
  SYMFM6D_CHECK(num_views >= 1, "SiftFpsOptions.num_views must be >= 1, got ", num_views);
  SYMFM6D_CHECK(image_size >= 32, "SiftFpsOptions.image_size must be >= 32, got ", image_size);
  SYMFM6D_CHECK(min_sift_points >= num_keypoints,
                "SiftFpsOptions.min_sift_points must be >= num_keypoints, got ", min_sift_points);
  SYMFM6D_CHECK(fps_samples >= num_keypoints,
                "SiftFpsOptions.fps_samples must be >= num_keypoints, got ", fps_samples);
}

SiftFpsResult SiftFpsKeypoints(const mesh::Mesh& mesh, const SiftFpsOptions& options) {
  options.Check();
  mesh.Check("SiftFpsKeypoints mesh");
  const RenderMesh render_mesh = RenderMesh::FromMesh(mesh);
  const mesh::BoundingBox box = mesh::ComputeBoundingBox(mesh);
  const Eigen::Vector3d centre = box.centre();
  const double radius = std::max(0.5 * box.size().norm(), 1e-6);
  // Camera at 3 radii; the bounding sphere spans 90 % of the image.
  const double distance = 3.0 * radius;
  const double focal =
      0.45 * options.image_size * std::sqrt(distance * distance - radius * radius) / radius;
  const geometry::PinholeCamera camera{focal,
                                       focal,
                                       0.5 * options.image_size,
                                       0.5 * options.image_size,
                                       options.image_size,
                                       options.image_size};
  const std::vector<RenderInstance> instances = {{&render_mesh, geometry::Rigid3d(), 0}};
  RenderOptions render_options;
  render_options.background_rgb = Eigen::Vector3f(0, 0, 0);
  const cv::Ptr<cv::SIFT> sift = cv::SIFT::create();
  const cv::Mat erode_kernel = cv::getStructuringElement(cv::MORPH_RECT, {5, 5});

  std::vector<Eigen::Vector3d> lifted;
  const double golden = M_PI * (3.0 - std::sqrt(5.0));
  for (int i = 0; i < options.num_views; ++i) {
    // Fibonacci sphere: evenly spread view directions.
    const double z = 1.0 - 2.0 * (i + 0.5) / options.num_views;
    const double r = std::sqrt(std::max(0.0, 1.0 - z * z));
    const Eigen::Vector3d direction(r * std::cos(golden * i), r * std::sin(golden * i), z);
    const Eigen::Vector3d eye = centre + distance * direction;
    const Eigen::Vector3d up =
        std::abs(direction.z()) > 0.99 ? Eigen::Vector3d::UnitX() : Eigen::Vector3d::UnitZ();
    const geometry::Rigid3d cam_from_obj = LookAt(eye, centre, up);
    Light light;  // A head light.
    light.position_in_world = eye;
    const RenderResult image = Render(camera, cam_from_obj, instances, light, render_options);
    cv::Mat grey, mask;
    cv::cvtColor(image.rgb, grey, cv::COLOR_RGB2GRAY);
    // Inside the silhouette only, away from its border (where the depth lookup could miss).
    cv::erode(image.instance == 0, mask, erode_kernel);
    std::vector<cv::KeyPoint> detections;
    sift->detect(grey, detections, mask);
    const geometry::Rigid3d obj_from_cam = cam_from_obj.Inverse();
    for (const cv::KeyPoint& detection : detections) {
      const int u = static_cast<int>(std::lround(detection.pt.x));
      const int v = static_cast<int>(std::lround(detection.pt.y));
      if (u < 0 || v < 0 || u >= camera.width || v >= camera.height) continue;
      const float depth = image.depth.at<float>(v, u);
      if (!(depth > 0)) continue;
      lifted.push_back(obj_from_cam * camera.BackProject(u, v, depth));
    }
  }

  SiftFpsResult result;
  result.sift_points = static_cast<int>(lifted.size());
  if (result.sift_points < options.min_sift_points) {
    result.keypoints =
        mesh::FpsKeypoints(mesh, options.num_keypoints, options.fps_samples, options.seed);
    result.fell_back = true;
    return result;
  }
  Eigen::Matrix3Xd points(3, static_cast<Eigen::Index>(lifted.size()));
  for (size_t i = 0; i < lifted.size(); ++i) points.col(static_cast<Eigen::Index>(i)) = lifted[i];
  result.keypoints.keypoints = geometry::FarthestPointSample(points, options.num_keypoints);
  result.keypoints.centre = centre;
  result.keypoints.corners = box.Corners();
  return result;
}

}  // namespace symfm6d::render
