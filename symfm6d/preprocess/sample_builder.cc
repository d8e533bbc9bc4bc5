#include "symfm6d/preprocess/sample_builder.h"

#include "symfm6d/core/check.h"
#include "symfm6d/core/logging.h"
#include "symfm6d/core/timer.h"
#include "symfm6d/geometry/depth.h"
#include "symfm6d/geometry/rigid3.h"

namespace symfm6d::preprocess {

void SampleOptions::Check() const {
  sampling.Check();
  pyramid.Check();
  fusion.Check(pyramid.num_layers);
  fill.Check();
  normals.Check();
  SYMFM6D_CHECK(num_hypotheses >= 1, "SampleOptions.num_hypotheses must be >= 1");
}

std::optional<Sample> BuildSample(const std::vector<ViewInput>& views,
                                  const std::vector<ObjectTarget>& objects,
                                  const SampleOptions& options,
                                  std::mt19937_64& rng) {
  options.Check();
  SYMFM6D_CHECK(!views.empty(), "BuildSample: no views");
  const int width = views[0].depth.cols, height = views[0].depth.rows;
  for (size_t v = 0; v < views.size(); ++v) {
    const ViewInput& view = views[v];
    const std::string what = "view " + std::to_string(v);
    SYMFM6D_CHECK(view.depth.type() == CV_32FC1, what, ": depth must be CV_32F metres");
    SYMFM6D_CHECK(view.rgb.type() == CV_8UC3, what, ": rgb must be CV_8UC3");
    SYMFM6D_CHECK(view.depth.cols == width && view.depth.rows == height && view.rgb.cols == width &&
                      view.rgb.rows == height,
                  what, ": images are ", view.rgb.cols, "x", view.rgb.rows, " (rgb) and ",
                  view.depth.cols, "x", view.depth.rows, " (depth), view 0 is ", width, "x",
                  height);
    SYMFM6D_CHECK(view.object_index.empty() || (view.object_index.type() == CV_32SC1 &&
                                                view.object_index.size() == view.depth.size()),
                  what, ": object_index must be empty or CV_32S of the depth's size");
    SYMFM6D_CHECK(view.camera.width == width && view.camera.height == height, what, ": camera is ",
                  view.camera.width, "x", view.camera.height, " but the images are ", width, "x",
                  height);
  }
  const int num_views = static_cast<int>(views.size());
  const int n = options.sampling.points_per_view;
  std::vector<geometry::Rigid3d> world_from_cams;
  for (const ViewInput& view : views) world_from_cams.push_back(view.world_from_cam);
  const std::vector<geometry::Rigid3d> cam0_from_camv = geometry::Cam0FromCams(world_from_cams);

  Sample sample;
  sample.num_views = num_views;
  sample.points_per_view = n;
  sample.width = width;
  sample.height = height;
  sample.points.resize(3, static_cast<Eigen::Index>(num_views) * n);
  sample.features.resize(9, static_cast<Eigen::Index>(num_views) * n);
  std::vector<XyzMap> maps(num_views);
  std::vector<int32_t> object_of_point(static_cast<size_t>(num_views) * n, -1);
  for (int v = 0; v < num_views; ++v) {
    const ViewInput& view = views[v];
    core::Timer stage;
    const cv::Mat depth =
        options.fill_depth ? FillDepthMultiscale(view.depth, options.fill) : view.depth;
    SYMFM6D_LOG_DEBUG("BuildSample view {}: fill {:.1f} ms", v, stage.ElapsedMilliseconds());
    // XYZ map in view 0's frame: every pixel is transformed, missing ones (0) become camera v's
    // centre, as the reference.
    const geometry::DepthView depth_view{depth.ptr<float>(), width, height};
    std::vector<float> xyz = geometry::DepthToXyzMap(depth_view, view.camera);
    const Eigen::Matrix3f R = cam0_from_camv[v].rotation().cast<float>();
    const Eigen::Vector3f t = cam0_from_camv[v].translation().cast<float>();
    Eigen::Map<Eigen::Matrix3Xf> xyz_points(xyz.data(), 3,
                                            static_cast<Eigen::Index>(width) * height);
    geometry::TransformColumnsInPlace(R, t, xyz_points);
    std::vector<int32_t> valid;
    valid.reserve(static_cast<size_t>(width) * height);
    for (int p = 0; p < width * height; ++p) {
      if (depth_view.data[p] > 1e-6f) valid.push_back(p);
    }
    SYMFM6D_LOG_DEBUG("BuildSample view {}: xyz {:.1f} ms", v, stage.ElapsedMilliseconds());
    const std::optional<std::vector<int32_t>> chosen =
        SampleViewPixels(valid, options.sampling, rng);
    if (!chosen.has_value()) return std::nullopt;
    SYMFM6D_LOG_DEBUG("BuildSample view {}: sampled {:.1f} ms", v, stage.ElapsedMilliseconds());
    const cv::Mat depth_mm = depth * 1000.0;
    const std::vector<Eigen::Vector3f> normals =
        ComputeNormalsAt(depth_mm, view.camera, *chosen, options.normals);
    SYMFM6D_LOG_DEBUG("BuildSample view {}: normals {:.1f} ms", v, stage.ElapsedMilliseconds());
    const Eigen::Matrix3f normal_rotation =
        options.rotate_normals ? R : Eigen::Matrix3f::Identity();
    for (int i = 0; i < n; ++i) {
      const int32_t p = (*chosen)[i];
      const Eigen::Index col = static_cast<Eigen::Index>(v) * n + i;
      const Eigen::Vector3f point = xyz_points.col(p);
      const cv::Vec3b colour = view.rgb.at<cv::Vec3b>(p / width, p % width);
      sample.points.col(col) = point;
      sample.features.block<3, 1>(0, col) = point;
      sample.features.block<3, 1>(3, col) = Eigen::Vector3f(colour[0], colour[1], colour[2]);
      sample.features.block<3, 1>(6, col) = normal_rotation * normals[static_cast<size_t>(i)];
      if (!view.object_index.empty())
        object_of_point[col] = view.object_index.at<int32_t>(p / width, p % width);
    }
    maps[v].width = width;
    maps[v].height = height;
    maps[v].xyz = std::move(xyz);
    maps[v].camera =
        MapCamera{view.camera.fx, view.camera.fy, view.camera.cx, view.camera.cy, R, t};
    sample.choose.push_back(*chosen);
    sample.rgb.push_back(view.rgb);
  }
  PyramidOptions pyramid = options.pyramid;
  pyramid.stride_sub_sampling = num_views > 1;
  {
    core::ScopedTimer timer("BuildSample: point pyramid");
    sample.pyramid = BuildPointPyramid(sample.points, pyramid);
  }
  {
    core::ScopedTimer timer("BuildSample: fusion indices");
    sample.fusion = BuildFusionIndices(sample.pyramid, maps, options.fusion);
  }
  sample.targets =
      ComputePointTargets(sample.points, object_of_point, objects, options.num_hypotheses);
  return sample;
}

}  // namespace symfm6d::preprocess
