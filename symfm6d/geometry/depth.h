// Depth images to point clouds, and fusing the clouds of several calibrated views.
#pragma once

#include "symfm6d/geometry/camera.h"
#include "symfm6d/geometry/rigid3.h"

#include <Eigen/Core>

#include <cstdint>
#include <vector>

namespace symfm6d::geometry {

/// A row-major depth image in metres; 0 marks a missing value. Not owning.
struct DepthView {
  const float* data = nullptr;
  int width = 0, height = 0;
  float at(int u, int v) const { return data[static_cast<int64_t>(v) * width + u]; }
};

/// Points of the valid pixels of one view.
struct PointCloud {
  Eigen::Matrix3Xf points;     ///< 3×N, metres, in the frame the function documents.
  std::vector<int32_t> pixel;  ///< N linear pixel indices v·width + u in the source view.
  int64_t size() const { return points.cols(); }
};

/// Back-projects every pixel with min_depth < z <= max_depth (metres; max_depth <= 0: no limit)
/// and a finite value. Points are in the camera frame, in row-major pixel order. Throws when the
/// image and camera sizes disagree.
PointCloud DepthToPointCloud(const DepthView& depth,
                             const PinholeCamera& camera,
                             float min_depth = 1e-6f,
                             float max_depth = 0.f);

/// The H×W×3 XYZ map of a view (row-major, xyz interleaved), camera frame, zeros where depth is
/// missing, as the reference's `dpt_2_pcld`.
std::vector<float> DepthToXyzMap(const DepthView& depth, const PinholeCamera& camera);

/// cam0_from_camv for each view v from world_from_cam poses: cam0_from_world · world_from_camv.
std::vector<Rigid3d> Cam0FromCams(const std::vector<Rigid3d>& world_from_cams);

/// Fuses per-view clouds (each in its own camera frame) into view 0's camera frame, view-major.
/// `view_of_point` (optional) receives the view index of every output point.
PointCloud MergeViews(const std::vector<PointCloud>& clouds_in_camv,
                      const std::vector<Rigid3d>& world_from_cams,
                      std::vector<int32_t>* view_of_point = nullptr);

}  // namespace symfm6d::geometry
