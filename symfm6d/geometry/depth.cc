#include "symfm6d/geometry/depth.h"

#include "symfm6d/core/check.h"

#include <cmath>

namespace symfm6d::geometry {
namespace {

void CheckSizes(const DepthView& depth, const PinholeCamera& camera) {
  SYMFM6D_CHECK(depth.data != nullptr || depth.width * depth.height == 0,
                "depth image has no data");
  SYMFM6D_CHECK(depth.width > 0 && depth.height > 0, "depth image is empty (", depth.width, "x",
                depth.height, ")");
  camera.Check("camera");
  SYMFM6D_CHECK(camera.width == depth.width && camera.height == depth.height, "depth image is ",
                depth.width, "x", depth.height, " but the camera is ", camera.width, "x",
                camera.height);
}

}  // namespace

PointCloud DepthToPointCloud(const DepthView& depth,
                             const PinholeCamera& camera,
                             float min_depth,
                             float max_depth) {
  CheckSizes(depth, camera);
  PointCloud cloud;
  int64_t count = 0;
  const int64_t n_pixels = static_cast<int64_t>(depth.width) * depth.height;
  auto valid = [&](float z) {
    return std::isfinite(z) && z > min_depth && (max_depth <= 0.f || z <= max_depth);
  };
  for (int64_t i = 0; i < n_pixels; ++i) count += valid(depth.data[i]) ? 1 : 0;
  cloud.points.resize(3, count);
  cloud.pixel.resize(count);
  const float inv_fx = static_cast<float>(1.0 / camera.fx),
              inv_fy = static_cast<float>(1.0 / camera.fy);
  const float cx = static_cast<float>(camera.cx), cy = static_cast<float>(camera.cy);
  int64_t k = 0;
  for (int v = 0; v < depth.height; ++v) {
    for (int u = 0; u < depth.width; ++u) {
      const float z = depth.at(u, v);
      if (!valid(z)) continue;
      cloud.points.col(k) << (static_cast<float>(u) - cx) * z * inv_fx,
          (static_cast<float>(v) - cy) * z * inv_fy, z;
      cloud.pixel[k] = v * depth.width + u;
      ++k;
    }
  }
  return cloud;
}

std::vector<float> DepthToXyzMap(const DepthView& depth, const PinholeCamera& camera) {
  CheckSizes(depth, camera);
  std::vector<float> xyz(static_cast<size_t>(depth.width) * depth.height * 3, 0.f);
  const float inv_fx = static_cast<float>(1.0 / camera.fx),
              inv_fy = static_cast<float>(1.0 / camera.fy);
  const float cx = static_cast<float>(camera.cx), cy = static_cast<float>(camera.cy);
  for (int v = 0; v < depth.height; ++v) {
    for (int u = 0; u < depth.width; ++u) {
      const float z = depth.at(u, v);
      if (!(std::isfinite(z) && z > 0.f)) continue;
      float* p = &xyz[(static_cast<size_t>(v) * depth.width + u) * 3];
      p[0] = (static_cast<float>(u) - cx) * z * inv_fx;
      p[1] = (static_cast<float>(v) - cy) * z * inv_fy;
      p[2] = z;
    }
  }
  return xyz;
}

std::vector<Rigid3d> Cam0FromCams(const std::vector<Rigid3d>& world_from_cams) {
  SYMFM6D_CHECK(!world_from_cams.empty(), "Cam0FromCams: no views");
  const Rigid3d cam0_from_world = world_from_cams[0].Inverse();
  std::vector<Rigid3d> out;
  out.reserve(world_from_cams.size());
  for (const Rigid3d& world_from_camv : world_from_cams)
    out.push_back(cam0_from_world * world_from_camv);
  return out;
}

PointCloud MergeViews(const std::vector<PointCloud>& clouds_in_camv,
                      const std::vector<Rigid3d>& world_from_cams,
                      std::vector<int32_t>* view_of_point) {
  SYMFM6D_CHECK(clouds_in_camv.size() == world_from_cams.size(),
                "MergeViews: ", clouds_in_camv.size(), " clouds but ", world_from_cams.size(),
                " camera poses");
  const std::vector<Rigid3d> cam0_from_camv = Cam0FromCams(world_from_cams);
  int64_t total = 0;
  for (const PointCloud& cloud : clouds_in_camv) total += cloud.size();
  PointCloud merged;
  merged.points.resize(3, total);
  merged.pixel.resize(total);
  if (view_of_point != nullptr) view_of_point->assign(total, 0);
  int64_t offset = 0;
  for (size_t v = 0; v < clouds_in_camv.size(); ++v) {
    const PointCloud& cloud = clouds_in_camv[v];
    merged.points.middleCols(offset, cloud.size()) = cam0_from_camv[v].TransformFloat(cloud.points);
    std::copy(cloud.pixel.begin(), cloud.pixel.end(), merged.pixel.begin() + offset);
    if (view_of_point != nullptr) {
      std::fill(view_of_point->begin() + offset, view_of_point->begin() + offset + cloud.size(),
                static_cast<int32_t>(v));
    }
    offset += cloud.size();
  }
  return merged;
}

}  // namespace symfm6d::geometry
